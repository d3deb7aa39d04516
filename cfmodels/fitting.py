"""``cfmodels fit``: train the CF model on recorded triplets, checkpoint, resume, evaluate."""

from __future__ import annotations

import copy
import hashlib
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from cfdata.base import jsonfile
from cfdata.base.errors import ConfigError
from cfdata.base.lock import output_lock
from cfdata.base.outputs import check_output_folder, move_aside
from cfmodels import checkpoint, dataset, native
from cfmodels.config import FitConfig
from cfmodels.errors import CheckpointError, FitError
from cfmodels.evaluate import fit_metrics, flat_u
from cfmodels.model import CFModel
from cfmodels.normaliser import Normaliser
from cfmodels.objectives import Objective
from cfmodels.plot import plot_history
from cfmodels.tblog import TB_DIR, EpochLog

#: ``progress(batches_done, running_terms)`` after every batch.
Progress = Callable[[int, dict[str, float]], None]


#: Fewer validation triplets than this make the fit's validation figures noise (warned).
MIN_VALIDATION = 50


@dataclass
class FitResult:
    out: Path
    metrics: dict
    epochs_run: int


def device_for(name: str) -> torch.device:
    """``auto`` (CUDA when available), ``cpu``, ``cuda`` or ``cuda:N``."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        device = torch.device(name)
    except RuntimeError:
        raise ConfigError(f"unknown device {name!r}; use auto, cpu or cuda") from None
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ConfigError("--device cuda was asked for, but CUDA is not available here")
    return device


def fingerprint(data: dataset.TripletSet) -> str:
    """Hash of the triplet arrays: a resumed fit must see the same data."""
    h = hashlib.blake2b(digest_size=16)
    for a in (data.ab, data.c, data.d):
        h.update(np.ascontiguousarray(a).data)
    return h.hexdigest()


def build(cfg: FitConfig, train: dataset.TripletSet) -> tuple[CFModel, Objective]:
    """The model and objective at their seeded initialisation."""
    stats = Normaliser.fit(train.ab, train.c, train.d, scale=cfg.model.normalise)
    torch.manual_seed(cfg.seed)
    model = CFModel(cfg.model, stats, checkpoint.layout_of(train.layout))
    return model, Objective(model, cfg.loss)


def adam(params: list[torch.nn.Parameter], lr: float) -> torch.optim.Adam:
    """The fit's optimiser: Adam with its update as one fused kernel per parameter (``fused``;
    PyTorch's default on the CPU loops over the parameters op by op: 0.29 against 0.86 ms a
    step for ``foreach`` and the default model)."""
    return torch.optim.Adam(params, lr=lr, fused=True)


def batches_per_epoch(n: int, batch_size: int) -> int:
    return -(-n // batch_size)


class Trainer:
    """One optimiser for the whole run; epoch ``e`` visits the training triplets in an order drawn
    from ``(seed, e)`` alone, so a resumed run repeats an uninterrupted one exactly."""

    def __init__(self, cfg: FitConfig, train: dataset.TripletSet, val: dataset.TripletSet):
        self.cfg = cfg
        self.device = device_for(cfg.device)
        self.model, self.objective = build(cfg, train)
        self.model.to(self.device)
        self.objective.to(self.device)
        native.kernels()  # a machine's first fit builds the C++ loops here, before any clock
        params = [*self.model.parameters(), *self.objective.parameters()]
        self.opt = adam(params, cfg.lr)
        self.train = self._tensors(train)
        self.val = self._tensors(val)
        self.epoch = 0
        self.history: list[dict] = []
        self.best_epoch = -1
        self.best_val = float("inf")
        self.best_model = copy.deepcopy(self.model.state_dict())

    def _tensors(self, data: dataset.TripletSet) -> tuple[torch.Tensor, ...]:
        return tuple(
            torch.as_tensor(np.ascontiguousarray(a), device=self.device)
            for a in (data.ab, data.c, data.d)
        )

    def run_epoch(self, progress: Progress | None) -> dict:
        t0 = time.perf_counter()
        gen = torch.Generator().manual_seed(self.cfg.seed * 100_003 + self.epoch)
        order = torch.randperm(len(self.train[0]), generator=gen).to(self.device)
        self.model.train()
        sums: dict[str, float] = {}
        batches = order.split(self.cfg.batch_size)
        for i, idx in enumerate(batches, 1):
            self.opt.zero_grad(set_to_none=True)
            loss, terms = self.objective(self.model, *(a[idx] for a in self.train))
            if not torch.isfinite(loss):
                raise FitError(
                    f"the loss became {loss.item()} in epoch {self.epoch + 1}, batch {i}; the "
                    "last finished epoch is kept: try a lower --lr"
                )
            loss.backward()
            self.opt.step()
            for k, v in {"loss": float(loss.detach()), **terms}.items():
                sums[k] = sums.get(k, 0.0) + v
            if progress:
                progress(1, {k: v / i for k, v in sums.items()})
        val = self.validate()
        record = {
            "epoch": self.epoch + 1,
            "train": {k: v / len(batches) for k, v in sums.items()},
            "val": val,
            "seconds": time.perf_counter() - t0,
        }
        if val["loss"] < self.best_val:
            self.best_epoch = self.epoch + 1
            self.best_val = val["loss"]
            self.best_model = copy.deepcopy(self.model.state_dict())
        self.history.append(record)
        self.epoch += 1
        return record

    @torch.no_grad()
    def validate(self) -> dict[str, float]:
        """The training objective on the validation triplets (label-free), in fixed batches of the
        training batch size so that contrastive terms compare with the training ones."""
        self.model.eval()
        sums: dict[str, float] = {}
        n = len(self.val[0])
        size = self.cfg.batch_size
        for start in range(0, n, size):
            part = [a[start : start + size] for a in self.val]
            loss, terms = self.objective(self.model, *part)
            for k, v in {"loss": float(loss.detach()), **terms}.items():
                sums[k] = sums.get(k, 0.0) + v * len(part[0])
        return {k: v / n for k, v in sums.items()}

    def state(self, data_key: str) -> dict:
        return {
            "format": checkpoint.FORMAT,
            "version": checkpoint.VERSION,
            "kind": "training-state",
            "config": json.dumps(self.cfg.to_json()),
            "data": data_key,
            "epoch": self.epoch,
            "history": json.dumps(self.history),
            "model": self.model.state_dict(),
            "objective": self.objective.state_dict(),
            "optimizer": self.opt.state_dict(),
            "best_epoch": self.best_epoch,
            "best_val": self.best_val,
            "best_model": self.best_model,
        }

    def start_from(self, loaded: checkpoint.LoadedModel) -> None:
        """Start from a fitted model's weights and statistics (same architecture: checked by
        :func:`_initial`)."""
        self.model.load_state_dict(loaded.model.state_dict())
        self.best_model = copy.deepcopy(self.model.state_dict())

    def restore(self, state: dict, data_key: str) -> None:
        saved = FitConfig.from_json(json.loads(state["config"]))
        if _resumable(saved) != _resumable(self.cfg):
            raise CheckpointError("cannot resume: the checkpoint was made with another config")
        if state["data"] != data_key:
            raise CheckpointError("cannot resume: the checkpoint was trained on other triplets")
        self.model.load_state_dict(state["model"])
        self.objective.load_state_dict(state["objective"])
        self.opt.load_state_dict(state["optimizer"])
        self.epoch = int(state["epoch"])
        self.history = json.loads(state["history"])
        self.best_epoch = int(state["best_epoch"])
        self.best_val = float(state["best_val"])
        self.best_model = state["best_model"]


def _resumable(cfg: FitConfig) -> dict:
    """The config fields a resumed run must share with the original (all but epochs, device)."""
    data = cfg.to_json()
    data.pop("epochs")
    data.pop("device")
    return data


def prepare_out(out: Path, resume: bool, force: bool) -> None:
    state = out / checkpoint.STATE_FILE
    if state.exists() and not (resume or force):
        raise CheckpointError(
            f"{out} already holds a fit; pass --resume to continue it or --force to start over"
        )
    if resume and not state.exists():
        raise CheckpointError(f"{out}: nothing to resume (no {checkpoint.STATE_FILE})")


def fit(
    files: list,
    cfg: FitConfig,
    out: Path,
    *,
    resume: bool = False,
    force: bool = False,
    cache_dir: Path | None = None,
    progress: Progress | None = None,
    on_start: Callable[[int], None] | None = None,
    init: Path | None = None,
    allow_incomplete: bool = False,
    tensorboard: bool = False,
) -> FitResult:
    """Fit on the triplets of ``files``; write the model folder ``out`` (created once the data
    has loaded, so bad input leaves nothing behind).

    ``on_start(total_batches)`` is called once the data is loaded, before the first batch.
    ``init``: a model folder to start from (its weights and training statistics; the same
    architecture), e.g. to refit on new triplets. ``tensorboard``: also write each epoch's
    losses to ``out/tensorboard`` (:mod:`cfmodels.tblog`).
    """
    cfg = cfg.validate()
    out = Path(out)
    check_output_folder(out)
    with output_lock(out):
        prepare_out(out, resume, force)
        data = dataset.load(files, cache_dir, allow_incomplete)
        start = _initial(init, cfg) if init is not None and not resume else None
        if force and not resume and out.is_dir() and any(out.iterdir()):
            move_aside(out)  # the fit it replaces, kept as OUT.replaced-N (as `cftrain sac`)
        tb = out / TB_DIR if tensorboard else None
        return _fit(data, cfg, out, resume, progress, on_start, start, tb)


def _initial(init: Path, cfg: FitConfig) -> checkpoint.LoadedModel:
    """The model ``--init`` names, checked before the output folder is touched."""
    loaded = checkpoint.load_model(init)
    if loaded.config.model != cfg.model:
        raise CheckpointError("the initial model has another architecture than this fit")
    return loaded


def _fit(data, cfg, out, resume, progress, on_start, start=None, tb=None) -> FitResult:
    """The fit itself; ``start``: the model to start from (:func:`_initial`)."""
    sp = dataset.split(data, cfg.seed, cfg.val_fraction, cfg.holdout, cfg.holdout_fraction)
    train = data.subset(sp.train)
    val = data.subset(sp.val)
    trainer = Trainer(cfg, train, val)
    key = fingerprint(data)
    if resume:
        trainer.restore(checkpoint.read(out / checkpoint.STATE_FILE), key)
    elif start is not None:
        trainer.start_from(start)
    out.mkdir(parents=True, exist_ok=True)  # once every input checks out
    jsonfile.write(out / "config.json", cfg.to_json())
    per_epoch = batches_per_epoch(len(train), cfg.batch_size)
    if on_start:
        on_start(per_epoch * max(cfg.epochs - trainer.epoch, 0))
    start_epoch = trainer.epoch
    with EpochLog(tb) as log:
        while trainer.epoch < cfg.epochs:
            record = trainer.run_epoch(progress)
            checkpoint.save_atomic(trainer.state(key), out / checkpoint.STATE_FILE)
            log.epoch(record)
    trainer.model.load_state_dict(trainer.best_model)
    checkpoint.save_atomic(
        checkpoint.model_record(trainer.model, cfg, data.task, data.horizon),
        out / checkpoint.MODEL_FILE,
    )
    initial = build(cfg, train)[0].to(trainer.device)
    metrics = fit_metrics(
        trainer.model, initial, cfg, data, sp, trainer.history, trainer.best_epoch
    )
    if len(val) < MIN_VALIDATION:
        metrics["warnings"] = [
            f"only {len(val)} validation triplets: below about {MIN_VALIDATION} the validation "
            "loss, the model selection and the U probes mean little; record more triplets"
        ]
    write_outputs(out, metrics, flat_u(trainer.model, train.ab).mean(axis=0))
    return FitResult(out, metrics, trainer.epoch - start_epoch)


def write_outputs(out: Path, metrics: dict, constant_u: np.ndarray) -> None:
    """The fit's own files beside the model: ``metrics.json`` (strict JSON: a NaN is
    ``null``), ``causal_rep.npy`` (mean U over the training triplets, (K*H,)), ``curves.png``."""

    jsonfile.write(out / "metrics.json", metrics)
    checkpoint.save_rep(out, constant_u)
    plot_history(metrics["history"], out / "curves.png")
