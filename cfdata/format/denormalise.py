"""Observations back in physical units: CausalWorld normalises some values to [-1, 1] with
the bounds the recording header keeps."""

from __future__ import annotations

import numpy as np

from cfdata.format.header import RecordingHeader


class Denormaliser:
    """Maps normalised observations (N, D) back to physical units with the env's bounds."""

    def __init__(self, low: np.ndarray, high: np.ndarray, normalised: np.ndarray) -> None:
        self.low = low
        self.high = high
        self.normalised = normalised.astype(bool)

    @classmethod
    def from_header(cls, header: RecordingHeader) -> Denormaliser:
        """The denormaliser a recording's header describes (its bounds as float64)."""
        return cls(
            np.asarray(header.observation_low, dtype=np.float64),
            np.asarray(header.observation_high, dtype=np.float64),
            np.asarray(header.observation_normalised, dtype=bool),
        )

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        raw = obs.astype(np.float64)
        n = self.normalised
        raw[:, n] = (raw[:, n] + 1.0) / 2.0 * (self.high[n] - self.low[n]) + self.low[n]
        return raw
