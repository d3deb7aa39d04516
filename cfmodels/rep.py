"""The causal representation: U inferred from AB windows by a fitted CF model.

``CausalRepresentation.load(folder)`` gives U for one window (per episode, as an agent uses it)
or for many, and ``constant``: the paper's single vector appended to every observation, stored as
``causal_rep.npy`` = the mean of U over the fit's training triplets, shape (K*H,).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from cfdata.base.atomic import replacing_fresh
from cfdata.base.outputs import check_file
from cfmodels import checkpoint, dataset, predict
from cfmodels.checkpoint import check_horizon, check_layout
from cfmodels.errors import CheckpointError


class CausalRepresentation:
    """A fitted CF model's encoder: AB window(s) -> U, flattened to (K*H,) per window.

    Example:
        >>> import pathlib, tempfile
        >>> import numpy as np
        >>> from cfdata import RecordConfig, record
        >>> from cfmodels.config import preset
        >>> from cfmodels.fitting import fit
        >>> from cfmodels.rep import CausalRepresentation
        >>> tmp = pathlib.Path(tempfile.mkdtemp())
        >>> (data,) = record(RecordConfig(count=12, horizon=6, seed=3, out=tmp / "fit.mcap"))
        >>> cfg = preset("default", epochs=1, batch_size=4, val_fraction=0.25, holdout="none")
        >>> model_dir = fit([data], cfg, tmp / "model").out
        >>> rep = CausalRepresentation.load(model_dir)
        >>> rep.infer(np.zeros((rep.horizon, 56), np.float32)).shape  # (K*H,): K = 1, H = 64
        (64,)
    """

    def __init__(self, loaded: checkpoint.LoadedModel, constant: np.ndarray | None) -> None:
        self.loaded = loaded
        self.model = loaded.model
        self.constant = constant

    @classmethod
    def load(cls, folder: str | Path, device: str = "cpu") -> CausalRepresentation:
        loaded = checkpoint.load_model(folder, device)
        path = Path(folder) / "causal_rep.npy"
        constant = checkpoint.load_array(path) if path.is_file() else None
        return cls(loaded, constant)

    @property
    def dim(self) -> int:
        """K*H, the width of one representation."""
        return self.model.objects * self.model.cfg.hidden

    @property
    def horizon(self) -> int:
        """T, the window length the model was trained on."""
        return self.loaded.horizon

    def infer(self, ab: np.ndarray, progress: Callable[[int], None] | None = None) -> np.ndarray:
        """AB (T, D) -> U (K*H,), or (N, T, D) -> (N, K*H), float32 (``progress(n)`` after each
        batch of n windows)."""
        ab = np.asarray(ab, dtype=np.float32)
        if ab.ndim not in (2, 3) or ab.shape[-1] != self.model.tok.dim:
            raise CheckpointError(
                f"an AB window is (T, {self.model.tok.dim}) or (N, T, {self.model.tok.dim}), "
                f"got {ab.shape}"
            )
        u = predict.infer_u(self.model, ab if ab.ndim == 3 else ab[None], progress)
        u = u.reshape(len(u), -1)
        return u if ab.ndim == 3 else u[0]


def export_representations(
    files: list,
    model_dir: Path,
    out: Path,
    *,
    force: bool = False,
    cache_dir: Path | None = None,
    allow_incomplete: bool = False,
    on_start: Callable[[int], None] | None = None,
    progress: Callable[[int], None] | None = None,
) -> np.ndarray:
    """``cfmodels rep``: U (N, K*H) of every triplet of ``files`` written to ``out``: a bare
    ``.npy`` array, or a ``.parquet`` table with each triplet's recording and index beside its U
    (``recording``, ``triplet``, ``u`` as a fixed-size list of K*H float32).

    ``on_start(N)`` once the triplets are read, then ``progress(n)`` as they are encoded."""

    out = Path(out)
    if out.suffix not in (".npy", ".parquet"):
        raise CheckpointError(f"{out}: the output must be a .npy or .parquet file")
    check_file(out, force, out.suffix)
    representation = CausalRepresentation.load(model_dir)
    data = dataset.load(files, cache_dir, allow_incomplete)
    check_layout(representation.loaded, data.layout)
    check_horizon(representation.loaded, data.horizon)
    if on_start is not None:
        on_start(len(data.ab))
    u = representation.infer(data.ab, progress)
    with replacing_fresh(out) as tmp:  # a user's file beside it is never touched
        _write_u(u, data, out.suffix, tmp)
    return u


def _write_u(u: np.ndarray, data, suffix: str, tmp: Path) -> None:
    """U (N, d) as Parquet (recording, triplet, u) or as a .npy array."""
    if suffix == ".parquet":
        # pyarrow: imported where used, not at start-up
        import pyarrow as pa
        import pyarrow.parquet as pq

        names = np.array([Path(f).name for f in data.files])[data.source]
        flat = pa.array(u.astype(np.float32).ravel())
        table = pa.table(
            {
                "recording": pa.array(names).dictionary_encode(),
                "triplet": pa.array(data.triplet, pa.int64()),
                "u": pa.FixedSizeListArray.from_arrays(flat, u.shape[1]),
            }
        )
        pq.write_table(table, tmp)
    else:
        with open(tmp, "wb") as f:
            np.save(f, u)
