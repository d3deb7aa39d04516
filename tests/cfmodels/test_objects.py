"""The CF model on K objects (stacking2's two blocks): one token per block, U per block, the
interaction network over every pair, the per-block probes and the viewer's two blocks; and the
one-object fast paths against the general form."""

import json

import numpy as np
import pytest
import torch

from cfdata.data.task_layouts import layout_for
from cfdata.format.denormalise import Denormaliser
from cfdata.format.reader import open_recording
from cfmodels.config import DEFAULT, PAPER
from cfmodels.model import CFModel
from cfmodels.network import InteractionNetwork
from cfmodels.normaliser import Normaliser
from tests import rrd
from tests.cli import invoke

STACKING = layout_for("stacking2")
T, N = 6, 4


def _windows(layout, seed=0):
    rng = np.random.default_rng(seed)
    ab = rng.normal(size=(N, T, layout.dim)).astype(np.float32)
    d = rng.normal(size=(N, T - 1, layout.dim)).astype(np.float32)
    return ab, ab[:, 0].copy(), d


def _model(cfg, layout, windows):
    torch.manual_seed(0)
    return CFModel(cfg.model, Normaliser.fit(*windows, scale=cfg.model.normalise), layout).eval()


def _swap_blocks(x: np.ndarray) -> np.ndarray:
    """The same scene with stacking2's blocks (and their goals) exchanged."""
    out = x.copy()
    for a, b in (("tool_block_1", "tool_block_2"), ("goal_block_1", "goal_block_2")):
        sa, sb = (STACKING.slice(f"{p}.type").start for p in (a, b))
        width = STACKING.block(a).width
        out[..., sa : sa + width] = x[..., sb : sb + width]
        out[..., sb : sb + width] = x[..., sa : sa + width]
    return out


@pytest.mark.parametrize("cfg", [PAPER, DEFAULT], ids=["paper", "default"])
def test_stacking2_gives_one_u_per_block_and_every_prediction(cfg):
    windows = _windows(STACKING)
    model = _model(cfg, STACKING, windows)
    ab, c, _ = (torch.as_tensor(a) for a in windows)
    with torch.no_grad():
        pred, u = model(ab, c)
    assert model.objects == 2 and model.tok.token_dim == 56
    assert u.shape == (N, 2, cfg.model.hidden) and pred.shape == (N, T - 1, 84)
    assert not torch.allclose(u[:, 0], u[:, 1])  # each block's U is its own


def test_exchanging_the_blocks_exchanges_their_u_and_their_predictions():
    """The interaction network treats the blocks alike (raw units, the paper preset): the
    scene with the two blocks exchanged gives the exchanged U and the exchanged prediction."""
    windows = _windows(STACKING)
    model = _model(PAPER, STACKING, windows)
    ab, c, _ = windows
    with torch.no_grad():
        pred, u = model(torch.as_tensor(ab), torch.as_tensor(c))
        pred_s, u_s = model(torch.as_tensor(_swap_blocks(ab)), torch.as_tensor(_swap_blocks(c)))
    torch.testing.assert_close(u_s, u.flip(1), atol=1e-5, rtol=1e-5)
    np.testing.assert_allclose(pred_s.numpy(), _swap_blocks(pred.numpy()), atol=1e-4)


def test_the_network_is_the_mean_over_every_sender_self_included():
    torch.manual_seed(0)
    net = InteractionNetwork(10, 8)
    x = torch.randn(3, 2, 10)
    want = []
    for i in range(2):
        messages = torch.stack([net.edge(torch.cat([x[:, j], x[:, i]], -1)) for j in range(2)])
        want.append(net.node(torch.cat([x[:, i], messages.mean(0)], -1)))
    torch.testing.assert_close(net(x), torch.stack(want, 1))


@pytest.mark.parametrize("cfg", [PAPER, DEFAULT], ids=["paper", "default"])
@pytest.mark.parametrize("task", ["pushing", "reaching", "pick_and_place"])
def test_one_object_fast_paths_give_the_general_forms_result(task, cfg):
    """K = 1: the identity tokenizer, the one-pair matmul, U's share computed once and the
    fused rollout give what the general gather, the pairwise network over every sender and the
    step-by-step loop give."""
    layout = layout_for(task)
    windows = _windows(layout)
    fast = _model(cfg, layout, windows)
    assert fast.tok.identity and fast.objects == 1
    general = _model(cfg, layout, windows)
    general.tok.identity = False
    for net in general.modules():
        if isinstance(net, InteractionNetwork):
            net.forward = net.pairwise  # not the one-pair matmul
    ab, c, _ = (torch.as_tensor(a) for a in windows)
    with torch.no_grad():
        want_u = general.encode(ab)
        x, h = general.normalise(c), c.new_zeros(N, cfg.model.hidden)
        steps = []
        for _ in range(T - 1):
            x, h = general.step(x, want_u, h)  # the pairwise network, U's share each step
            steps.append(x)
        want = general.denormalise(torch.stack(steps, 1))
        pred, u = fast(ab, c)
    torch.testing.assert_close(u, want_u)
    torch.testing.assert_close(pred, want, atol=1e-5, rtol=1e-5)


def test_a_stacking2_fit_probes_each_blocks_u_for_each_mass(stacking2_cf_model):
    metrics = json.loads((stacking2_cf_model / "metrics.json").read_text())
    labels = {"tool_block_1.block_mass", "tool_block_2.block_mass", "floor_friction"}
    for key in ("u_object_probe_r2", "u_object_probe_r2_random_init"):
        assert set(metrics[key]) == {"tool_block_1", "tool_block_2"}
        for r2 in metrics[key].values():
            assert set(r2) == labels and all(np.isfinite(v) for v in r2.values())
    assert set(metrics["u_probe_r2"]) == labels
    assert metrics["data"]["task"] == "stacking2"


def test_viz_shows_both_blocks_predicted_against_the_truth(
    stacking2_cf_model, stacking2_file, tmp_path
):
    from cfmodels import checkpoint, predict

    out = tmp_path / "s.rrd"
    r = invoke("cfmodels", "viz", stacking2_file, "--model", stacking2_cf_model, "--out", out)
    assert r.exit_code == 0, r.output
    store = rrd.recording(out)
    rec = open_recording(stacking2_file)
    denorm = Denormaliser.from_header(rec.header)
    ts = list(rec.triplets())  # 12, all shown (the limit is 20), in order
    model = checkpoint.load_model(stacking2_cf_model).model
    c = np.stack([t.c for t in ts])
    pred = predict.rollout(model, c, predict.infer_u(model, np.stack([t.ab for t in ts])), T - 1)
    truth = np.concatenate([denorm(np.concatenate([t.c[None], t.d])) for t in ts])
    rows = [np.concatenate([ci[None], p]) for ci, p in zip(c, pred, strict=True)]
    predicted = np.concatenate([denorm(r) for r in rows])
    for block in ("tool_block_1", "tool_block_2", "goal_block_1", "goal_block_2"):
        pos = STACKING.slice(f"{block}.cartesian_position")
        for track, want in (("truth", truth), ("prediction", predicted)):
            _, centers = rrd.column(store, f"/world/{track}/{block}", "Boxes3D:centers")
            got = np.stack([row[0] for row in centers])
            np.testing.assert_allclose(got, want[:, pos], atol=1e-5)
    moved = STACKING.slice("tool_block_1.cartesian_position")
    assert not np.allclose(truth[:, moved], predicted[:, moved])  # the model is not the truth


def test_each_blocks_probe_reads_that_blocks_own_u(monkeypatch):
    """U built so that block k's U holds block k's mass only: each block's probe finds its own
    mass and not the other's (the probes index U by the block's token)."""
    from types import SimpleNamespace

    from cfmodels import evaluate

    rng = np.random.default_rng(0)
    n = 200
    masses = rng.uniform(0.015, 0.045, size=(2, n))
    u = rng.normal(size=(n, 2, 8)) * 0.001
    u[:, 0, 0] += masses[0]
    u[:, 1, 3] += masses[1]
    monkeypatch.setattr(evaluate.predict, "infer_u", lambda model, ab: u[ab[:, 0, 0].astype(int)])
    ab = np.arange(n, dtype=np.float32)[:, None, None] * np.ones((1, 2, 1), np.float32)
    labels = {"tool_block_1.block_mass": masses[0], "tool_block_2.block_mass": masses[1]}
    train, test = (SimpleNamespace(ab=ab[s]) for s in (slice(0, 150), slice(150, n)))
    lt = {k: v[:150] for k, v in labels.items()}
    lv = {k: v[150:] for k, v in labels.items()}
    model = SimpleNamespace(objects=2, layout=STACKING)
    r2 = evaluate.object_probes(model, train, lt, test, lv)
    assert r2["tool_block_1"]["tool_block_1.block_mass"] > 0.9
    assert r2["tool_block_1"]["tool_block_2.block_mass"] < 0.2
    assert r2["tool_block_2"]["tool_block_2.block_mass"] > 0.9
    assert r2["tool_block_2"]["tool_block_1.block_mass"] < 0.2
