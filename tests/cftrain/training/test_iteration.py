"""causalcf-iter: the agent records as it trains, refits resume, no refit goes unused."""

import json

import numpy as np
import pytest
from stable_baselines3 import SAC

import cfdata
from cfdata.recording.validate import validate
from cfdata.sim.actors import PretrainedActor
from cfdata.sim.env import CausalWorldEnv
from cfdata.sim.rollout import window
from cfmodels.rep import CausalRepresentation
from cftrain.common.agent import AgentPolicy, EpisodeEncoder
from cftrain.common.config import Variant
from cftrain.training.sac import train
from tests.helpers import tiny

pytestmark = pytest.mark.slow


def _iter(cf_model, **kw):
    base = dict(iter_start=50, iter_every=50, iter_triplets=2, iter_epochs=1)
    return tiny(Variant.CAUSALCF_ITER, cf_model, **{**base, **kw})


def _history(run):
    return json.loads((run / "iterations/history.json").read_text())


def test_an_episode_mode_agent_records_with_the_u_of_each_episode(cf_model, tmp_path):
    run = tmp_path / "run"
    train(tiny(Variant.CF_INTERVENE, cf_model, rep_mode="probe-privileged"), run)
    rep = CausalRepresentation.load(cf_model)
    model = SAC.load(run / "checkpoints/step-000000150/sac.zip", device="cpu")
    probe = PretrainedActor("pushing")
    agent = AgentPolicy(model, rep.constant, EpisodeEncoder(rep.infer, rep.horizon, probe))
    cfg = cfdata.RecordConfig(count=2, horizon=rep.horizon, seed=5, out=tmp_path / "a.mcap")
    (path,) = cfdata.record(cfg, actor=agent)
    recording = cfdata.open_recording(path)
    # the U the agent acted with last: the probe of the last episode's (C's) own start
    last = recording.episode(3)
    twin = CausalWorldEnv(seed=0)
    obs, _ = twin.reset(
        options={"interventions": [e.intervention for e in last.interventions if e.accepted]}
    )
    np.testing.assert_array_equal(obs, last.observations[0])
    ab = window(lambda a: twin.step(a)[0], probe, obs, rep.horizon)
    np.testing.assert_allclose(agent.rep, rep.infer(ab), atol=1e-6)
    assert not np.allclose(agent.rep, rep.constant)
    # the probe left no trace: starts, events and replays are those of an ordinary recording
    report = validate(recording, resimulate=4)
    assert report.ok, report.problems


def test_a_resumed_run_continues_the_iteration_count_and_history(cf_model, tmp_path):
    run = tmp_path / "run"
    train(_iter(cf_model, steps=120, checkpoint_every=50), run)
    assert [h["iteration"] for h in _history(run)] == [1, 2]
    train(_iter(cf_model, steps=200, checkpoint_every=50), run, resume=True)
    assert [(h["step"], h["iteration"]) for h in _history(run)] == [(50, 1), (100, 2), (150, 3)]
    assert (run / "iterations/iter-003.mcap").is_file()
    assert (run / "cf/iter-003/model.pt").is_file()


def test_no_refit_at_the_last_step_and_the_final_rep_is_the_one_trained_with(cf_model, tmp_path):
    run = tmp_path / "run"
    result = train(_iter(cf_model, steps=150, checkpoint_every=100), run)
    assert result.iterations == 2
    assert [h["step"] for h in _history(run)] == [50, 100]
    final = run / "checkpoints/step-000000150"
    np.testing.assert_array_equal(
        np.load(final / "rep.npy"), np.load(run / "cf/iter-002/causal_rep.npy")
    )
    assert json.loads((final / "iteration.json").read_text())["iteration"] == 2
