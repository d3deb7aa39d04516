"""Re-simulation: a recorded episode replays exactly; a changed action shows."""

from dataclasses import replace

from cfdata.format.reader import open_recording
from cfdata.sim.env import CausalWorldEnv
from cfdata.sim.replay import max_deviation


def test_recorded_episodes_replay_exactly_and_a_changed_action_deviates(cf_file, paper_file):
    env = CausalWorldEnv(seed=0)
    for path in (cf_file, paper_file):
        for ep in list(open_recording(path).episodes())[:2]:
            assert max_deviation(env, ep) == 0.0
    ep = next(open_recording(cf_file).episodes())
    actions = ep.actions.copy()
    actions[0] = -actions[0]
    assert max_deviation(env, replace(ep, actions=actions)) > 1e-4
    env.close()
