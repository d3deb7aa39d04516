"""``cftrain report``: runs grouped by label, mean and spread over seeds."""

import json

import pytest

from cfdata.base.errors import ConfigError
from cftrain.analysis.report import aggregate, load_scores, markdown, write_report


def _scores(tmp_path, label, seed, p0, p1, changed=None):
    path = tmp_path / f"{label}-{seed}/eval/step-000000010/scores.json"
    path.parent.mkdir(parents=True)
    protocols = {
        p: {m: {"mean": v, "std": 0.0} for m in ("full_integrated", "last", "last_integrated")}
        for p, v in (("P1", p1), ("P0", p0))
    }
    if changed is not None:
        for p, c in zip(("P0", "P1"), changed, strict=True):
            protocols[p]["changed_fraction"] = c
    path.write_text(json.dumps({"label": label, "seed": seed, "protocols": protocols}))
    return path.parents[2]


def test_runs_are_grouped_by_label_over_seeds(tmp_path):
    runs = [_scores(tmp_path, "a", 0, 0.2, 0.4), _scores(tmp_path, "a", 1, 0.4, 0.8)]
    runs.append(_scores(tmp_path, "b", 0, 0.1, 0.1))
    table = aggregate(load_scores(runs))
    assert list(table["a"]) == ["P0", "P1"]
    assert table["a"]["P0"] == pytest.approx({"mean": 0.3, "std": 0.1, "seeds": 2})
    assert table["b"]["P1"]["seeds"] == 1
    md = markdown(table)
    assert "| a | 2 | - | 0.30 +- 0.10 | 0.60 +- 0.20 |" in md
    write_report(table, tmp_path / "report")
    assert json.loads((tmp_path / "report/report.json").read_text()) == table


def test_each_arm_carries_its_changed_fraction_and_an_inert_one_is_named(tmp_path):
    runs = [_scores(tmp_path, "r", s, 0.2, 0.4, (c, c + 0.1)) for s, c in ((0, 0.1), (1, 0.2))]
    runs.append(_scores(tmp_path, "t", 0, 0.2, 0.4, (0.5, 0.7)))
    table = aggregate(load_scores(runs))
    assert table["r"]["P0"]["changed_fraction"] == pytest.approx(0.15)
    md = markdown(table)
    assert "| r | 2 | 0.20 (inert) |" in md and "| t | 1 | 0.60 |" in md


def test_bad_inputs_are_config_errors(tmp_path):
    with pytest.raises(ConfigError, match="no scores.json"):
        load_scores([tmp_path])
    with pytest.raises(ConfigError, match="unknown metric"):
        aggregate([], "best")
