import torch

from cfmodels.objectives import info_nce, masked_mse


def test_masked_mse_averages_the_selected_dims_only():
    pred = torch.zeros(2, 3, 4)
    target = torch.zeros(2, 3, 4)
    target[..., 0] = 2.0
    target[..., 3] = 100.0
    mask = torch.tensor([1.0, 1.0, 0.0, 0.0])
    assert masked_mse(pred, target, mask).item() == 2.0


def test_info_nce_is_low_for_matched_pairs_and_chance_for_random_ones():
    torch.manual_seed(0)
    a = torch.randn(32, 8)
    matched = info_nce(a, a + 0.01 * torch.randn(32, 8), temperature=0.1)
    unmatched = info_nce(a, torch.randn(32, 8), temperature=0.1)
    assert matched < 0.1
    assert unmatched > 2.0  # chance is log(32) = 3.47


def test_the_batched_passes_give_the_terms_of_separate_ones():
    """The objective runs its two encodings and its two rollouts as batches of 2B rows: each
    term is what a pass of its own gives."""
    import numpy as np

    from cfdata.data.layout import LAYOUT
    from cfmodels.config import DEFAULT
    from cfmodels.model import CFModel
    from cfmodels.normaliser import Normaliser
    from cfmodels.objectives import Objective, info_nce, masked_mse

    rng = np.random.default_rng(1)
    ab = rng.normal(size=(6, 7, LAYOUT.dim)).astype(np.float32)
    d = rng.normal(size=(6, 6, LAYOUT.dim)).astype(np.float32)
    torch.manual_seed(0)
    model = CFModel(DEFAULT.model, Normaliser.fit(ab, ab[:, 0], d, scale=True))
    objective = Objective(model, DEFAULT.loss)
    ab, d = torch.as_tensor(ab), torch.as_tensor(d)
    c = ab[:, 0] + 0.1
    with torch.no_grad():
        _, terms = objective(model, ab, c, d)
        u = model.encode(ab)
        u_cd = model.encode(torch.cat([c[:, None], d], dim=1))
        want = {
            "d": masked_mse(model.rollout_z(c, u, 6), model.normalise(d), objective.mask),
            "b": masked_mse(
                model.rollout_z(ab[:, 0], u, 6), model.normalise(ab[:, 1:]), objective.mask
            ),
            "nce": info_nce(
                objective.head(u.flatten(1)),
                objective.head(u_cd.flatten(1)),
                DEFAULT.loss.temperature,
            ),
        }
    for name, value in want.items():
        assert abs(terms[name] - float(value)) < 1e-5 * max(1.0, abs(float(value))), name
