"""Confounder protocols: every arm meets the same episodes."""

import numpy as np
import pytest

from cfdata.sim.actors import PretrainedActor, RandomActor
from cfdata.sim.ranges import parse_ranges
from cftrain.evaluation.confounder_eval import ConfounderProtocol, evaluate_confounders

WIDE = parse_ranges("block_mass=0.015:0.4,floor_friction=0.3:1.2")
CORNER = parse_ranges("block_mass=0.3:0.4,floor_friction=1.0:1.2")


@pytest.mark.slow
def test_every_agent_meets_the_same_seeded_episodes():
    protocols = (
        ConfounderProtocol("in-range", WIDE, exclude=CORNER),
        ConfounderProtocol("corner", CORNER),
    )
    a = evaluate_confounders(PretrainedActor("pushing"), protocols, episodes=2, seed=3)
    b = evaluate_confounders(RandomActor(0), protocols, episodes=2, seed=3)
    for name in ("in-range", "corner"):
        for x, y in zip(a[name]["episodes"], b[name]["episodes"], strict=True):
            assert x["seed"] == y["seed"] and x["confounders"] == y["confounders"]
    for row in a["corner"]["episodes"]:
        assert 0.3 <= row["confounders"]["block_mass"] <= 0.4
        assert 1.0 <= row["confounders"]["floor_friction"] <= 1.2
    for row in a["in-range"]["episodes"]:
        c = row["confounders"]
        assert not (c["block_mass"] >= 0.3 and c["floor_friction"] >= 1.0)
    scores = [r["full_integrated"] for r in a["in-range"]["episodes"]]
    assert all(0.0 <= s <= 1.0 for s in scores) and np.mean(scores) > 0.3  # the actor pushes
    assert a["corner"]["ranges"] == [str(r) for r in CORNER]


@pytest.mark.slow
def test_eval_confounders_keeps_each_protocol_and_resumes(tmp_path):
    import json

    from cftrain.cli import app
    from tests import cli

    run = tmp_path / "run"
    train = ["sac", "--out", run, "--steps", 40, "--learning-starts", 20, "--batch-size", 8]
    train += ["--checkpoint-every", 20, "--rep-mode", "oracle", "--residual"]
    train += ["--episode-steps", 30]
    train += [
        "--confounder-range",
        "block_mass=0.015:0.4",
        "--confounder-range",
        "floor_friction=0.3:1.2",
    ]

    def invoke(*args):
        return cli.invoke(app, *args)

    assert invoke(*train).exit_code == 0
    evaluation = ["eval-confounders", run, "--episodes", 1, "--seed", 2]
    evaluation += ["--protocols", "corner@block_mass=0.3:0.4,floor_friction=1.0:1.2"]
    evaluation += ["--protocols", "light@block_mass=0.015:0.05,floor_friction=0.3:1.2"]
    r = invoke(*evaluation, "--out", tmp_path / "whole")
    assert r.exit_code == 0, r.output
    whole = json.loads((tmp_path / "whole/confounder_scores.json").read_text())
    assert whole["identity"]["steps"] == 30  # the run's own episode length
    for p in whole["protocols"].values():  # the manipulation check, against the actor
        (episode,) = p["episodes"]
        assert p["changed_fraction"] == pytest.approx(episode["changed"], abs=1e-4)
        assert 0 <= episode["changed"] <= 1
        assert p["inert"] == (episode["changed"] < 0.25)

    # an evaluation stopped after its first protocol: that protocol is kept (marked here, to
    # see that it is not run again), the rest runs on resume
    cut = tmp_path / "cut"
    partial = cut / "confounder_scores.json.partial"
    partial.mkdir(parents=True)
    kept = {**whole["protocols"]["corner"], "kept": True}
    entry = {"identity": whole["identity"], "protocol": "corner", "result": kept}
    (partial / "corner.json").write_text(json.dumps(entry))
    assert invoke(*evaluation, "--out", cut).exit_code == 2  # neither --resume nor --force
    r = invoke(*evaluation, "--out", cut, "--resume")
    assert r.exit_code == 0, r.output
    resumed = json.loads((cut / "confounder_scores.json").read_text())
    assert resumed["protocols"] == {"corner": kept, "light": whole["protocols"]["light"]}
    assert not partial.exists()
    assert invoke(*evaluation, "--out", cut).exit_code == 2  # an earlier result is kept
    assert invoke(*evaluation, "--out", cut, "--force").exit_code == 0


class _Seen:
    """The pretrained actor, keeping the time feature of every observation it is shown."""

    def __init__(self):
        self.actor, self.times = PretrainedActor("pushing"), []

    def act(self, obs):
        self.times.append(float(obs[0]))
        return self.actor.act(obs)


def test_the_evaluation_shows_no_input_outside_what_training_showed():
    from cftrain.common.config import TrainConfig
    from cftrain.common.envs import make_env

    ranges = parse_ranges("block_mass=0.015:0.4,floor_friction=0.3:1.2")
    cfg = TrainConfig(episode_steps=40, confounder_range=ranges).validate()
    env, _ = make_env(cfg)
    seen = _Seen()
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        done = False
        while not done:
            obs, _, terminated, truncated, _ = env.step(seen.act(obs))
            done = terminated or truncated
    env.close()
    trained = (min(seen.times), max(seen.times))
    protocol = ConfounderProtocol("in", ranges)
    matched, longer = _Seen(), _Seen()
    evaluate_confounders(matched, (protocol,), 2, steps=cfg.episode_steps)
    evaluate_confounders(longer, (protocol,), 1, steps=80)
    assert trained[0] - 1e-6 <= min(matched.times) and max(matched.times) <= trained[1] + 1e-6
    assert min(longer.times) < trained[0] - 0.01  # a longer episode leaves the trained range


def test_a_protocol_excluding_a_confounder_it_does_not_draw_is_refused():
    import pytest

    from cfdata.base.errors import ConfigError

    drawn = ConfounderProtocol.parse("in@block_mass=0.015:0.4!block_mass=0.3:0.4")
    assert drawn.excluded({"block_mass": (0.35,)}) and not drawn.excluded({"block_mass": (0.2,)})
    # stacking2's labels: excluded only when every block's mass is inside
    both = {"tool_block_1.block_mass": (0.35,), "tool_block_2.block_mass": (0.31,)}
    assert drawn.excluded(both)
    assert not drawn.excluded({**both, "tool_block_2.block_mass": (0.2,)})
    with pytest.raises(ConfigError, match="no drawn confounder"):
        ConfounderProtocol.parse("in@block_mass=0.015:0.4!floor_friction=0.3:0.4")
