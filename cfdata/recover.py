"""``cfdata recover``: rewrite a partial recording as a clean, indexed file and re-read it."""

from __future__ import annotations

from pathlib import Path

from cfdata import schema
from cfdata.errors import ConfigError, CorruptRecordingError
from cfdata.reader import Recording, open_recording
from cfdata.writer import Denormaliser, RecordingWriter


def default_output(path: Path) -> Path:
    name = path.name.removesuffix(schema.PARTIAL_SUFFIX)
    if name == path.name:
        name = path.stem + ".recovered.mcap"
    return path.with_name(name)


def recover(path: str | Path, out: str | Path | None = None, force: bool = False) -> Recording:
    """Rewrite every complete episode of ``path`` into ``out`` and return the re-read output."""
    src = open_recording(path)
    dst = Path(out) if out is not None else default_output(src.path)
    if dst.resolve() == src.path.resolve():
        raise ConfigError(f"--out {dst} is the input file")
    if dst.exists() and not force:
        raise ConfigError(f"{dst} already exists (use --force to overwrite)")
    h = src.header
    denorm = Denormaliser.from_header(h)
    episodes = list(src.episodes())
    links = {}
    for link in src.triplet_links():
        links.setdefault(max(link.factual_episode, link.counterfactual_episode), []).append(link)
    with RecordingWriter(dst, {**h, "recovered_from": src.path.name}, denorm) as w:
        for ep in episodes:
            w.write_episode(ep, links.get(ep.episode, []))
    again = open_recording(dst)
    if not again.complete or len(list(again.episodes())) != len(episodes):
        raise CorruptRecordingError(f"{dst}: recovered file did not re-read correctly")
    return again
