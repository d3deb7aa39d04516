"""``cfdata recover``: rewrite a partial recording as a clean, indexed file and re-read it."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from cfdata.base.atomic import partial_path, replacing
from cfdata.base.errors import ConfigError, CorruptRecordingError
from cfdata.base.lock import output_lock
from cfdata.base.outputs import check_file
from cfdata.format import schema
from cfdata.format.denormalise import Denormaliser
from cfdata.format.reader import Recording, open_recording
from cfdata.format.writer import RecordingWriter

#: The name a recovery writes under before it renames the finished file.
RECOVERING_SUFFIX = ".recovering"


def default_output(path: Path) -> Path:
    name = path.name.removesuffix(schema.PARTIAL_SUFFIX)
    if name == path.name:
        name = path.stem + ".recovered.mcap"
    return path.with_name(name)


def recover(path: str | Path, out: str | Path | None = None, force: bool = False) -> Recording:
    """Rewrite every complete episode of ``path`` into ``out`` and return the re-read output.

    The input is never opened for writing: the output is written under a temporary name of its
    own (never the input's, which may itself be ``NAME.mcap.partial``), re-read, then renamed;
    a recovery killed at any moment leaves the input as it was.
    """
    src = open_recording(path)
    dst = Path(out) if out is not None else default_output(src.path)
    if dst.resolve() == src.path.resolve():
        raise ConfigError(f"--out {dst} is the input file")
    check_file(dst, force, ".mcap")
    with output_lock(dst):
        return _rewrite(src, dst)


def _rewrite(src: Recording, dst: Path) -> Recording:
    # one name per output, written under its lock: a killed recovery's leftover is replaced by
    # the next recovery of the same output, never left beside it
    temp = partial_path(dst, RECOVERING_SUFFIX)
    if temp.resolve() == src.path.resolve():  # pragma: no cover - a name no writer uses
        raise ConfigError(f"{temp} is the input file")
    temp.unlink(missing_ok=True)  # a killed recovery's leftover (ours: the lock is held)
    h = src.header
    denorm = Denormaliser.from_header(h)
    episodes = list(src.episodes())
    links = {}
    for link in src.triplet_links():
        links.setdefault(max(link.factual_episode, link.counterfactual_episode), []).append(link)
    with replacing(dst, RECOVERING_SUFFIX) as temp:
        # finished and indexed, still under its temporary name
        with RecordingWriter(
            dst, replace(h, recovered_from=src.path.name), denorm, partial=temp
        ) as w:
            for ep in episodes:
                w.write_episode(ep, links.get(ep.episode, []))
            w.close(rename=False)
        again = open_recording(temp)
        if len(list(again.episodes())) != len(episodes):
            raise CorruptRecordingError(f"{dst}: recovered file did not re-read correctly")
    return open_recording(dst)
