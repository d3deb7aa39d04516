"""cftrain on the other tasks: SAC with stacking2's causal representation (K = 2 blocks: a
representation of 2 H values), its evaluation on a protocol, and each task's reward weights as
CausalWorld builds them."""

import inspect
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from cfdata.data.tasks import TASK_NAMES, task_spec
from cfdata.sim.world import WorldSpec
from cftrain.cli import app

FAST = ["--steps", "60", "--learning-starts", "30", "--batch-size", "8", "--checkpoint-every", "30"]


@pytest.mark.parametrize("task", TASK_NAMES)
def test_each_task_is_built_with_its_dense_reward_weights(task):
    world = WorldSpec(task).build()
    try:
        built = np.asarray(world.get_task()._task_params["dense_reward_weights"], float)
        generator = type(world.get_task())
    finally:
        world.close()
    np.testing.assert_array_equal(built, task_spec(task).dense_reward_weights)
    # the weights said to be CausalWorld's are its task generator's own default
    default = inspect.signature(generator.__init__).parameters["dense_reward_weights"].default
    same = np.array_equal(np.asarray(default, float), task_spec(task).dense_reward_weights)
    assert same == ("CausalWorld's default" in task_spec(task).weights_from)


def test_tasks_lists_the_five_tasks_with_their_observations():
    r = CliRunner().invoke(app, ["tasks", "--json"])
    rows = json.loads(r.output)
    assert list(rows) == list(TASK_NAMES)
    assert rows["stacking2"]["objects"] == 2 and rows["stacking2"]["observation_dim"] == 84
    assert rows["reaching"]["weights_from"] == "CausalWorld's default"


def test_sac_on_stacking2_reads_both_blocks_u_and_evaluates(stacking2_cf_model, tmp_path):
    run = tmp_path / "run"
    args = ["sac", "--task", "stacking2", "--variant", "cf-intervene"]
    r = CliRunner().invoke(
        app, [*args, "--cf-model", str(stacking2_cf_model), "--out", str(run), *FAST]
    )
    assert r.exit_code == 0, r.output
    from cfdata.sim.sb3file import load_agent

    agent = load_agent(run / "checkpoints/step-000000060/sac.zip", device="cpu")
    assert agent.observation_space.shape == (84 + 2 * 64,)  # the observation and U of each block
    out = tmp_path / "eval"
    r = CliRunner().invoke(
        app, ["eval", str(run), "--protocols", "P0", "--episodes", "1", "--out", str(out)]
    )
    assert r.exit_code == 0, r.output
    scores = json.loads((out / "scores.json").read_text())
    assert scores["task"] == "stacking2"
    assert 0.0 <= scores["protocols"]["P0"]["full_integrated"]["mean"] <= 1.0


@pytest.mark.parametrize("task", ["reaching", "pick_and_place"])
def test_the_pretrained_actor_of_each_task_is_evaluated_on_a_protocol(task, tmp_path):
    out = tmp_path / task
    args = ["eval", "--actor", "pretrained", "--task", task, "--protocols", "P0"]
    r = CliRunner().invoke(app, [*args, "--episodes", "1", "--out", str(out)])
    assert r.exit_code == 0, r.output
    score = json.loads((out / "scores.json").read_text())["protocols"]["P0"]["full_integrated"]
    assert 0.0 < score["mean"] <= 1.0  # the task's own actor gets somewhere
