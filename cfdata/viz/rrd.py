"""Writing an ``.rrd`` file safely, picking windows to show, and opening the viewer."""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from cfdata.base.atomic import partial_path
from cfdata.base.errors import ConfigError
from cfdata.base.outputs import check_file
from cfdata.data.interventions import InterventionEvent
from cfdata.data.records import Triplet
from cfdata.viz import require_rerun

APP_ID = "causalcf"

#: A batcher tick that never comes while a file is written (a century; representable on every
#: platform's monotonic clock).
_NO_TICK = datetime.timedelta(days=36_500)
_U64_MAX = 2**64 - 1


def batcher_config(rr):
    """Rerun's chunk batcher cutting chunks only when the stream is flushed.

    Bulk data goes out as ``send_columns`` chunks, made (and given their time-ordered ids) in the
    calling thread; ``log`` rows wait in the batcher, and a chunk of them gets its id in the
    batcher's thread when it is cut. A cut on the batcher's clock (every 200 ms by default) or on
    the size of its backlog happens at a moment the caller does not control, so the same data
    would come out in a different chunk order (and split differently) from one run to the next,
    the more so on a busy machine. Cut only by :func:`rrd_stream`'s closing flush, the same data
    gives the same chunks in the same order. Every threshold is set here, so no ``RERUN_FLUSH_*``
    variable changes that; the rows held are the few static ``log`` calls of a scene."""
    return rr.ChunkBatcherConfig(
        flush_tick=_NO_TICK,
        flush_num_bytes=_U64_MAX,
        flush_num_rows=_U64_MAX,
        chunk_max_rows_if_unsorted=8192,
    )


@contextlib.contextmanager
def rrd_stream(out: Path, recording_id: str, blueprint_fn, force: bool = False) -> Iterator:
    """Yield ``(rr, rec)``: a recording stream saved to ``out`` with the blueprint
    ``blueprint_fn(rrb)``. The file is written as ``out.partial`` and renamed when complete, so
    an interrupted export never leaves a half-written ``out`` (an existing one is kept)."""
    rr = require_rerun()
    # rerun, pyarrow: imported where used, not at start-up
    import rerun.blueprint as rrb

    out = Path(out)
    check_file(out, force, ".rrd")
    partial = partial_path(out)
    rec = rr.RecordingStream(APP_ID, recording_id=recording_id, batcher_config=batcher_config(rr))
    rec.save(partial, default_blueprint=blueprint_fn(rrb))
    try:
        rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        yield rr, rec
        rec.flush()
        rec.disconnect()
    except BaseException:
        rec.disconnect()
        partial.unlink(missing_ok=True)
        raise
    os.replace(partial, out)


def pick(
    count: int,
    wanted: list[int] | None,
    limit: int,
    what: str,
    source: Path,
    seed: int | None = None,
) -> list[int]:
    """Positions to show: ``wanted`` (checked against ``count``), else the first ``limit``, or
    ``limit`` drawn at random (in recording order) when ``seed`` is given."""
    if count == 0:
        raise ConfigError(f"{source}: no {what}s to show")
    if limit < 1:
        raise ConfigError(f"--limit must be at least 1, got {limit}")
    if not wanted:
        if seed is None:
            return list(range(min(count, limit)))
        rng = np.random.default_rng(seed)
        return sorted(rng.choice(count, size=min(count, limit), replace=False).tolist())
    bad = [i for i in wanted if not 0 <= i < count]
    if bad:
        raise ConfigError(
            f"{what} {bad[0]} is out of range: {source} has {count} {what}s (0-{count - 1})"
        )
    return list(dict.fromkeys(wanted))


def describe(ev: InterventionEvent) -> str:
    """``do(goal_pose = 0.05, 0.02, 0.03)`` (with ``refused`` when it was); the object named
    where the task has several (``do(tool_block_2.block_mass = 0.03)``)."""
    iv = ev.intervention
    text = f"do({iv.label} = {', '.join(f'{v:.4g}' for v in iv.value)})"
    return text if ev.accepted else text + " refused"


def describe_confounders(confounders: dict[str, tuple[float, ...]]) -> str:
    return ", ".join(f"{k} {', '.join(f'{v:.4g}' for v in vs)}" for k, vs in confounders.items())


def describe_triplet(t: Triplet) -> str:
    """``triplet 3: do(goal_pose = ...); confounders block_mass 0.02, floor_friction 0.4``."""
    what = describe(t.intervention) if t.intervention else "C"
    return f"triplet {t.index}: {what}; confounders {describe_confounders(t.confounders)}"


def open_viewer(path: Path) -> bool:
    """Start the Rerun viewer on ``path`` in the background, where a display exists; without
    one, say so on stderr and return False (the file is written: nothing failed)."""
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        print(
            f"warning: no display to open the viewer on; open it with: rerun {path}",
            file=sys.stderr,
        )
        return False
    # the viewer of the rerun-sdk this Python imports (its console script), else rerun's module
    exe = shutil.which("rerun", path=str(Path(sys.executable).parent))
    cmd = [exe] if exe else [sys.executable, "-m", "rerun"]
    # its own viewer (not one already running), serving on loopback only
    cmd += [str(path), "--bind", "127.0.0.1", "--port", "auto"]
    subprocess.Popen(
        cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    return True


def step_period(recording) -> float:
    """Seconds between two recorded steps (from the first episode)."""
    for ep in recording.episodes():
        if len(ep.times) > 1:
            return float(ep.times[1] - ep.times[0])
    return 1.0


def recording_id(*parts: object) -> str:
    return hashlib.blake2b(repr(parts).encode(), digest_size=8).hexdigest()
