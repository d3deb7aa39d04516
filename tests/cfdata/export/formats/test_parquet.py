"""`cfdata export --format parquet` read back by pyarrow and DuckDB; the dataset card and the
statistics against the file's metadata."""

import json

import duckdb
import numpy as np
import pyarrow.parquet as pq

from cfdata.data.layout import LAYOUT
from cfdata.format.denormalise import Denormaliser
from cfdata.format.reader import open_recording
from tests.cli import invoke, one_line_error


def test_steps_hold_every_observation_action_and_the_physical_values(cf_file, parquet):
    rec = open_recording(cf_file)
    episodes = list(rec.episodes())
    steps = pq.read_table(parquet / "steps.parquet")
    assert steps.num_rows == sum(len(e) + 1 for e in episodes)
    denorm = Denormaliser.from_header(rec.header)
    for ep in episodes[:3]:
        rows = steps.filter(steps["episode"].to_numpy() == ep.episode).sort_by("step")
        obs = np.stack(rows["observation"].to_numpy(zero_copy_only=False))
        np.testing.assert_array_equal(obs, ep.observations)
        actions = rows["action"].to_pylist()
        assert actions[-1] is None and all(a is not None for a in actions[:-1])
        np.testing.assert_array_equal(np.array(actions[:-1], np.float32), ep.actions)
        assert rows["truncated"].to_pylist() == [False] * (len(ep) - 1) + [True, False]
        assert rows["is_last"].to_pylist() == [False] * len(ep) + [True]
        assert not any(rows["terminated"].to_pylist())
        position = np.stack(
            rows["obs.tool_block.cartesian_position"].to_numpy(zero_copy_only=False)
        )
        sl = LAYOUT.slice("tool_block.cartesian_position")
        np.testing.assert_allclose(position, denorm(ep.observations)[:, sl])
        mass = rows["privileged.block_mass"].to_pylist()
        assert mass == [ep.confounders["block_mass"][0]] * (len(ep) + 1)


def test_triplets_point_at_their_windows_in_the_steps_table(cf_file, parquet):
    rec = open_recording(cf_file)
    triplets = list(rec.triplets())
    con = duckdb.connect()
    rows = con.execute(f"select * from '{parquet}/triplets.parquet' order by triplet").fetchall()
    assert len(rows) == len(triplets)
    for t in triplets:
        (ab_start, ab_length, fact, cf, c_step, target, value, mass) = con.execute(
            "select ab_start, ab_length, factual_episode, counterfactual_episode, c_step, "
            '"intervention_target", intervention_value, "privileged.block_mass" '
            f"from '{parquet}/triplets.parquet' where triplet = {t.index}"
        ).fetchone()
        window = con.execute(
            f"select observation from '{parquet}/steps.parquet' where episode = {fact} "
            f"and step >= {ab_start} and step < {ab_start + ab_length} order by step"
        ).fetchall()
        np.testing.assert_array_equal(np.array([w[0] for w in window], np.float32), t.ab)
        (c,) = con.execute(
            f"select observation from '{parquet}/steps.parquet' where episode = {cf} "
            f"and step = {c_step}"
        ).fetchone()
        np.testing.assert_array_equal(np.array(c, np.float32), t.c)
        assert target == t.intervention.intervention.target.value
        assert value == list(t.intervention.value_after)
        assert mass == t.confounders["block_mass"][0]
    described = json.loads((parquet / "dataset.json").read_text())
    assert described["spaces"]["action"]["low"] == -1.0
    assert [v["name"] for v in described["layout"]["variables"]] == list(LAYOUT.variables)
    events = pq.read_table(parquet / "interventions.parquet")
    assert events.num_rows == sum(len(e.interventions) for e in rec.episodes())


def test_a_killed_recording_exports_its_complete_episodes_when_asked(cf_file, tmp_path):
    partial = tmp_path / "x.mcap.partial"
    data = cf_file.read_bytes()
    partial.write_bytes(data[: int(len(data) * 0.6)])
    complete = list(open_recording(partial).episodes())
    assert 0 < len(complete) < len(list(open_recording(cf_file).episodes()))
    assert "--allow-incomplete" in one_line_error(
        invoke("cfdata", "export", partial, "--out", tmp_path / "e")
    )
    assert not (tmp_path / "e").exists()
    r = invoke("cfdata", "export", partial, "--out", tmp_path / "e", "--allow-incomplete")
    assert r.exit_code == 0 and "incomplete" in r.output
    steps = pq.read_table(tmp_path / "e/steps.parquet")
    assert steps.num_rows == sum(len(e) + 1 for e in complete)


def test_the_card_states_the_files_metadata(cf_file, parquet):
    rec = open_recording(cf_file)
    r = invoke("cfdata", "info", "--card", cf_file)
    assert r.exit_code == 0, r.output
    text = r.output
    s = rec.summary()
    assert f"CausalWorld {rec.task}, {rec.mode} recording" in text
    assert f"{s['episodes']} episodes, {s['triplets']} (AB, C, D) triplets" in text
    assert f"shard 1 of 1 (items 0-{s['triplets'] - 1})." in text
    units = rec.header.observation_units
    for variable in LAYOUT.variables:
        assert f"| `{variable}` |" in text and units[variable] in text
    assert rec.header.licence in text and "@inproceedings{ahmed2021causalworld" in text
    assert "for evaluation only" in text
    assert (parquet / "README.md").read_text().startswith(f"# {cf_file.name}")


def test_statistics_of_every_value_in_the_export_and_from_info(cf_file, parquet):
    rec = open_recording(cf_file)
    episodes = list(rec.episodes())
    obs = np.concatenate([e.observations for e in episodes]).astype(np.float64)
    actions = np.concatenate([e.actions for e in episodes])
    written = json.loads((parquet / "stats.json").read_text())
    r = invoke("cfdata", "info", cf_file, "--stats", "--json")
    assert r.exit_code == 0, r.output
    shown = json.loads(r.output)
    assert shown == written
    assert shown["episodes"] == len(episodes)
    o, a = shown["observation"], shown["action"]
    assert o["names"] == list(LAYOUT.names()) and len(a["names"]) == actions.shape[1]
    np.testing.assert_allclose(o["mean"], obs.mean(axis=0))
    np.testing.assert_allclose(a["q50"], np.quantile(actions, 0.5, axis=0))
    assert o["count"] == [len(obs)] and a["count"] == [len(actions)]
    assert (
        "observation robot.time_left_for_task"
        in invoke("cfdata", "info", cf_file, "--stats").output
    )


def test_steps_mean_transitions_everywhere_and_observations_are_named_as_such(cf_file, tmp_path):
    """info, the card, the export's line and Minari count steps (actions); the steps table and
    validate count observations, and say so."""
    from cfdata.recording.validate import validate

    s = open_recording(cf_file).summary()
    report = validate(open_recording(cf_file))
    assert report.checked["observations"] == s["steps"] + s["episodes"]
    r = invoke("cfdata", "export", cf_file, "--out", tmp_path / "e")
    assert f"{s['steps']} steps ({s['steps'] + s['episodes']} observation rows)" in r.output
    assert pq.read_table(tmp_path / "e/steps.parquet").num_rows == s["steps"] + s["episodes"]
