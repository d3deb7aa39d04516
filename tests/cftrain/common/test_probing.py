"""The evaluation twin (privileged): it replays the pipeline's episode start and probes it."""

import numpy as np

from cfdata.data.interventions import Space
from cfdata.sim.actors import PretrainedActor
from cfdata.sim.pipeline import keeping_protocol
from cfdata.sim.rollout import window
from cfdata.sim.world import WorldSpec, benchmark
from cftrain.common.probing import EpisodeProbe

GOAL = {"goal_block": {"cylindrical_position": np.array([0.08, 1.0, 0.0325])}}


def test_the_twin_probes_the_same_start_with_the_pretrained_actor():
    probe = EpisodeProbe("pushing", 0, encoder=lambda ab: ab.mean(axis=0), horizon=4)
    world = WorldSpec("pushing").build(Space.AB, 0)
    world.reset()
    _, first = world.do_intervention(GOAL)
    actor = PretrainedActor("pushing")
    expected = window(lambda a: world.step(a.astype(np.float64))[0], actor, first, 4).mean(axis=0)
    np.testing.assert_allclose(probe.infer(first, GOAL), expected, atol=1e-6)
    assert probe.deviation == 0.0
    probe.infer(first + 0.5, GOAL)
    assert probe.deviation == 0.5


def test_a_kept_protocol_remembers_its_start_of_episode_interventions():
    inner = benchmark("pushing")["evaluation_protocols"][1]
    kept = keeping_protocol(inner)
    assert kept.get_name() == inner.get_name() and kept.last is None
    world = WorldSpec("pushing").build(Space.AB, 0)
    kept.init_protocol(env=world, tracker=world.get_tracker(), fraction=1)
    np.random.seed(0)
    at_start = kept.get_intervention(episode=0, timestep=0)
    assert kept.last is at_start
    kept.get_intervention(episode=0, timestep=5)
    assert kept.last is at_start
