"""What a recording mode is: the interface every module of :mod:`cfdata.recording.modes`
implements, and what an item of it gives."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

from cfdata.base.errors import ConfigError
from cfdata.data.records import Episode, TripletLink
from cfdata.data.targets import Target

if TYPE_CHECKING:
    from cfdata.recording.config import RecordConfig
    from cfdata.recording.items import ItemGenerator


@dataclass
class ItemResult:
    """The finished episodes of one item, and its triplet links (none for plain episodes)."""

    episodes: list[Episode]
    links: list[TripletLink]


class RecordingMode:
    """One mode. Subclasses set the class attributes and write :meth:`item`.

    ``name``: the ``--mode``; ``default_confounders``:
    what ``--confounders default`` latches; ``needs_do_intervention``: ``--intervene none`` is
    refused; ``same_start``: A and C start from one latched state, so ``cfdata validate`` checks
    that they differ only where the do-intervention acts; ``counts``: what ``--count`` counts.
    """

    name: ClassVar[str]
    default_confounders: ClassVar[tuple[Target, ...]] = ()
    needs_do_intervention: ClassVar[bool] = True
    same_start: ClassVar[bool] = False
    counts: ClassVar[str] = "triplets"

    def __repr__(self) -> str:
        return f"<recording mode {self.name}>"

    def check(self, cfg: RecordConfig) -> None:
        """The rules a config of this mode keeps (one-line ConfigError otherwise). By default:
        the do-intervention is not also a latched confounder, and a range names only a latched
        confounder."""
        if cfg.intervene in cfg.confounders:
            raise ConfigError(
                f"{cfg.intervene} cannot be both a confounder and the do-intervention"
                + self.both_hint
            )
        unlatched = [str(r) for r in cfg.confounder_range if r.target not in cfg.confounders]
        if unlatched:
            raise ConfigError(
                f"a range for a confounder that is not latched: {', '.join(unlatched)}"
            )

    #: Added to the refusal of a do-intervention that is also a confounder.
    both_hint: ClassVar[str] = ""

    def item(self, gen: ItemGenerator, index: int, seed: int) -> ItemResult:
        """Item ``index`` (seeded ``seed``) of the recording ``gen`` makes."""
        raise NotImplementedError
