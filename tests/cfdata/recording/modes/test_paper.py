"""``paper`` mode: the reference's data, a goal do-intervention mid-episode, one mass per epoch."""

import numpy as np

from cfdata.data.layout import LAYOUT
from cfdata.format.reader import open_recording
from tests.helpers import TINY


def test_paper_mode_intervenes_mid_episode(paper_file):
    rec = open_recording(paper_file)
    T = TINY["horizon"]
    for t in rec.triplets():
        ep = rec.episode(t.factual_episode)
        assert t.factual_episode == t.counterfactual_episode and len(ep) == 2 * T - 1
        np.testing.assert_array_equal(t.ab, ep.observations[1 : T + 1])
        assert t.intervention.episode_step == T and t.intervention.intervention.scope == "step"
        goal = LAYOUT.slice("goal_block.cartesian_position")
        assert not np.array_equal(t.c[goal], t.ab[-1][goal])
        np.testing.assert_array_equal(t.d, ep.observations[T + 1 :])
    masses = [t.confounders["block_mass"] for t in rec.triplets()]
    assert masses[0] == masses[1] != masses[2]  # one mass per epoch of 2 triplets


def test_paper_triplets_name_their_mid_episode_intervention(paper_file):
    for t in open_recording(paper_file).triplets():
        assert t.intervention.intervention.scope == "step"
        assert t.intervention.episode_step == len(t.ab)
        np.testing.assert_array_equal(np.asarray(t.intervention.observation, np.float32), t.c)
