import json

from typer.testing import CliRunner

from cfmodels.cli import app


def test_layout_lists_every_variable_with_its_range():
    r = CliRunner().invoke(app, ["layout", "--json"])
    assert r.exit_code == 0
    data = json.loads(r.output)
    assert data["dim"] == 56
    assert ["tool_block.cartesian_position", 32, 35] in data["variables"]
    text = CliRunner().invoke(app, ["layout"]).output
    assert " 49- 51  goal_block.cartesian_position" in text
