"""Prediction metrics of a CF model on a set of triplets, beside the copy-C baseline."""

from __future__ import annotations

import numpy as np

from cfmodels import predict
from cfmodels.dataset import TripletSet
from cfmodels.model import CFModel
from cfmodels.normaliser import Normaliser, moving_dims


def _mse(pred: np.ndarray, target: np.ndarray, mask: np.ndarray | None = None) -> float:
    err = np.square(pred.astype(np.float64) - target)
    return float(err[..., mask].mean() if mask is not None else err.mean())


def prediction_metrics(model: CFModel, data: TripletSet, seed: int) -> dict:
    """MSE of the predicted D against the recorded D, in raw observation units, averaged over
    every (triplet, step, dim) or over the ``moving`` dims (those that change within D in
    ``data``); the same for copy-C (D = C at every step), for U zeroed and for U shuffled across
    triplets; ``*_z`` variants in z-units of ``data``'s own per-dim statistics (the same for
    every model, so presets compare); per-dim MSE by observation name."""
    steps = data.horizon - 1
    u = predict.infer_u(model, data.ab)
    pred = predict.rollout(model, data.c, u, steps)
    copy_c = np.broadcast_to(data.c[:, None], data.d.shape)
    zeroed = predict.rollout(model, data.c, np.zeros_like(u), steps)
    shuffled = predict.rollout(
        model, data.c, u[np.random.default_rng(seed).permutation(len(u))], steps
    )
    moving = moving_dims(data.d)
    stats = Normaliser.fit(data.ab, data.c, data.d)
    z = lambda x: (x - stats.mean) / stats.std  # noqa: E731
    names = model.layout.names()
    per_dim = np.square(pred.astype(np.float64) - data.d).mean(axis=(0, 1))
    per_dim_copy = np.square(copy_c.astype(np.float64) - data.d).mean(axis=(0, 1))
    return {
        "triplets": len(data),
        "val_mse": _mse(pred, data.d),
        "copy_c_mse": _mse(copy_c, data.d),
        "val_mse_moving": _mse(pred, data.d, moving),
        "copy_c_mse_moving": _mse(copy_c, data.d, moving),
        "u_zero_mse_moving": _mse(zeroed, data.d, moving),
        "u_shuffled_mse_moving": _mse(shuffled, data.d, moving),
        "val_mse_moving_z": _mse(z(pred), z(data.d), moving),
        "copy_c_mse_moving_z": _mse(z(copy_c), z(data.d), moving),
        "u_zero_mse_moving_z": _mse(z(zeroed), z(data.d), moving),
        "u_shuffled_mse_moving_z": _mse(z(shuffled), z(data.d), moving),
        "moving_dims": [names[i] for i in np.flatnonzero(moving)],
        "per_dim_mse": {names[i]: float(per_dim[i]) for i in range(len(names))},
        "per_dim_copy_c_mse": {names[i]: float(per_dim_copy[i]) for i in range(len(names))},
    }
