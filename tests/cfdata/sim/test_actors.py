import io
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cfdata.base.errors import ConfigError
from cfdata.sim.actors import PretrainedActor, RandomActor, SB3Actor, load_actor
from cfdata.sim.env import CausalWorldEnv
from cfdata.sim.world import causal_world


def _numpy_policy(task_file: str, obs: np.ndarray) -> np.ndarray:
    path = Path(causal_world().__file__).parent / "assets/baseline_actors" / task_file
    with zipfile.ZipFile(path) as z:
        p = np.load(io.BytesIO(z.read("parameters")))
    h = np.tanh(obs @ p["model/shared_fc0/w:0"] + p["model/shared_fc0/b:0"])
    h = np.tanh(h @ p["model/shared_fc1/w:0"] + p["model/shared_fc1/b:0"])
    return np.clip(h @ p["model/pi/w:0"] + p["model/pi/b:0"], -1, 1)


@pytest.mark.parametrize(
    "task,file", [("pushing", "pushing_ppo_curr1.zip"), ("picking", "picking_ppo_curr1.zip")]
)
def test_pretrained_actor_matches_the_stored_network(task, file):
    actor = PretrainedActor(task)
    obs = np.random.default_rng(0).uniform(-1, 1, 56).astype(np.float32)
    np.testing.assert_allclose(
        actor.act(obs), _numpy_policy(file, obs.astype(np.float64)), atol=1e-6
    )
    assert actor.act(obs).shape == (9,)


def test_pretrained_pushing_actor_moves_the_block_towards_the_goal():
    env = CausalWorldEnv(seed=0)
    actor = PretrainedActor("pushing")
    obs, _ = env.reset(options={"interventions": []})
    for _ in range(250):
        obs, _, _, _, info = env.step(actor.act(obs))
    env.close()
    assert info["fractional_success"] > 0.5


def test_random_actor_is_seeded():
    a, b = RandomActor(3), RandomActor(3)
    np.testing.assert_array_equal(a.act(None), b.act(None))


def test_sb3_zip_acts(tmp_path):
    from stable_baselines3 import SAC

    env = CausalWorldEnv(seed=0)
    SAC("MlpPolicy", env, policy_kwargs={"net_arch": [8]}, seed=0, buffer_size=10).save(
        tmp_path / "sac.zip"
    )
    actor = load_actor(str(tmp_path / "sac.zip"), "pushing", 0)
    obs, _ = env.reset()
    action = actor.act(obs)
    assert action.shape == (9,) and np.all(np.abs(action) <= 1)
    env.close()


def test_bad_actor_specs_are_config_errors(tmp_path):
    with pytest.raises(ConfigError, match="unknown actor"):
        load_actor("ppo", "pushing", 0)
    with pytest.raises(ConfigError, match="does not exist"):
        SB3Actor(tmp_path / "missing.zip")
    (tmp_path / "bad.zip").write_bytes(b"not a zip")
    with pytest.raises(ConfigError, match="not a stable-baselines3 agent"):
        SB3Actor(tmp_path / "bad.zip")
