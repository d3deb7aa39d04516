"""cftrain: SAC agents reading the causal representation, and their evaluation."""

from cfdata.world import import_gym_quietly

import_gym_quietly()
