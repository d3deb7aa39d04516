"""A fit's per-epoch scalars for TensorBoard (``cfmodels fit --tensorboard``): ``OUT/tensorboard``.

Each epoch's record (:meth:`cfmodels.fitting.Trainer.run_epoch`) becomes ``train/<term>``,
``val/<term>`` and ``time/epoch_seconds`` at step = the epoch number, written after the epoch's
checkpoint, so a resumed fit continues the same curves without repeating an epoch.
"""

from __future__ import annotations

from pathlib import Path
from types import TracebackType

TB_DIR = "tensorboard"


class EpochLog:
    """Writes epoch records to ``folder`` (``None``: writes nothing)."""

    def __init__(self, folder: Path | None) -> None:
        self.writer = None
        if folder is not None:
            # torch, tensorboard: imported where used, not at start-up
            from torch.utils.tensorboard import SummaryWriter

            self.writer = SummaryWriter(str(folder))

    def epoch(self, record: dict) -> None:
        if self.writer is None:
            return
        step = int(record["epoch"])
        for split in ("train", "val"):
            for term, value in record[split].items():
                self.writer.add_scalar(f"{split}/{term}", float(value), step)
        self.writer.add_scalar("time/epoch_seconds", float(record["seconds"]), step)
        self.writer.flush()

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()

    def __enter__(self) -> EpochLog:
        return self

    def __exit__(
        self, kind: type | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()
