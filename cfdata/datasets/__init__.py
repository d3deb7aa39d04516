"""Recordings as datasets: several files read as one (:mod:`~cfdata.datasets.dataset`),
manifests of sharded recordings, remote storage through pyarrow.fs, and the one reading of a
command's file arguments (:mod:`~cfdata.datasets.sources`).

May import :mod:`cfdata.format`, :mod:`cfdata.data` and :mod:`cfdata.base`.
"""
