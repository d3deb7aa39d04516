"""Evaluation results kept protocol by protocol, so that an interrupted evaluation loses at most
the protocol it was in and ``--resume`` continues where it stopped.

Each finished protocol is written at once to ``OUT/NAME.partial/PROTOCOL.json`` with the
evaluation's identity (run, checkpoint, seed, episodes, ...). When every protocol is done the
final ``OUT/NAME`` is written and the partial folder removed. Every protocol is seeded on its
own, so a resumed evaluation gives the same numbers as an uninterrupted one.

- An existing final file is kept unless ``force``; with ``resume`` and the same identity it is
  returned as it is.
- An interrupted evaluation is refused unless ``resume`` (continue it; another identity is
  refused) or ``force`` (start over).

Example:
    >>> import pathlib, tempfile
    >>> tmp = pathlib.Path(tempfile.mkdtemp())
    >>> from cftrain.evaluation.protocol_log import ProtocolLog
    >>> log = ProtocolLog.open(tmp / "scores.json", {"seed": 0}, resume=False, force=False)
    >>> for name in ("P0", "P1"):
    ...     if name not in log.done:
    ...         log.save(name, {"full_integrated": {"mean": 0.5}})
    ...
    >>> sorted(log.finish({"label": "pretrained"}, ["P0", "P1"])["protocols"])
    ['P0', 'P1']
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass, field
from pathlib import Path

from cfdata.base import jsonfile
from cfdata.base.atomic import partial_path
from cfdata.base.errors import ConfigError, OutputError
from cfdata.base.outputs import check_folder


def _read(path: Path) -> dict:
    try:
        obj = jsonfile.read(path)
    except (OSError, ValueError):
        raise ConfigError(f"{path}: unreadable; pass --force to start over") from None
    if not isinstance(obj, dict):
        raise ConfigError(f"{path}: not an evaluation file; pass --force to start over")
    return obj


@dataclass
class ProtocolLog:
    """The results of one evaluation, protocol by protocol (see the module docstring)."""

    final: Path
    identity: dict
    #: protocol -> its result, for the protocols already finished.
    done: dict = field(default_factory=dict)
    #: the final file's content when a resumed evaluation was already complete.
    complete: dict | None = None

    @property
    def partial(self) -> Path:
        return partial_path(self.final)

    @classmethod
    def open(cls, final: Path, identity: dict, resume: bool, force: bool) -> ProtocolLog:
        log = cls(Path(final), jsonfile.finite(identity))
        check_folder(log.final.parent)
        if log.final.exists():
            if resume and not force:
                log.complete = log._same(_read(log.final), log.final)
                return log
            if not force:
                raise OutputError(f"{log.final} exists; pass --force to replace it")
        if log.partial.exists():
            if force:
                shutil.rmtree(log.partial)
            elif not resume:
                raise ConfigError(
                    f"an interrupted evaluation is in {log.partial}; pass --resume to continue it "
                    "or --force to start over"
                )
            else:
                for path in sorted(log.partial.glob("*.json")):
                    entry = log._same(_read(path), path)
                    log.done[entry["protocol"]] = entry["result"]
        return log

    def _same(self, obj: dict, path: Path) -> dict:
        if obj.get("identity") != self.identity:
            raise ConfigError(
                f"{path} was made with other settings ({obj.get('identity')}); pass --force to "
                "start over"
            )
        return obj

    def save(self, protocol: str, result: dict) -> None:
        """Keep one finished protocol's result (written at once)."""
        self.partial.mkdir(parents=True, exist_ok=True)
        entry = {"identity": self.identity, "protocol": protocol, "result": result}
        jsonfile.write(self.partial / f"{protocol}.json", entry)
        self.done[protocol] = result

    def finish(self, content: dict, order: list[str]) -> dict:
        """Write the final file: ``content`` with the identity and ``protocols`` (in ``order``);
        remove the partial folder. Returns what was written."""
        missing = [p for p in order if p not in self.done]
        if missing:
            raise ConfigError(f"protocols {missing} have no result yet")
        obj = {**content, "identity": self.identity, "protocols": {p: self.done[p] for p in order}}
        jsonfile.write(self.final, obj)
        shutil.rmtree(self.partial, ignore_errors=True)
        return obj
