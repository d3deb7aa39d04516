"""``cfdata export --format lerobot``: recordings as a LeRobot dataset (codebase v3.0), written
with pyarrow alone, so that ``LeRobotDataset(repo_id, root=OUT)`` and LeRobot's tools open it.

``OUT/`` holds:

- ``data/chunk-000/file-NNN.parquet``: one row (a LeRobot *frame*) per action of every recorded
  episode: ``observation.state`` (D,) is the observation the action was taken at, as recorded
  (CausalWorld's normalisation to [-1, 1] for the values it normalises; the card in README.md
  gives each value's unit and normalisation), named value by value from the observation
  layout; ``action`` (9,) the joint targets, ``next.reward`` the reward it earned,
  ``next.done`` true on an episode's last frame; ``timestamp`` (s) from the recording's dt,
  ``frame_index``, ``episode_index``, ``index`` (over the dataset) and ``task_index``. An
  episode of N actions is N frames: its last observation, reached by its last action, is not a
  frame (a frame pairs an observation with the action taken at it); the Parquet export keeps
  it.
- ``meta/info.json``: the codebase version, fps (1 / dt, not an integer: 83.33 at CausalWorld's
  skip_frame 3), the features with dtype, shape and names, the path templates, the split.
- ``meta/episodes/chunk-000/file-000.parquet``: one row per episode: its length, its task, where
  its frames lie (``dataset_from_index``, ``dataset_to_index``, the data file), and the
  toolkit's own columns: ``cfdata/recording``, ``cfdata/episode`` (the recorded episode),
  ``cfdata/role``, ``cfdata/triplet``, ``cfdata/counterpart`` (the ``episode_index`` of the
  other episode of its triplet: factual and counterfactual link each other; a paper-mode
  episode, which holds both, itself; -1 for none) and ``privileged.<confounder>``, the latched
  confounders (PRIVILEGED: for evaluation only, never an input of a model or an agent).
- ``meta/tasks.parquet``: the task strings (``"pushing: counterfactual (C) of triplet 12"``) and
  their ``task_index``, indexed by the string as LeRobot's loader reads it.
- ``meta/stats.json``: per feature ``mean``, ``std``, ``min``, ``max``, ``count`` and the
  quantiles ``q01`` ... ``q99`` in LeRobot's layout.
- ``README.md``: the dataset card of every recording (:mod:`cfdata.reports.card`).

Example:
    >>> import json, pathlib, tempfile
    >>> from cfdata import RecordConfig, record
    >>> tmp = pathlib.Path(tempfile.mkdtemp())
    >>> (cf_file,) = record(RecordConfig(count=2, horizon=6, seed=7, out=tmp / "cf.mcap"))
    >>> from cfdata.export.formats.lerobot import export
    >>> r = export([cf_file], tmp / "lerobot")
    >>> info = json.loads((tmp / "lerobot/meta/info.json").read_text())
    >>> info["codebase_version"], info["total_episodes"], info["total_frames"] == r.frames
    ('v3.0', 4, True)
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from cfdata.base import jsonfile
from cfdata.base.atomic import PARTIAL_TAG, fresh, swap_folder
from cfdata.base.errors import ConfigError
from cfdata.base.lock import output_lock
from cfdata.base.outputs import check_replaceable, mark_written
from cfdata.data.layout import JOINT_NAMES, LAYOUT, ObservationLayout
from cfdata.data.records import Episode, Role
from cfdata.export.inputs import PRIVILEGED, open_all, torn_note
from cfdata.format.reader import Recording
from cfdata.reports.card import card
from cfdata.reports.stats import field_stats

NEEDS = ("pyarrow",)
OPTIONS: tuple[str, ...] = ()

CODEBASE_VERSION = "v3.0"
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
EPISODES_PATH = "meta/episodes/chunk-000/file-000.parquet"
#: LeRobot's defaults: files per chunk folder, and the size a data file is kept under.
CHUNKS_SIZE = 1000
DATA_FILES_SIZE_IN_MB = 100
#: Frames per data file: about 45 MB each at D = 56, under LeRobot's 100 MB.
FRAMES_PER_FILE = 150_000
#: What LeRobot's loader needs of each frame, beside the observation and the action.
INDEX_FEATURES = ("timestamp", "frame_index", "episode_index", "index", "task_index")


@dataclass(frozen=True)
class ExportResult:
    out: Path
    episodes: int
    frames: int
    tasks: int
    missing: list[str]


def features(action_dim: int, layout: ObservationLayout = LAYOUT) -> dict:
    """``info.json``'s features: dtype, shape and names of each column of the data files
    (observations of ``layout``)."""
    scalar = {"shape": [1], "names": None}
    return {
        "observation.state": {
            "dtype": "float32",
            "shape": [layout.dim],
            "names": list(layout.names()),
        },
        "action": {
            "dtype": "float32",
            "shape": [action_dim],
            "names": [f"{j} target" for j in JOINT_NAMES][:action_dim],
        },
        "next.reward": {"dtype": "float32", **scalar},
        "next.done": {"dtype": "bool", **scalar},
        "timestamp": {"dtype": "float32", **scalar},
        "frame_index": {"dtype": "int64", **scalar},
        "episode_index": {"dtype": "int64", **scalar},
        "index": {"dtype": "int64", **scalar},
        "task_index": {"dtype": "int64", **scalar},
    }


def task_of(task: str, ep: Episode, whole: bool) -> str:
    """The episode's task string: the CausalWorld task and what the episode is."""
    if ep.role is Role.PLAIN:
        return f"{task}: plain episode"
    if whole:  # the episode is its own counterpart (paper mode): AB, C and D in one
        return f"{task}: factual (AB) and counterfactual (C, D) of triplet {ep.triplet}"
    part = "counterfactual (C)" if ep.role is Role.COUNTERFACTUAL else "factual (AB)"
    return f"{task}: {part} of triplet {ep.triplet}"


@dataclass
class _Frames:
    """The frames of the dataset so far, column by column, and one row per episode."""

    obs: list[np.ndarray]
    actions: list[np.ndarray]
    rewards: list[np.ndarray]
    times: list[np.ndarray]
    episodes: list[dict]
    tasks: dict[str, int]
    total: int = 0

    def add(self, rec: Recording, ep: Episode, confounders: list[str], counterpart: int) -> None:
        n = len(ep)
        task = task_of(rec.task, ep, counterpart == len(self.episodes))
        index = self.tasks.setdefault(task, len(self.tasks))
        self.obs.append(np.asarray(ep.observations[:n], np.float32))
        self.actions.append(np.asarray(ep.actions, np.float32))
        self.rewards.append(np.asarray(ep.rewards, np.float32))
        self.times.append(np.asarray(ep.times[:n], np.float32))
        row = {
            "episode_index": len(self.episodes),
            "tasks": [task],
            "task_index": index,
            "length": n,
            "dataset_from_index": self.total,
            "dataset_to_index": self.total + n,
            "cfdata/recording": rec.path.name,
            "cfdata/episode": ep.episode,
            "cfdata/role": ep.role.value,
            "cfdata/triplet": ep.triplet,
            "cfdata/counterpart": counterpart,
        }
        for c in confounders:
            row[PRIVILEGED + c] = ep.confounders.get(c, (None,))[0]
        self.episodes.append(row)
        self.total += n


def _counterparts(recordings: list[Recording], episodes: list[list[Episode]]) -> list[list[int]]:
    """For each exported episode, the dataset ``episode_index`` of the other episode of its
    triplet (-1 for none)."""
    out, base = [], 0
    for rec, eps in zip(recordings, episodes, strict=True):
        position = {e.episode: base + k for k, e in enumerate(eps)}
        other = {}
        for link in rec.triplet_links():
            f, c = position.get(link.factual_episode), position.get(link.counterfactual_episode)
            if f is not None and c is not None:
                other[f], other[c] = c, f
        out.append([other.get(base + k, -1) for k in range(len(eps))])
        base += len(eps)
    return out


def _collect(recordings: list[Recording]) -> _Frames:
    """Every episode with an action, each recording read once; every episode's row has a
    column for each confounder any episode names."""
    frames = _Frames([], [], [], [], [], {})
    episodes = [[e for e in r.episodes() if len(e) > 0] for r in recordings]
    confounders = sorted({c for eps in episodes for ep in eps for c in ep.confounders})
    for rec, eps, others in zip(
        recordings, episodes, _counterparts(recordings, episodes), strict=True
    ):
        for ep, other in zip(eps, others, strict=True):
            frames.add(rec, ep, confounders, other)
    if not frames.episodes:
        raise ConfigError("no complete episode to export")
    return frames


def _fixed(values: np.ndarray) -> pa.FixedSizeListArray:
    """(N, W) float32 -> a fixed-size list column of width W (LeRobot's ``Sequence``)."""
    flat = pa.array(np.ascontiguousarray(values, np.float32).ravel(), pa.float32())
    return pa.FixedSizeListArray.from_arrays(flat, values.shape[1])


def _columns(frames: _Frames) -> dict[str, np.ndarray]:
    """Every per-frame column as one array over the dataset."""
    lengths = np.array([e["length"] for e in frames.episodes])
    ends = np.cumsum(lengths)
    done = np.zeros(frames.total, bool)
    done[ends - 1] = True
    return {
        "observation.state": np.concatenate(frames.obs),
        "action": np.concatenate(frames.actions),
        "next.reward": np.concatenate(frames.rewards),
        "next.done": done,
        "timestamp": np.concatenate(frames.times),
        "frame_index": np.concatenate([np.arange(n) for n in lengths]).astype(np.int64),
        "episode_index": np.repeat(np.arange(len(lengths)), lengths).astype(np.int64),
        "index": np.arange(frames.total, dtype=np.int64),
        "task_index": np.repeat([e["task_index"] for e in frames.episodes], lengths).astype(
            np.int64
        ),
    }


def _files(frames: _Frames) -> list[list[dict]]:
    """The episodes of each data file, in order: whole episodes, a new file once the next
    episode would take a file past :data:`FRAMES_PER_FILE` frames."""
    groups: list[list[dict]] = [[]]
    size = 0
    for ep in frames.episodes:
        if groups[-1] and size + ep["length"] > FRAMES_PER_FILE:
            groups.append([])
            size = 0
        groups[-1].append(ep)
        size += ep["length"]
    return groups


def _write_data(columns: dict[str, np.ndarray], frames: _Frames, root: Path) -> None:
    """The data files; each episode's row learns which file holds its frames."""
    for file_index, group in enumerate(_files(frames)):
        chunk, file = divmod(file_index, CHUNKS_SIZE)
        start, stop = group[0]["dataset_from_index"], group[-1]["dataset_to_index"]
        table = pa.table(
            {
                name: _fixed(v[start:stop]) if v.ndim == 2 else pa.array(v[start:stop])
                for name, v in columns.items()
            }
        )
        path = root / DATA_PATH.format(chunk_index=chunk, file_index=file)
        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(table, path)
        for ep in group:
            ep["data/chunk_index"], ep["data/file_index"] = chunk, file


def _write_meta(
    frames: _Frames,
    columns: dict,
    root: Path,
    fps: float,
    action_dim: int,
    layout: ObservationLayout = LAYOUT,
) -> None:
    meta = root / "meta"
    (meta / "episodes/chunk-000").mkdir(parents=True)
    for row in frames.episodes:
        row["meta/episodes/chunk_index"], row["meta/episodes/file_index"] = 0, 0
    pq.write_table(pa.Table.from_pylist(frames.episodes), root / EPISODES_PATH)
    pq.write_table(_tasks_table(frames.tasks), meta / "tasks.parquet")
    info = {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": "trifinger",
        "total_episodes": len(frames.episodes),
        "total_frames": frames.total,
        "total_tasks": len(frames.tasks),
        "chunks_size": CHUNKS_SIZE,
        "data_files_size_in_mb": DATA_FILES_SIZE_IN_MB,
        "video_files_size_in_mb": 200,
        "fps": fps,
        "splits": {"train": f"0:{len(frames.episodes)}"},
        "data_path": DATA_PATH,
        "video_path": None,
        "features": features(action_dim, layout),
    }
    jsonfile.write(meta / "info.json", info)
    stats = {}
    for name, values in columns.items():
        x = values.reshape(len(values), -1).astype(np.float64)
        stats[name] = field_stats(x)
    jsonfile.write(meta / "stats.json", stats)


def _tasks_table(tasks: dict[str, int]) -> pa.Table:
    """``tasks.parquet``: ``task_index`` indexed by the task string, the pandas index LeRobot's
    loader reads (``tasks.iloc[i].name``), declared in pandas' own schema metadata."""
    names = list(tasks)
    pandas_meta = {
        "index_columns": ["task"],
        "column_indexes": [],
        "columns": [
            {
                "name": "task_index",
                "field_name": "task_index",
                "pandas_type": "int64",
                "numpy_type": "int64",
                "metadata": None,
            },
            {
                "name": "task",
                "field_name": "task",
                "pandas_type": "unicode",
                "numpy_type": "object",
                "metadata": None,
            },
        ],
        "creator": {"library": "pyarrow", "version": pa.__version__},
        "pandas_version": "2.0.0",
    }
    table = pa.table(
        {"task_index": pa.array([tasks[n] for n in names], pa.int64()), "task": pa.array(names)}
    )
    return table.replace_schema_metadata({b"pandas": json.dumps(pandas_meta).encode()})


def _fps(recordings: list[Recording]) -> float:
    """1 / dt of the recordings (their headers' dt, the same for all of them, or refused)."""
    dts = sorted({r.header.dt for r in recordings})
    if len(dts) != 1:
        raise ConfigError(f"the recordings' time steps differ ({dts}); export them apart")
    return 1.0 / dts[0]


def export(files: list[Path], out: Path, force: bool = False, allow_incomplete: bool = False):
    """Write the LeRobot dataset ``OUT/`` (see the module docstring) from ``files``. Written
    under a fresh ``OUT.partial-XXXXXXXX`` and swapped in when complete; an existing ``OUT`` is
    replaced only with ``force`` and only if an earlier export wrote it."""
    out = Path(out)
    check_replaceable(out, force)
    recordings, missing = open_all(files, allow_incomplete)
    fps = _fps(recordings)
    frames = _collect(recordings)
    columns = _columns(frames)
    action_dim = columns["action"].shape[1]
    with output_lock(out):
        partial = fresh(out, PARTIAL_TAG, folder=True)
        try:
            _write_data(columns, frames, partial)
            _write_meta(frames, columns, partial, fps, action_dim, recordings[0].layout)
            (partial / "README.md").write_text("\n".join(card(r) for r in recordings))
            mark_written(partial, "cfdata export")
            swap_folder(partial, out)
        finally:
            shutil.rmtree(partial, ignore_errors=True)
    return ExportResult(out, len(frames.episodes), frames.total, len(frames.tasks), missing)


def write(files: list[Path], cfg) -> str:
    """``cfdata export --format lerobot`` (an :class:`~cfdata.export.config.ExportConfig`)."""
    r = export(files, cfg.out, cfg.force, cfg.allow_incomplete)
    torn = torn_note(r.missing)
    return (
        f"{r.out}: LeRobot dataset {CODEBASE_VERSION}, {r.episodes} episodes, {r.frames} frames,"
        f" {r.tasks} tasks{torn}"
    )
