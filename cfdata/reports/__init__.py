"""What is said about a recording: its summary (``cfdata info``), its card (what every field
means, in words) and its per-feature statistics.

May import :mod:`cfdata.datasets` and below; not the simulator.
"""
