"""Confounder ranges beyond spaces A and B: parsed, validated, applied and read back."""

import numpy as np
import pytest
from typer.testing import CliRunner

from cfdata.base.errors import ConfigError, InterventionError
from cfdata.cli import app
from cfdata.data.interventions import Intervention, Space, Target, current_value
from cfdata.format.reader import open_recording
from cfdata.recording.config import RecordConfig
from cfdata.recording.recorder import record
from cfdata.sim.env import CausalWorldEnv
from cfdata.sim.ranges import ConfounderRange, parse_ranges, ranges_of
from tests.cli import one_line_error

WIDE = parse_ranges(["block_mass=0.015:0.4", "floor_friction=0.3:1.2"])


def test_ranges_parse_and_normalise():
    assert parse_ranges("block_mass=0.015:0.4,floor_friction=0.3:1.2") == WIDE
    assert [str(r) for r in WIDE] == ["block_mass=0.015:0.4", "floor_friction=0.3:1.2"]
    r = WIDE[1]
    assert [r.normalise(v) for v in (0.3, 1.2, 0.75)] == pytest.approx([-1.0, 1.0, 0.0])


@pytest.mark.parametrize(
    "text,message",
    [
        ("block_mass=0.4:0.1", "empty or inverted"),
        ("block_mass=0.1:0.1", "empty or inverted"),
        ("block_mass=0:0.1", "outside what the simulator accepts"),
        ("floor_friction=-1:0.5", "outside what the simulator accepts"),
        ("goal_pose=0:1", "no range can be given"),
        ("mass=0:1", "unknown confounder"),
        ("block_mass=a:b", "cannot read the range"),
        ("block_mass=0.1:0.2,block_mass=0.2:0.3", "one --confounder-range per confounder"),
    ],
)
def test_bad_ranges_are_refused(text, message):
    with pytest.raises(ConfigError, match=message):
        parse_ranges(text)


def test_values_beyond_spaces_a_and_b_are_applied_and_read_back_from_the_simulator():
    env = CausalWorldEnv(seed=3, ranges=WIDE)
    heavy = Intervention(Target.BLOCK_MASS, 0.35, space=Space.RANGE)
    rough = Intervention(Target.FLOOR_FRICTION, 1.1, space=Space.RANGE)
    env.reset(options={"interventions": [heavy, rough]})
    state = env.state_variables()
    assert current_value(Target.BLOCK_MASS, state) == (0.35,)
    assert current_value(Target.FLOOR_FRICTION, state) == (1.1,)
    drawn = [env.sample(Target.BLOCK_MASS) for _ in range(50)]
    assert all(iv.space is Space.RANGE for iv in drawn)
    values = np.array([iv.value[0] for iv in drawn])
    assert values.min() >= 0.015 and values.max() <= 0.4 and values.max() > 0.1  # beyond A and B
    with pytest.raises(InterventionError, match="outside space A"):
        CausalWorldEnv(seed=3).latch(Intervention(Target.BLOCK_MASS, 0.35))  # no range: refused
    env.close()


def test_a_recording_over_ranges_names_them_and_its_labels_are_the_simulators(tmp_path):
    cfg = RecordConfig(count=3, horizon=4, seed=2, confounder_range=WIDE, out=tmp_path / "w.mcap")
    rec = open_recording(record(cfg)[0])
    assert ranges_of(rec.header) == WIDE
    assert rec.header.config["confounder_range"] == [str(r) for r in WIDE]
    for t in rec.triplets():
        ep = rec.episode(t.factual_episode)
        for r in WIDE:
            assert r.contains(t.confounders[r.target.value][0])
            assert current_value(r.target, ep.initial_state) == t.confounders[r.target.value]


def test_the_cli_takes_repeated_ranges_and_refuses_bad_ones_in_one_line(tmp_path):
    out = tmp_path / "w.mcap"
    args = ["record", "--count", "1", "--horizon", "3", "--out", str(out)]
    ranges = [
        "--confounder-range",
        "block_mass=0.2:0.4",
        "--confounder-range",
        "floor_friction=1:2",
    ]
    r = CliRunner().invoke(app, [*args, *ranges])
    assert r.exit_code == 0, r.output
    (t,) = open_recording(out).triplets()
    assert 0.2 <= t.confounders["block_mass"][0] <= 0.4
    assert 1.0 <= t.confounders["floor_friction"][0] <= 2.0
    line = one_line_error(
        CliRunner().invoke(app, [*args, "--force", "--confounder-range", "x=1:2"])
    )
    assert "unknown confounder" in line
    line = one_line_error(
        CliRunner().invoke(app, [*args, "--force", "--confounders", "block_mass", *ranges])
    )
    assert "not latched: floor_friction" in line


def test_range_dataclass_checks_itself():
    with pytest.raises(ConfigError):
        ConfounderRange(Target.BLOCK_MASS, 0.2, 0.1)
