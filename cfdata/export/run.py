"""``cfdata export``: the chosen format's export, and one line saying what it wrote."""

from __future__ import annotations

from pathlib import Path

from cfdata.base.errors import ConfigError
from cfdata.format.reader import open_recording


def run_export(files: list[Path], cfg) -> str:
    """``cfdata export`` (an :class:`cfdata.export.config.ExportConfig`): writes the export and
    returns one line saying what was written."""
    from cfdata.export.config import ExportFormat

    if not files:
        raise ConfigError("give at least one recording")
    if cfg.format is ExportFormat.PARQUET:
        from cfdata.export.parquet import export

        r = export(files, cfg.out, cfg.force, cfg.allow_incomplete)
        torn = f" ({', '.join(r.missing)} incomplete: complete episodes only)" if r.missing else ""
        return (
            f"{r.out}: {r.episodes} episodes, {r.steps} steps ({r.observations} observation rows),"
            f" {r.triplets} triplets{torn}"
        )
    import minari  # noqa: F401 - before any work: a missing package is one line

    from cfdata.export.minari_export import export_minari

    dataset_id = cfg.dataset_id
    if not dataset_id:
        first = open_recording(files[0])
        dataset_id = f"causalcf/{first.task}/{first.mode}-v0"
    path, episodes = export_minari(files, cfg.out, dataset_id, cfg.force, cfg.allow_incomplete)
    return (
        f"{path}: {episodes} episodes; load with MINARI_DATASETS_PATH={cfg.out} and "
        f"minari.load_dataset({dataset_id!r})"
    )
