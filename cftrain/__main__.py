"""``python -m cftrain``: the ``cftrain`` command."""

from cfdata._entry import cftrain

cftrain()
