"""The robustness report: arms x seeds evaluated on the confounder protocols (paired episodes)
and on P0-P11, as means with bootstrap 95% intervals and paired differences against a baseline
arm, with the training curves.

Input: run folders named ``ARM-sSEED`` holding ``eval/*/confounder_scores.json`` and
``eval/*/scores.json``. Output: ``robustness.json``, ``robustness.md``, ``curves.png``.
"""

from __future__ import annotations

import re
from collections import defaultdict
from pathlib import Path

import numpy as np

from cfdata import jsonfile
from cfdata.errors import ConfigError
from cftrain.stats import paired_difference, summary

_RUN = re.compile(r"^(?P<arm>.+)-s(?P<seed>\d+)$")


def _natural(name: str) -> tuple:
    """P2 before P10."""
    return tuple(int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name))


def _latest(run: Path, name: str) -> Path | None:
    found = sorted(run.glob(f"eval/*/{name}"))
    return found[-1] if found else None


def collect(runs: list[Path]) -> dict:
    """arm -> seed -> {"confounders": {protocol: scores (E,)}, "protocols": {P: mean}}."""
    table: dict = defaultdict(dict)
    for run in runs:
        m = _RUN.match(run.name)
        if m is None:
            raise ConfigError(f"{run}: run folders are named ARM-sSEED")
        entry: dict = {"confounders": {}, "protocols": {}}
        conf = _latest(run, "confounder_scores.json")
        if conf is not None:
            for name, p in jsonfile.read(conf)["protocols"].items():
                entry["confounders"][name] = np.array([e["full_integrated"] for e in p["episodes"]])
        scores = _latest(run, "scores.json")
        if scores is not None:
            for name, p in jsonfile.read(scores)["protocols"].items():
                entry["protocols"][name] = p["full_integrated"]["mean"]
        table[m["arm"]][int(m["seed"])] = entry
    return dict(table)


def _paired(table: dict, arm: str, key: str, protocol: str) -> tuple[list[int], np.ndarray]:
    seeds = sorted(s for s, e in table[arm].items() if protocol in e[key])
    rows = [np.atleast_1d(table[arm][s][key][protocol]) for s in seeds]
    return seeds, np.stack(rows) if rows else np.zeros((0, 0))


def analyse(table: dict, baseline: str = "none") -> dict:
    """Per protocol and arm: mean and 95% CI; the paired difference to ``baseline`` (the same
    seeds and, for the confounder protocols, the same episodes)."""
    out: dict = {"confounders": {}, "protocols": {}, "baseline": baseline}
    for key in ("confounders", "protocols"):
        names = sorted(
            {p for arm in table.values() for e in arm.values() for p in e[key]}, key=_natural
        )
        for protocol in names:
            row = {}
            for arm in table:
                seeds, scores = _paired(table, arm, key, protocol)
                if not len(seeds):
                    continue
                cell = summary(scores if key == "confounders" else scores.reshape(-1, 1))
                if arm != baseline and baseline in table:
                    base_seeds, base = _paired(table, baseline, key, protocol)
                    common = [s for s in seeds if s in base_seeds]
                    if common:
                        a = scores[[seeds.index(s) for s in common]]
                        b = base[[base_seeds.index(s) for s in common]]
                        if key == "protocols":
                            a, b = a.reshape(-1, 1), b.reshape(-1, 1)
                        cell["minus_" + baseline] = paired_difference(a, b)
                row[arm] = cell
            out[key][protocol] = row
    return out


def _cell(c: dict) -> str:
    if c["ci95"] is None:
        return f"{c['mean']:.3f} (one value)"
    lo, hi = c["ci95"]
    return f"{c['mean']:.3f} [{lo:.3f}, {hi:.3f}]"


def markdown(result: dict) -> str:
    """Two tables per kind of protocol: means [95% CI], and paired differences to the
    baseline (marked * when the interval excludes zero)."""
    lines, base = [], result["baseline"]
    for key, title in (("confounders", "Confounder protocols"), ("protocols", "P0-P11")):
        rows = result[key]
        if not rows:
            continue
        arms = sorted({a for r in rows.values() for a in r})
        lines += [f"### {title}", "", "| protocol | " + " | ".join(arms) + " |"]
        lines.append("|---|" + "---|" * len(arms))
        for name, r in rows.items():
            lines.append(
                f"| {name} | " + " | ".join(_cell(r[a]) if a in r else "" for a in arms) + " |"
            )
        others = [a for a in arms if a != base]
        lines += ["", f"Paired difference to `{base}` (* : the 95% interval excludes zero)", ""]
        lines += ["| protocol | " + " | ".join(others) + " |", "|---|" + "---|" * len(others)]
        for name, r in rows.items():
            cells = []
            for a in others:
                d = r.get(a, {}).get("minus_" + base)
                cells.append(_cell(d) + (" *" if d["excludes_zero"] else "") if d else "")
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def plot_curves(runs: list[Path], out: Path) -> None:
    """Mean training curve per arm (fractional success over 100 episodes), seeds averaged on a
    common step grid."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cftrain.curve import WINDOW, read_monitor

    by_arm: dict[str, list] = defaultdict(list)
    for run in runs:
        steps, success = read_monitor(run / "monitor.csv")
        if len(success):
            kernel = np.ones(min(WINDOW, len(success)))
            mean = np.convolve(success, kernel, "full")[: len(success)]
            mean /= np.convolve(np.ones(len(success)), kernel, "full")[: len(success)]
            by_arm[_RUN.match(run.name)["arm"]].append((steps, mean))
    fig, ax = plt.subplots(figsize=(7, 4))
    for arm, curves in sorted(by_arm.items()):
        grid = np.linspace(0, min(c[0][-1] for c in curves), 100)
        ys = np.array([np.interp(grid, s, m) for s, m in curves])
        ax.plot(grid, ys.mean(axis=0), label=f"{arm} ({len(curves)} seeds)")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("fractional success (training episodes)")
    ax.set_ylim(0, 1)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def write_report(
    runs: list[Path], out: Path, baseline: str = "none", meta: dict | None = None
) -> dict:
    result = {**(meta or {}), **analyse(collect(runs), baseline)}
    out.mkdir(parents=True, exist_ok=True)
    jsonfile.write(out / "robustness.json", result)
    (out / "robustness.md").write_text(markdown(result))
    plot_curves(runs, out / "curves.png")
    return result
