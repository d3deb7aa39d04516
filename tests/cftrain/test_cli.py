import json

from typer.testing import CliRunner

from cftrain.cli import app


def test_tasks_reports_the_papers_reward_weights():
    r = CliRunner().invoke(app, ["tasks", "--json"])
    assert r.exit_code == 0
    data = json.loads(r.output)
    assert data["pushing"]["dense_reward_weights"] == [750.0, 250.0, 0.0]
    assert data["picking"]["skip_frame"] == 3
