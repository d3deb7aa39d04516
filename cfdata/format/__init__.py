"""The recording format, as the base install reads and writes it.

The schema (one module shared by writer and reader), the typed recording header, the codec of
episode blocks, the records a reader returns, the writer, the reader, integrity checks,
manifests and remote storage, recovery of torn files, summaries, cards and statistics, and the
data model of targets, interventions, tasks and the observation layout.

May import :mod:`cfdata.base` and :mod:`cfdata.shell`; never the simulator, torch, gym, SB3,
Ray or rerun.
"""
