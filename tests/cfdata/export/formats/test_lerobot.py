"""`cfdata export --format lerobot`: LeRobot's v3.0 layout, field by field as LeRobot 0.4.4 reads
it (the fields copied here from its loader: a change of ours that drops one fails), and every
frame against the recording it came from. LeRobot's own
loader and lerobot-doctor read it in scripts/check_lerobot.sh (a venv of their own)."""

import json

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from cfdata.cli import app
from cfdata.data.layout import LAYOUT
from cfdata.datasets.sources import open_dataset
from cfdata.format.reader import open_recording
from tests.cli import invoke, one_line_error

#: The v3.0 layout as LeRobot 0.4.4 reads it (lerobot/datasets/utils.py, lerobot_dataset.py).
INFO_FIELDS = {
    "codebase_version",
    "robot_type",
    "total_episodes",
    "total_frames",
    "total_tasks",
    "chunks_size",
    "data_files_size_in_mb",
    "video_files_size_in_mb",
    "fps",
    "splits",
    "data_path",
    "video_path",
    "features",
}
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
FRAME_FEATURES = {
    "timestamp": ("float32", [1]),
    "frame_index": ("int64", [1]),
    "episode_index": ("int64", [1]),
    "index": ("int64", [1]),
    "task_index": ("int64", [1]),
}
EPISODE_COLUMNS = {
    "episode_index",
    "tasks",
    "length",
    "dataset_from_index",
    "dataset_to_index",
    "data/chunk_index",
    "data/file_index",
    "meta/episodes/chunk_index",
    "meta/episodes/file_index",
}
STATS_KEYS = {"mean", "std", "min", "max", "count", "q01", "q10", "q50", "q90", "q99"}


@pytest.fixture(scope="module")
def lerobot(cf_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("lerobot") / "cf"
    r = invoke(app, "export", cf_file, "--format", "lerobot", "--out", out)
    assert r.exit_code == 0 and "LeRobot dataset v3.0" in r.output
    return out


def _info(root):
    return json.loads((root / "meta/info.json").read_text())


def test_the_layout_has_every_field_lerobot_reads(lerobot):
    info = _info(lerobot)
    assert info.keys() >= INFO_FIELDS and info["codebase_version"] == "v3.0"
    assert info["data_path"] == DATA_PATH and info["video_path"] is None
    assert info["splits"] == {"train": f"0:{info['total_episodes']}"}
    for name, (dtype, shape) in FRAME_FEATURES.items():
        assert info["features"][name]["dtype"] == dtype and info["features"][name]["shape"] == shape
    state = info["features"]["observation.state"]
    assert state["shape"] == [LAYOUT.dim] and state["names"] == list(LAYOUT.names())
    assert info["features"]["action"]["shape"] == [len(info["features"]["action"]["names"])]
    episodes = pq.read_table(lerobot / "meta/episodes/chunk-000/file-000.parquet")
    assert set(episodes.column_names) >= EPISODE_COLUMNS
    data = pq.read_table(lerobot / DATA_PATH.format(chunk_index=0, file_index=0))
    assert set(data.column_names) == set(info["features"])
    assert data.schema.field("observation.state").type.list_size == LAYOUT.dim
    stats = json.loads((lerobot / "meta/stats.json").read_text())
    assert stats.keys() == info["features"].keys()
    assert all(s.keys() >= STATS_KEYS for s in stats.values())
    assert len(stats["observation.state"]["mean"]) == LAYOUT.dim


def test_every_frame_is_an_action_of_the_source_at_its_observation(cf_file, lerobot):
    rec = open_recording(cf_file)
    source = list(rec.episodes())
    info = _info(lerobot)
    data = pq.read_table(lerobot / DATA_PATH.format(chunk_index=0, file_index=0))
    episodes = pq.read_table(lerobot / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    assert info["total_episodes"] == len(source) == len(episodes)
    assert info["total_frames"] == data.num_rows == sum(len(e) for e in source)
    dt = source[0].times[1] - source[0].times[0]
    assert info["fps"] == pytest.approx(1 / dt)
    obs = np.stack(data["observation.state"].to_numpy(zero_copy_only=False))
    actions = np.stack(data["action"].to_numpy(zero_copy_only=False))
    for row, ep in zip(episodes, source, strict=True):
        a, b = row["dataset_from_index"], row["dataset_to_index"]
        assert b - a == row["length"] == len(ep) and row["cfdata/episode"] == ep.episode
        np.testing.assert_array_equal(obs[a:b], ep.observations[:-1])
        np.testing.assert_array_equal(actions[a:b], ep.actions)
        rewards = ep.rewards.astype(np.float32)  # float32, as LeRobot declares it
        np.testing.assert_array_equal(data["next.reward"].to_numpy()[a:b], rewards)
        np.testing.assert_allclose(data["timestamp"].to_numpy()[a:b], ep.times[:-1], rtol=1e-6)
        assert data["frame_index"].to_pylist()[a:b] == list(range(len(ep)))
        assert data["next.done"].to_pylist()[a:b] == [False] * (len(ep) - 1) + [True]
        assert set(data["episode_index"].to_pylist()[a:b]) == {row["episode_index"]}
        assert row["privileged.block_mass"] == ep.confounders["block_mass"][0]
    assert data["index"].to_pylist() == list(range(data.num_rows))


def test_factual_and_counterfactual_episodes_link_each_other_and_name_their_task(cf_file, lerobot):
    episodes = pq.read_table(lerobot / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    tasks = pd.read_parquet(lerobot / "meta/tasks.parquet")
    for link in open_recording(cf_file).triplet_links():
        f = next(e for e in episodes if e["cfdata/episode"] == link.factual_episode)
        c = next(e for e in episodes if e["cfdata/episode"] == link.counterfactual_episode)
        assert f["cfdata/counterpart"] == c["episode_index"]
        assert c["cfdata/counterpart"] == f["episode_index"]
        assert (f["cfdata/role"], c["cfdata/role"]) == ("factual", "counterfactual")
        assert c["tasks"] == [f"pushing: counterfactual (C) of triplet {link.index}"]
        assert tasks.iloc[c["task_index"]].name == c["tasks"][0]  # as LeRobot's loader reads it
        assert f["cfdata/triplet"] == c["cfdata/triplet"] == link.index
    assert _info(lerobot)["total_tasks"] == len(tasks) == len(episodes)


def test_the_statistics_are_those_of_the_frames(cf_file, lerobot):
    stats = json.loads((lerobot / "meta/stats.json").read_text())
    frames = open_dataset(cf_file)
    obs = np.concatenate([e.observations[:-1] for e in frames.episodes()]).astype(np.float64)
    np.testing.assert_allclose(stats["observation.state"]["mean"], obs.mean(axis=0), rtol=1e-6)
    np.testing.assert_allclose(stats["observation.state"]["q99"], np.quantile(obs, 0.99, axis=0))
    assert stats["observation.state"]["count"] == [len(obs)]


def test_force_replaces_only_an_earlier_export(cf_file, tmp_path):
    out = tmp_path / "lr"
    args = ("export", cf_file, "--format", "lerobot", "--out", out)
    assert invoke(app, *args).exit_code == 0
    assert "pass --force" in one_line_error(invoke(app, *args))
    assert invoke(app, *args, "--force").exit_code == 0
    (out / "notes.txt").write_text("mine")
    assert invoke(app, *args, "--force").exit_code == 2  # something not ours is in it
    assert (out / "notes.txt").read_text() == "mine"


def test_data_files_hold_whole_episodes_in_order_and_each_episode_names_its_file(
    cf_file, tmp_path, monkeypatch
):
    from cfdata.export.formats import lerobot

    monkeypatch.setattr(lerobot, "FRAMES_PER_FILE", 10)  # 7 frames an episode: one per file
    r = lerobot.export([cf_file], tmp_path / "lr")
    episodes = pq.read_table(tmp_path / "lr/meta/episodes/chunk-000/file-000.parquet").to_pylist()
    files = sorted((tmp_path / "lr/data/chunk-000").glob("file-*.parquet"))
    assert len(files) == len(episodes) == r.episodes > 1
    index = []
    for k, row in enumerate(episodes):
        assert (row["data/chunk_index"], row["data/file_index"]) == (0, k)
        data = pq.read_table(files[k])
        assert data["episode_index"].to_pylist() == [row["episode_index"]] * row["length"]
        index += data["index"].to_pylist()
    assert index == list(range(r.frames))  # the files in order are the dataset in order


def test_a_paper_episode_is_its_own_counterpart_and_a_plain_one_has_none(
    paper_file, plain_file, tmp_path
):
    for source, name in ((paper_file, "paper"), (plain_file, "plain")):
        assert (
            invoke(app, "export", source, "--format", "lerobot", "--out", tmp_path / name).exit_code
            == 0
        )
    meta = "meta/episodes/chunk-000/file-000.parquet"
    for row in pq.read_table(tmp_path / "paper" / meta).to_pylist():
        assert row["cfdata/counterpart"] == row["episode_index"]
        assert row["tasks"] == [
            f"pushing: factual (AB) and counterfactual (C, D) of triplet {row['cfdata/triplet']}"
        ]
    for row in pq.read_table(tmp_path / "plain" / meta).to_pylist():
        assert row["cfdata/counterpart"] == -1 and row["tasks"] == ["pushing: plain episode"]
