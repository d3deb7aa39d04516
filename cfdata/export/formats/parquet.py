"""``cfdata export``: recordings as Parquet tables that any Arrow reader opens (pyarrow, DuckDB,
polars, pandas, Spark).

``OUT/`` holds:

- ``steps.parquet``: one row per observation of every episode (an episode of N actions has N + 1
  rows). ``observation`` is the recorded vector (D,) as the agent saw it (CausalWorld's
  normalisation to [-1, 1]); ``obs.<variable>`` are the same values in physical units, one
  column per variable of the recording's layout (:mod:`cfdata.data.task_layouts`). ``action``,
  ``reward`` and ``fractional_success`` belong to the action taken at that row and are null on
  an episode's last row. ``terminated`` is always false (CausalWorld episodes end on time only);
  ``truncated`` is true on the row of an episode's last action; ``is_last`` marks its last row.
  ``privileged.<confounder>`` are the episode's latched confounders: for evaluation only, a model
  or agent must not read them.
- ``triplets.parquet``: one row per (AB, C, D) triplet: where AB, C and D lie in ``steps``, the
  do-intervention (target and value) and the privileged confounders.
- ``interventions.parquet``: every intervention event of every episode, accepted or refused.
- ``dataset.json``: the spaces, the layout with units, the normalisation, the actions and every
  recording's metadata; ``README.md``: the dataset card of every recording
  (:mod:`cfdata.reports.card`).

Rows are keyed by ``(recording, episode, step)``; ``recording`` is the file name.

Example:
    >>> import pathlib, tempfile
    >>> from cfdata import RecordConfig, record
    >>> tmp = pathlib.Path(tempfile.mkdtemp())
    >>> (cf_file,) = record(RecordConfig(count=3, horizon=8, seed=7, out=tmp / "cf.mcap"))
    >>> from cfdata.export.formats.parquet import export
    >>> r = export([cf_file], tmp / "export")
    >>> r.triplets, sorted(p.name for p in (tmp / "export").glob("*.parquet"))
    (3, ['interventions.parquet', 'steps.parquet', 'triplets.parquet'])
"""

from __future__ import annotations

import shutil
from collections.abc import Iterable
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
from cfdata.data.layout import (
    ACTION_HIGH,
    ACTION_LOW,
    ACTIONS,
    LAYOUT,
    N_JOINTS,
    WORLD_FRAME,
    ObservationLayout,
)
from cfdata.data.records import Episode
from cfdata.export.inputs import NORMALISATION, PRIVILEGED, open_all, torn_note
from cfdata.format.denormalise import Denormaliser
from cfdata.format.reader import Recording
from cfdata.reports.card import card
from cfdata.reports.stats import dataset_stats

EXPORT_VERSION = 1
NEEDS = ("pyarrow",)
OPTIONS: tuple[str, ...] = ()


@dataclass(frozen=True)
class ExportResult:
    """``observations``: rows of the steps table, one per observation; ``steps``: transitions
    (actions), as ``cfdata info`` counts them (observations = steps + episodes)."""

    out: Path
    recordings: int
    episodes: int
    observations: int
    triplets: int
    missing: list[str]

    @property
    def steps(self) -> int:
        return self.observations - self.episodes


def _fixed(values: np.ndarray, dtype: pa.DataType | None = None) -> pa.FixedSizeListArray:
    """(N, W) -> a fixed-size list column of width W (float32 unless ``dtype``)."""
    flat = pa.array(np.ascontiguousarray(values).ravel(), type=dtype or pa.float32())
    return pa.FixedSizeListArray.from_arrays(flat, values.shape[1])


def _per_action(values: np.ndarray, lengths: np.ndarray, dtype) -> pa.Array:
    """Per-action values (sum N, ...) as a per-observation column (sum N + 1 rows), null on
    every episode's last row."""
    rows = int(lengths.sum() + len(lengths))
    last = np.zeros(rows, bool)
    last[np.cumsum(lengths + 1) - 1] = True
    out = np.zeros((rows, *values.shape[1:]), values.dtype)
    out[~last] = values
    if values.ndim == 1:
        return pa.array(out, type=dtype, mask=last)
    flat = pa.array(out.ravel(), type=dtype)
    return pa.FixedSizeListArray.from_arrays(flat, values.shape[1], mask=pa.array(last))


def step_table(
    name: str,
    episodes: list[Episode],
    denorm: Denormaliser,
    confounders: list[str],
    layout: ObservationLayout = LAYOUT,
):
    """The ``steps`` rows of one recording's episodes (observations of ``layout``)."""
    lengths = np.array([len(e) for e in episodes], np.int64)
    rows = lengths + 1
    per_row = lambda f: np.repeat(np.array([f(e) for e in episodes]), rows)  # noqa: E731
    obs = np.concatenate([e.observations for e in episodes]).astype(np.float32)
    actions = np.concatenate([e.actions for e in episodes]).astype(np.float32)
    reward = np.concatenate([e.rewards for e in episodes]).astype(np.float32)
    success = np.concatenate([e.fractional_success for e in episodes]).astype(np.float32)
    step = np.concatenate([np.arange(n) for n in rows])
    ends = np.cumsum(rows)
    is_last = np.zeros(len(obs), bool)
    is_last[ends - 1] = True
    truncated = np.zeros(len(obs), bool)
    truncated[(ends - 2)[lengths > 0]] = True
    columns = {
        "recording": pa.array([name] * len(obs)).dictionary_encode(),
        "episode": pa.array(per_row(lambda e: e.episode), pa.int32()),
        "step": pa.array(step, pa.int32()),
        "role": pa.array(per_row(lambda e: e.role.value)).dictionary_encode(),
        "seed": pa.array(per_row(lambda e: e.seed), pa.int64()),
        "triplet": pa.array(per_row(lambda e: e.triplet), pa.int32()),
        "time": pa.array(np.concatenate([e.times for e in episodes]), pa.float64()),
        "observation": _fixed(obs),
        "action": _per_action(actions, lengths, pa.float32()),
        "reward": _per_action(reward, lengths, pa.float32()),
        "fractional_success": _per_action(success, lengths, pa.float32()),
        "terminated": pa.array(np.zeros(len(obs), bool)),
        "truncated": pa.array(truncated),
        "is_last": pa.array(is_last),
    }
    raw = denorm(obs)
    for variable in layout.variables:
        values = raw[:, layout.slice(variable)]
        col = pa.array(values[:, 0]) if values.shape[1] == 1 else _fixed(values, pa.float64())
        columns[f"obs.{variable}"] = col
    for c in confounders:
        value = per_row(lambda e, c=c: e.confounders.get(c, (np.nan,))[0])
        columns[PRIVILEGED + c] = pa.array(value, pa.float64(), mask=np.isnan(value))
    return pa.table(columns)


def triplet_table(name: str, rec: Recording, episodes: dict[int, Episode], confounders: list[str]):
    """The ``triplets`` rows of one recording."""
    rows: dict[str, list] = {
        k: []
        for k in (
            "recording",
            "triplet",
            "seed",
            "factual_episode",
            "ab_start",
            "ab_length",
            "counterfactual_episode",
            "c_step",
            "d_length",
            "intervention_target",
            "intervention_value",
        )
    }
    for c in confounders:
        rows[PRIVILEGED + c] = []
    for link in rec.triplet_links():
        if link.factual_episode not in episodes or link.counterfactual_episode not in episodes:
            continue  # torn off by a crash
        cf = episodes[link.counterfactual_episode]
        event = cf.interventions[link.intervention_event] if link.intervention_event >= 0 else None
        values = {
            "recording": name,
            "triplet": link.index,
            "seed": link.seed,
            "factual_episode": link.factual_episode,
            "ab_start": link.ab_start,
            "ab_length": link.ab_length,
            "counterfactual_episode": link.counterfactual_episode,
            "c_step": link.c_index,
            "d_length": link.d_length,
            "intervention_target": link.intervention_target,
            "intervention_value": list(event.value_after) if event else None,
        }
        for k, v in values.items():
            rows[k].append(v)
        for c in confounders:
            rows[PRIVILEGED + c].append(link.confounders.get(c, (None,))[0])
    types = {"seed": pa.int64(), "intervention_value": pa.list_(pa.float64())}
    return pa.table({k: pa.array(v, type=types.get(k)) for k, v in rows.items()})


def intervention_table(name: str, episodes: Iterable[Episode]) -> pa.Table:
    """The ``interventions`` rows: one per event of every episode."""
    rows: dict[str, list] = {
        k: []
        for k in (
            "recording",
            "episode",
            "event",
            "episode_step",
            "target",
            "object",
            "scope",
            "space",
            "value",
            "value_before",
            "value_after",
            "accepted",
        )
    }
    for ep in episodes:
        for k, ev in enumerate(ep.interventions):
            iv = ev.intervention
            values = {
                "recording": name,
                "episode": ep.episode,
                "event": k,
                "episode_step": ev.episode_step,
                "target": iv.target.value,
                "object": iv.obj,
                "scope": iv.scope.value,
                "space": iv.space.value,
                "value": list(iv.value),
                "value_before": list(ev.value_before),
                "value_after": list(ev.value_after),
                "accepted": ev.accepted,
            }
            for key, v in values.items():
                rows[key].append(v)
    lists = pa.list_(pa.float64())
    types = {"value": lists, "value_before": lists, "value_after": lists, "object": pa.string()}
    return pa.table({k: pa.array(v, type=types.get(k)) for k, v in rows.items()})


def spaces(action_dim: int, dim: int = LAYOUT.dim) -> dict:
    """The observation (``dim`` values) and action spaces of the exported data (gymnasium Box
    bounds)."""
    return {
        "observation": {
            "type": "Box",
            "shape": [dim],
            "dtype": "float32",
            "low": None,
            "high": None,
            "note": "unbounded, as the env adapter's",
        },
        "action": {
            "type": "Box",
            "shape": [action_dim],
            "dtype": "float32",
            "low": ACTION_LOW,
            "high": ACTION_HIGH,
            "meaning": ACTIONS,
        },
    }


def describe(recordings: list[Recording]) -> dict:
    """``dataset.json``: what a reader of the tables needs to know."""
    first = recordings[0]
    lay = first.layout
    return {
        "export_version": EXPORT_VERSION,
        "spaces": spaces(first.header.action_dim or N_JOINTS, lay.dim),
        "layout": {
            "variables": [
                {
                    "name": v,
                    "slice": [lay.slice(v).start, lay.slice(v).stop],
                    "unit": lay.units()[v],
                }
                for v in lay.variables
            ],
            "dim": lay.dim,
            "world_frame": WORLD_FRAME,
        },
        "normalisation": NORMALISATION,
        "privileged": "columns named privileged.* hold the true confounders: for evaluation "
        "only, never an input of a model or an agent",
        "recordings": {
            r.path.name: r.header.to_metadata() | {"complete": r.complete} for r in recordings
        },
    }


def export(files: list[Path], out: Path, force: bool = False, allow_incomplete: bool = False):
    """Write ``OUT/`` (see the module docstring) from ``files``; returns an :class:`ExportResult`.
    Written under a fresh ``OUT.partial-XXXXXXXX`` and swapped in when complete
    (:func:`cfdata.base.atomic.swap_folder`); an existing ``OUT`` is kept unless ``force``."""
    out = Path(out)
    names = [Path(f).name for f in files]
    if len(set(names)) != len(names):
        raise ConfigError("two recordings share a file name; export them separately")
    check_replaceable(out, force)
    recordings, missing = open_all(files, allow_incomplete)
    confounders = sorted({c for r in recordings for ep in r.episodes() for c in ep.confounders})
    with output_lock(out):
        partial = fresh(out, PARTIAL_TAG, folder=True)
        try:
            counts, episodes = _write(recordings, confounders, partial)
            swap_folder(partial, out)  # --force: the old export goes once the new one is in
        finally:
            shutil.rmtree(partial, ignore_errors=True)  # this export's own, if it was not moved
    return ExportResult(
        out, len(recordings), episodes, counts["steps"], counts["triplets"], missing
    )


def _write(recordings: list[Recording], confounders: list[str], partial: Path):
    """Every file of the export into the folder ``partial``, marked as written; the number of
    rows of each table and the number of episodes."""
    tables: dict[str, list[pa.Table]] = {"steps": [], "triplets": [], "interventions": []}
    for rec in recordings:
        name = rec.path.name
        episodes = list(rec.episodes())
        if not episodes:
            continue
        tables["steps"].append(
            step_table(
                name, episodes, Denormaliser.from_header(rec.header), confounders, rec.layout
            )
        )
        by_id = {e.episode: e for e in episodes}
        tables["triplets"].append(triplet_table(name, rec, by_id, confounders))
        tables["interventions"].append(intervention_table(name, episodes))
    description = describe(recordings)
    meta = {b"cfdata.export": jsonfile.dumps(description).encode()}
    counts = {}
    for kind, parts in tables.items():
        table = _concat(parts) if parts else pa.table({})
        counts[kind] = table.num_rows
        pq.write_table(table.replace_schema_metadata(meta), partial / f"{kind}.parquet")
    jsonfile.write(partial / "dataset.json", description)
    jsonfile.write(partial / "stats.json", dataset_stats(recordings))
    (partial / "README.md").write_text("\n".join(card(r) for r in recordings))
    mark_written(partial, "cfdata export")
    episodes = int(sum(t.column("is_last").to_numpy().sum() for t in tables["steps"]))
    return counts, episodes


def _concat(parts: list[pa.Table]) -> pa.Table:
    """Tables of several recordings as one (dictionary columns unified)."""
    return pa.concat_tables(parts, promote_options="permissive").unify_dictionaries()


def write(files: list[Path], cfg) -> str:
    """``cfdata export --format parquet`` (an :class:`~cfdata.export.config.ExportConfig`)."""
    r = export(files, cfg.out, cfg.force, cfg.allow_incomplete)
    torn = torn_note(r.missing)
    return (
        f"{r.out}: {r.episodes} episodes, {r.steps} steps ({r.observations} observation rows),"
        f" {r.triplets} triplets{torn}"
    )
