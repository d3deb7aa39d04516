"""Options of ``cfmodels viz``: the view's, the model and the figure (imports nothing heavy)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from cfdata.base.options import option
from cfdata.viz.config import ViewConfig


@dataclass(frozen=True)
class VizConfig(ViewConfig):
    """A CF model's predictions against the truth: the view's options, the model, the figure."""

    model: Path | None = option(None, "model folder made by `cfmodels fit` (required)")
    png: Path | None = option(None, "trajectory figure (default: the output with .png)")
    no_png: bool = option(False, "do not write the figure")

    @property
    def figure(self) -> Path | None:
        return None if self.no_png else (self.png or self.output.with_suffix(".png"))
