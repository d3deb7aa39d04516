"""cfmodels: the counterfactual (CF) model fitted from cfdata recordings."""
