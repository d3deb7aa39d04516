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
