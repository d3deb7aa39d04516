"""Model folders: the trained model with its config and layout, and the resumable training state.

A model folder holds ``model.pt`` (the model selected on the validation objective),
``checkpoint.pt`` (the training state after the last finished epoch), ``metrics.json``,
``curves.png``, ``config.json`` and ``causal_rep.npy``. Both ``.pt`` files are written to a
temporary name and renamed, so a killed fit never leaves a half-written one.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from cfdata.base.arrays import load_npy
from cfdata.base.atomic import replacing
from cfdata.base.silence import no_warnings_from
from cfdata.data.layout import ObservationLayout
from cfmodels.config import FitConfig
from cfmodels.errors import CheckpointError
from cfmodels.model import CFModel
from cfmodels.normaliser import Normaliser

FORMAT = "cfmodels.model"
VERSION = 1
MODEL_FILE = "model.pt"
STATE_FILE = "checkpoint.pt"


def save_atomic(obj: dict, path: Path) -> None:
    """``torch.save`` whole or not at all."""
    with replacing(path) as tmp:
        torch.save(obj, tmp)


def model_record(model: CFModel, cfg: FitConfig, task: str, horizon: int) -> dict:
    """What ``model.pt`` holds: enough to rebuild the model without the training data."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "config": json.dumps(cfg.to_json()),
        "layout": json.dumps(model.layout.to_json()),
        "task": task,
        "horizon": horizon,
        "model": model.state_dict(),
    }


def _stats(state: dict) -> Normaliser:
    return Normaliser(
        mean=state["mean"].cpu().numpy(),
        std=state["std"].cpu().numpy(),
        moving=state["moving"].cpu().numpy(),
    )


def read(path: Path) -> dict:
    """A checkpoint dict, or a one-line CheckpointError."""
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint")
    try:
        with no_warnings_from("torch"):  # its note on the file's pickle protocol
            obj = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # truncated zip, not a torch file, unpickling refused
        raise CheckpointError(f"{path}: corrupt checkpoint ({type(exc).__name__})") from None
    if not isinstance(obj, dict) or obj.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not a cfmodels checkpoint")
    if obj.get("version") != VERSION:
        raise CheckpointError(f"{path}: checkpoint version {obj.get('version')} is not supported")
    return obj


@dataclass(frozen=True)
class LoadedModel:
    model: CFModel
    config: FitConfig
    task: str
    horizon: int
    layout: str


def load_model(folder: str | Path, device: str = "cpu") -> LoadedModel:
    """Rebuild the model in ``folder/model.pt`` (or a ``.pt`` path) for this layout."""
    folder = Path(folder)
    path = folder / MODEL_FILE if folder.is_dir() else folder
    if not folder.exists():
        raise CheckpointError(f"{folder}: no such model folder")
    obj = read(path)
    try:
        layout = ObservationLayout.from_json(json.loads(obj["layout"]))
        cfg = FitConfig.from_json(json.loads(obj["config"]))
        bad = [
            k for k, v in obj["model"].items() if v.is_floating_point() and not v.isfinite().all()
        ]
        if bad:
            raise CheckpointError(f"{path}: non-finite weights ({', '.join(bad[:3])})")
        model = CFModel(cfg.model, _stats(obj["model"]), layout)
        model.load_state_dict(obj["model"])
        task = str(obj["task"])
        horizon = int(obj["horizon"])
    except (KeyError, TypeError, ValueError, RuntimeError, AttributeError) as exc:
        raise CheckpointError(f"{path}: checkpoint does not match the model ({exc!r})") from None
    model.eval()
    return LoadedModel(model.to(device), cfg, task, horizon, obj["layout"])


def load_array(path: Path, ndim: int = 1) -> np.ndarray:
    """A saved representation (``causal_rep.npy``, ``rep.npy``): a plain, finite float array of
    ``ndim`` dimensions, never unpickled; anything else is a one-line CheckpointError."""
    try:
        array = load_npy(path)
    except (OSError, ValueError, EOFError) as exc:
        why = "it holds pickled objects, never loaded" if "pickle" in str(exc) else "unreadable"
        raise CheckpointError(f"{path}: not a plain numpy array file ({why})") from None
    if not isinstance(array, np.ndarray) or array.dtype.kind != "f" or array.ndim != ndim:
        raise CheckpointError(
            f"{path}: expected a {ndim}-d float array, got {array.dtype} {array.shape}"
        )
    if not np.isfinite(array).all():
        raise CheckpointError(f"{path}: the array has non-finite values")
    return array


def layout_of(record: str) -> ObservationLayout:
    """The layout of a JSON layout record (a recording's or a model's); one-line error."""
    try:
        return ObservationLayout.from_json(json.loads(record))
    except (ValueError, TypeError, KeyError) as exc:
        raise CheckpointError(f"an observation layout that cannot be read ({exc})") from None


def check_layout(loaded: LoadedModel, data_layout: str) -> None:
    """Refuse recordings whose observation layout (JSON) differs from the model's (a record
    written before layouts named their blocks reads as pushing's)."""
    if layout_of(data_layout) != layout_of(loaded.layout):
        raise CheckpointError("the recordings have another observation layout than the model")


def check_horizon(loaded: LoadedModel, horizon: int) -> None:
    """Refuse triplets of another horizon T than the model was fitted on."""
    if horizon != loaded.horizon:
        raise CheckpointError(
            f"the model was fitted on T = {loaded.horizon}, the recordings have T = {horizon}"
        )


def save_rep(folder: Path, rep: np.ndarray) -> None:
    np.save(folder / "causal_rep.npy", rep.astype(np.float32))
