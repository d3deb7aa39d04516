"""The base layer: what every other layer and both other tools use, and nothing else.

Errors, config-option parsing, files written whole (:mod:`~cfdata.base.atomic`), output locks,
output-folder checks, the cache folder, the table of install hints and output silencing. It
imports only the standard library, numpy (``arrays.py``) and platformdirs; never another cfdata
layer.
"""
