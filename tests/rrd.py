"""Reading an .rrd back with rerun's own reader (``rerun.chunk.RrdReader``), for the view tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def recording(path: Path):
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    (entry,) = reader.recordings()
    return reader.stream(store=entry).collect()


def series(store, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """(steps (M,), values (M, K)) of the Scalars logged at ``entity``, rows without values
    (a cleared gap) dropped."""
    df = store.reader(index="step", contents=entity).to_pandas()
    col = f"{entity}:Scalars:scalars"
    rows = df[[v is not None and len(v) > 0 for v in df[col]]]
    return rows["step"].to_numpy(), np.stack([np.asarray(v, np.float64) for v in rows[col]])


def column(store, entity: str, component: str, index: str | None = "step"):
    """The pandas frame of one component (``Archetype:field``) of ``entity``."""
    df = store.reader(index=index, contents=entity).to_pandas()
    return df, df[f"{entity}:{component}"]


def views(path: Path) -> dict[str, str]:
    """Space origin -> view class ("3D", "TimeSeries", "TextLog") of the stored blueprint."""
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    (entry,) = reader.blueprints()
    store = reader.stream(store=entry).collect()
    wanted = [
        c.name
        for c in store.schema()
        if c.name.endswith((":ViewBlueprint:space_origin", ":ViewBlueprint:class_identifier"))
    ]
    df = store.reader(index="blueprint", contents="/view/**").select(*wanted).to_pandas()
    out = {}
    for col in df.columns:
        if col.endswith(":ViewBlueprint:space_origin"):
            view = col.removesuffix(":ViewBlueprint:space_origin")
            origin = df[col].dropna().iloc[-1][0]
            out[origin] = df[f"{view}:ViewBlueprint:class_identifier"].dropna().iloc[-1][0]
    return out
