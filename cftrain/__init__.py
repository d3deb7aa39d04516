"""cftrain: SAC with the causal representation, the paper's variants and the evaluation."""
