"""Everything ``metrics.json`` reports: prediction against copy-C, and probes of U."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

from cfdata.base.errors import ConfigError
from cfmodels import checkpoint, dataset, predict, probes
from cfmodels.config import FitConfig
from cfmodels.dataset import Split, TripletSet
from cfmodels.metrics import prediction_metrics
from cfmodels.model import CFModel


def flat_u(model: CFModel, ab: np.ndarray) -> np.ndarray:
    """U of every window, flattened: (N, K*H)."""
    u = predict.infer_u(model, ab)
    return u.reshape(len(u), -1)


def object_probes(
    model: CFModel, train: TripletSet, lt: dict, test: TripletSet, lv: dict
) -> dict[str, dict[str, float]]:
    """Ridge probes of every confounder from each object's own U (N, H), fitted on ``train`` and
    scored on ``test``, by the object's block (stacking2's ``tool_block_1``): an object's U
    should hold its own mass better than the other's."""
    u_train = predict.infer_u(model, train.ab)  # (N, K, H)
    u_test = predict.infer_u(model, test.ab)
    blocks = [b.prefix for b in model.layout.of_kind("object")]
    return {
        name: probes.probe(u_train[:, k], lt, u_test[:, k], lv)
        for k, name in enumerate(blocks[: model.objects])
    }


def probe_cv(x: np.ndarray, labels: dict[str, np.ndarray], folds: int = 5) -> dict[str, float]:
    """Ridge R^2 per label from out-of-fold predictions (for sets without a training split)."""
    fold = np.arange(len(x)) % folds
    out = {}
    for name, y in labels.items():
        pred = np.zeros(len(y))
        for k in range(folds):
            pred[fold == k] = probes.ridge_predict(x[fold != k], y[fold != k], x[fold == k])
        out[name] = probes.r2(pred, y)
    return out


def heldout_probe(u_train: np.ndarray, train: dict, u_held: np.ndarray, held: dict) -> dict:
    """Ridge probes fitted on the training U, applied to U of confounder values never trained
    on: mean absolute error, mean prediction against the true mean, and the training maximum
    (an R^2 inside the narrow held-out range says little)."""
    out = {}
    for name, y in held.items():
        pred = probes.ridge_predict(u_train, train[name], u_held)
        out[name] = {
            "mae": float(np.abs(pred - y).mean()),
            "pred_mean": float(pred.mean()),
            "true_mean": float(y.mean()),
            "train_max": float(train[name].max()),
        }
    return out


def evaluate(model: CFModel, data: TripletSet, seed: int) -> dict:
    """``cfmodels eval``: prediction metrics, and cross-validated U probes, on ``data``."""
    out = prediction_metrics(model, data, seed)
    labels = data.labels()
    if labels and len(data) >= 10:
        out["u_probe_r2_cv"] = probe_cv(flat_u(model, data.ab), labels)
        if model.objects > 1:  # each object's own U (N, H), by its block
            u = predict.infer_u(model, data.ab)
            blocks = [b.prefix for b in model.layout.of_kind("object")]
            out["u_object_probe_r2_cv"] = {
                name: probe_cv(u[:, k], labels) for k, name in enumerate(blocks[: model.objects])
            }
    return out


def probe_figures(
    trained: CFModel, initial: CFModel, train: TripletSet, test: TripletSet, seed: int
) -> dict:
    """The U probes and the two reference probes, fitted on ``train`` and scored on ``test``."""
    lt = train.labels()
    lv = test.labels()
    if not lt:
        return {}
    width = initial.objects * initial.cfg.hidden
    per_object = {}
    if trained.objects > 1:
        per_object = {
            "u_object_probe_r2": object_probes(trained, train, lt, test, lv),
            "u_object_probe_r2_random_init": object_probes(initial, train, lt, test, lv),
        }
    return {
        **per_object,
        "u_probe_r2": probes.probe(flat_u(trained, train.ab), lt, flat_u(trained, test.ab), lv),
        "u_probe_r2_random_init": probes.probe(
            flat_u(initial, train.ab), lt, flat_u(initial, test.ab), lv
        ),
        "ab_stats_probe_r2": probes.probe(
            probes.ab_statistics(train.ab), lt, probes.ab_statistics(test.ab), lv
        ),
        "ab_regressor_r2": probes.supervised_baseline(
            copy.deepcopy(initial).cpu(), width, train.ab, lt, test.ab, lv, seed
        ),
    }


def fit_metrics(
    model: CFModel,
    initial: CFModel,
    cfg: FitConfig,
    data: TripletSet,
    sp: Split,
    history: list[dict],
    best_epoch: int,
) -> dict:
    """Metrics of the selected ``model`` on the validation and held-out triplets (``initial``:
    the same model at its seeded initialisation, for the random-encoder probe). Computes and
    returns; :func:`cfmodels.fit` writes them."""
    train = data.subset(sp.train)
    val = data.subset(sp.val)
    held = data.subset(sp.heldout)
    metrics: dict = {
        "preset": cfg.preset,
        "data": {
            "files": list(data.files),
            "task": data.task,
            "mode": data.mode,
            "factual": data.factual,
            "horizon": data.horizon,
            "triplets": len(data),
            "train": len(train),
            "val": len(val),
            "heldout": len(held),
            "holdout": sp.holdout,
            **sp.describe(),
        },
        "epochs": len(history),
        "best_epoch": best_epoch,
        "train_seconds": sum(h["seconds"] for h in history),
        **prediction_metrics(model, val, cfg.seed),
        **probe_figures(model, initial, train, val, cfg.seed),
    }
    if len(held):
        labels = held.labels()
        metrics["data"]["holdout_min"] = float(labels[sp.holdout].min())
        metrics["heldout"] = {
            **prediction_metrics(model, held, cfg.seed),
            "u_probe": heldout_probe(
                flat_u(model, train.ab), train.labels(), flat_u(model, held.ab), labels
            ),
        }
    metrics["history"] = history
    return metrics


def evaluate_files(
    files: list,
    model_dir: Path,
    seed: int = 0,
    cache_dir: Path | None = None,
    allow_incomplete: bool = False,
) -> dict:
    """``cfmodels eval``: :func:`evaluate` of the model in ``model_dir`` on every triplet of
    ``files``, with the counts of triplets and files."""

    if seed < 0:
        raise ConfigError(f"--seed must be 0 or more, got {seed}")
    loaded = checkpoint.load_model(model_dir)
    data = dataset.load(files, cache_dir, allow_incomplete)
    checkpoint.check_layout(loaded, data.layout)
    checkpoint.check_horizon(loaded, data.horizon)
    return {"triplets": len(data), "files": len(data.files), **evaluate(loaded.model, data, seed)}
