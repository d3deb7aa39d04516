"""cftrain: SAC agents reading the causal representation, and their evaluation."""

from cfdata._causalworld import import_gym_quietly

import_gym_quietly()
