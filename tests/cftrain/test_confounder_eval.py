"""Confounder protocols: every arm meets the same episodes."""

import numpy as np
import pytest

from cfdata.actors import PretrainedActor, RandomActor
from cfdata.ranges import parse_ranges
from cftrain.confounder_eval import ConfounderProtocol, evaluate_confounders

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
