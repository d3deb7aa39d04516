"""``python -m cfmodels``: the ``cfmodels`` command."""

from cfdata._entry import cfmodels

cfmodels()
