"""The item generator's modes and starts on the real CausalWorld, at tiny sizes."""

import numpy as np
import pytest

from cfdata.base.errors import InterventionError
from cfdata.data.interventions import Space, Target, bounds, current_value
from cfdata.recording.config import Factual, RecordConfig
from cfdata.recording.items import ItemGenerator
from cfdata.recording.seeds import item_seed
from cfdata.sim.actors import RandomActor
from cfdata.sim.env import CausalWorldEnv


@pytest.fixture(scope="module")
def env():
    e = CausalWorldEnv(seed=0)
    yield e
    e.close()


def _gen(env, **kw) -> ItemGenerator:
    cfg = RecordConfig(count=3, horizon=3, **kw).validate()
    env.space = cfg.intervene_space
    return ItemGenerator(cfg, env, RandomActor(0))


def test_item_seeds_depend_on_the_run_seed_and_index_only():
    assert item_seed(0, 5) == item_seed(0, 5) != item_seed(0, 6) != item_seed(1, 5)
    assert 0 <= item_seed(3, 2) < 2**63


def test_sampled_all_starts_sample_the_block_pose_too(env):
    poses = {
        factual: [
            current_value(
                Target.BLOCK_POSE, _gen(env, factual=factual).item(i).episodes[0].initial_state
            )
            for i in range(3)
        ]
        for factual in (Factual.SAMPLED, Factual.SAMPLED_ALL)
    }
    assert len({p for p in poses[Factual.SAMPLED]}) == 1  # the task's default block pose
    assert len({p for p in poses[Factual.SAMPLED_ALL]}) == 3


@pytest.mark.parametrize("space", [Space.B, Space.AB])
def test_confounders_are_drawn_from_the_chosen_space(env, space):
    gen = _gen(env, space=space)
    spaces = env.space_dict(space)
    for i in range(3):
        (link,) = gen.item(i).links
        for name, value in link.confounders.items():
            low, high = bounds(Target(name), spaces)
            assert np.all(low <= value) and np.all(np.asarray(value) <= high), (name, value)


def test_refused_interventions_are_redrawn_until_the_limit(env):
    gen = _gen(env, max_attempts=3)
    calls = []

    def refuse():
        calls.append(1)
        raise InterventionError("refused")

    with pytest.raises(InterventionError, match="no feasible goal_pose in 3 draws"):
        gen.retry(refuse, "goal_pose")
    assert len(calls) == 3
    assert gen.retry(lambda: "ok", "goal_pose") == "ok"
