"""The MCAP file itself, as the base install reads and writes it: the schema (one module shared
by writer and reader), the typed recording header, the codec of episode blocks, the writer and
its scene channels, the reader, bounded reads, integrity checks and recovery of torn files.

May import :mod:`cfdata.data` and :mod:`cfdata.base`; never the simulator, torch, gym, SB3,
Ray or rerun.
"""
