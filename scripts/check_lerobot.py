"""The LeRobot export read back by LeRobot's own tools (run by scripts/check_lerobot.sh).

``reference REC OUT.npz`` (this project's venv): every episode of the recording through
``cfdata.open_dataset``, as the export's frames should hold it.
``rerun RRD REF.npz`` (this project's venv): what Rerun's own LeRobot importer made of the
export (``rerun DIR --save RRD``), read back with ``rerun.chunk.RrdReader``.
``read DIR REF.npz PARQUET_DIR`` (the LeRobot venv): ``LeRobotDataset(repo_id, root=DIR)``, a
``torch.utils.data.DataLoader`` over it, the frames and episode boundaries against the reference;
Hugging Face ``datasets`` on the LeRobot data files and on the Parquet export's steps. Prints
what it compared and exits 1 on the first difference.
"""

from __future__ import annotations

import sys
from importlib import metadata
from pathlib import Path

import numpy as np


def reference(recording: str, out: str) -> None:
    from cfdata.datasets.sources import open_dataset

    episodes = list(open_dataset(recording).episodes())
    np.savez(
        out,
        obs=np.concatenate([e.observations[:-1] for e in episodes]).astype(np.float32),
        actions=np.concatenate([e.actions for e in episodes]).astype(np.float32),
        rewards=np.concatenate([e.rewards for e in episodes]).astype(np.float32),
        lengths=np.array([len(e) for e in episodes]),
    )
    print(f"reference: {len(episodes)} episodes of {recording} through cfdata.open_dataset")


def rerun_import(rrd: str, ref_file: str) -> None:
    import rerun
    from rerun.chunk import RrdReader

    ref = np.load(ref_file)
    reader = RrdReader(rrd)
    entries = sorted(reader.recordings(), key=lambda e: int(e.recording_id.split("_")[-1]))
    print(f"versions: rerun-sdk {rerun.__version__}")
    _check(
        len(entries) == len(ref["lengths"]),
        f"Rerun's LeRobot importer: {len(entries)} recordings, one per episode",
    )
    obs, actions = [], []
    for entry in entries:
        store = reader.stream(store=entry).collect()
        for entity, out in (("/observation.state", obs), ("/action", actions)):
            df = store.reader(index="frame_index", contents=entity).to_pandas()
            out.append(np.stack(df[f"{entity}:Scalars:scalars"].to_numpy()).astype(np.float32))
    lengths = [len(o) for o in obs]
    _check(lengths == ref["lengths"].tolist(), f"frames per episode: {lengths}")
    _check(np.array_equal(np.concatenate(obs), ref["obs"]), "observation.state equal the source's")
    _check(np.array_equal(np.concatenate(actions), ref["actions"]), "actions equal the source's")


def doctor(report: str) -> None:
    """lerobot-doctor's JSON report as lines: each check's verdict, and what it warned of."""
    import json

    r = json.loads(Path(report).read_text())
    for check in r["checks"]:
        print(f"{check['severity']:5} {check['name']}")
        for m in check["messages"]:
            if m["severity"] != "PASS":
                print(f"        {m['severity']}: {m['message'][:160]}")
    summary = r["summary"]
    print(f"lerobot-doctor: {summary['PASS']} pass, {summary['WARN']} warn, {summary['FAIL']} fail")
    _check(summary["FAIL"] == 0, "lerobot-doctor finds no error")


def _check(ok: bool, what: str) -> None:
    print(("ok    " if ok else "FAIL  ") + what)
    if not ok:
        sys.exit(1)


def read(root: str, ref_file: str, parquet: str) -> None:
    import datasets
    import torch
    from ledataset.datasets.lerobot_dataset import LeRobotDataset

    versions = {p: metadata.version(p) for p in ("lerobot-dataset", "torch", "datasets")}
    print("versions: " + ", ".join(f"{p} {v}" for p, v in versions.items()))
    ref = np.load(ref_file)
    ds = LeRobotDataset("causalcf/pushing", root=root)
    ends = np.cumsum(ref["lengths"])
    _check(ds.num_episodes == len(ref["lengths"]), f"LeRobotDataset: {ds.num_episodes} episodes")
    _check(ds.num_frames == len(ref["obs"]), f"LeRobotDataset: {ds.num_frames} frames")
    loader = torch.utils.data.DataLoader(ds, batch_size=16, shuffle=False)
    parts = {"observation.state": [], "action": [], "next.reward": [], "episode_index": []}
    for batch in loader:
        for key, values in parts.items():
            values.append(batch[key].numpy())
    got = {k: np.concatenate(v) for k, v in parts.items()}
    _check(
        got["observation.state"].shape == ref["obs"].shape,
        f"DataLoader: observation.state {got['observation.state'].shape}",
    )
    _check(np.array_equal(got["observation.state"], ref["obs"]), "observations equal the source's")
    _check(np.array_equal(got["action"], ref["actions"]), f"actions {got['action'].shape} equal")
    _check(np.array_equal(got["next.reward"].ravel(), ref["rewards"]), "rewards equal")
    bounds = np.flatnonzero(np.diff(got["episode_index"].ravel())) + 1
    _check(np.array_equal(bounds, ends[:-1]), f"episode boundaries at {bounds.tolist()}")
    item = ds[0]
    _check(
        isinstance(item["task"], str) and "triplet" in item["task"],
        f"a frame's task: {item['task']!r}",
    )
    frames = datasets.load_dataset("parquet", data_files=f"{root}/data/*/*.parquet")["train"]
    _check(
        frames.num_rows == len(ref["obs"]),
        f"datasets.load_dataset (LeRobot data files): {frames.num_rows} rows",
    )
    steps = datasets.load_dataset("parquet", data_files=f"{parquet}/steps.parquet")["train"]
    expected = len(ref["obs"]) + len(ref["lengths"])  # the Parquet export keeps last observations
    _check(
        steps.num_rows == expected, f"datasets.load_dataset (Parquet steps): {steps.num_rows} rows"
    )


if __name__ == "__main__":
    commands = {"reference": reference, "read": read, "rerun": rerun_import, "doctor": doctor}
    commands[sys.argv[1]](*sys.argv[2:])
