"""causalcf-iter: record triplets with the current agent, refit the CF model from its last
weights on them, and hand the agent the new representation.

Each refit is three public library calls: :func:`cfdata.record` with the agent as actor,
:func:`cfmodels.fit` with ``init=``, and :meth:`cfmodels.CausalRepresentation.load`. Its state
(the iteration counter, the active CF model and the history) is saved with every checkpoint,
so a resumed run carries on with the next iteration.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

import cfdata
import cfmodels
from cfdata.base import jsonfile
from cftrain.common.build import build_agent
from cftrain.common.config import TrainConfig
from cftrain.common.runfolder import RunFolder

STATE_FILE = "iteration.json"


@dataclass
class IterationState:
    """What a run changes besides SAC: the representation it appends and, with causalcf-iter,
    the CF model it comes from and the refits so far."""

    rep: np.ndarray | None = None
    cf_dir: Path | None = None
    iteration: int = 0
    history: list[dict] = field(default_factory=list)

    def save(self, folder: Path) -> None:
        data = asdict(self)
        data["rep"] = None  # stored as rep.npy beside it
        data["cf_dir"] = str(self.cf_dir) if self.cf_dir else None
        jsonfile.write(folder / STATE_FILE, data)

    @classmethod
    def load(cls, folder: Path, rep: np.ndarray | None) -> IterationState:
        """The state saved in a checkpoint folder (older checkpoints: iteration 0)."""
        path = folder / STATE_FILE
        if not path.is_file():
            return cls(rep=rep, cf_dir=folder / "cf" if (folder / "cf").is_dir() else None)
        data = jsonfile.read(path)
        cf_dir = folder / "cf" if (folder / "cf").is_dir() else None
        return cls(
            rep=rep, cf_dir=cf_dir, iteration=int(data["iteration"]), history=data["history"]
        )


class Refit:
    """The refit an :class:`cftrain.training.callbacks.Iteration` callback calls at ``step``."""

    def __init__(self, cfg: TrainConfig, run: RunFolder, state: IterationState, wrapper) -> None:
        self.cfg = cfg
        self.run = run
        self.state = state
        self.wrapper = wrapper

    def __call__(self, model, step: int) -> None:
        cfg = self.cfg
        state = self.state
        k = state.iteration + 1
        current = Path(state.cf_dir or cfg.cf_model)
        rep = cfmodels.CausalRepresentation.load(current)
        triplets = self._record(model, rep, k)
        out = self.run.root / "cf" / f"iter-{k:03d}"
        fit_cfg = replace(
            rep.loaded.config, epochs=cfg.iter_epochs, seed=cfg.seed + k, holdout="none"
        )
        result = cfmodels.fit(
            [triplets], replace(fit_cfg, device="cpu"), out, force=True, init=current
        )
        new = cfmodels.CausalRepresentation.load(out)
        state.cf_dir = out
        state.iteration = k
        state.rep = new.constant
        if self.wrapper is not None:
            self.wrapper.update(new)
        state.history.append(
            {
                "step": step,
                "iteration": k,
                "triplets": str(triplets),
                "model": str(out),
                "val_mse_moving": result.metrics["val_mse_moving"],
                "copy_c_mse_moving": result.metrics["copy_c_mse_moving"],
            }
        )
        self.run.iterations.mkdir(parents=True, exist_ok=True)
        jsonfile.write(self.run.iterations / "history.json", state.history)

    def _record(self, model, rep, k: int) -> Path:
        """``iter_triplets`` triplets with the agent acting as it trains: with its arm's vector
        (the constant U, per-episode vectors), or with U from a probe of each episode's start."""
        cfg = self.cfg
        arm = cfg.arm
        pool = arm.pool(self.run.root, cfg, rep)
        probe = arm.recording_encoder(cfg, rep)
        agent = build_agent(cfg, model, rep, pool, self.state.rep, cfg.seed * 1000 + k, probe)
        path = self.run.iterations / f"iter-{k:03d}.mcap"
        rec = cfdata.RecordConfig(
            task=cfg.task,
            count=cfg.iter_triplets,
            horizon=rep.horizon,
            seed=cfg.seed * 1000 + k,
            out=path,
        )
        self.run.iterations.mkdir(parents=True, exist_ok=True)
        return cfdata.record(rec, actor=agent, force=True)[0]
