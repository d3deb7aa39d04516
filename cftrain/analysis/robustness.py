"""The robustness report: arms x seeds evaluated on the confounder protocols (paired episodes)
and on P0-P11, as means with bootstrap 95% intervals and paired differences against a baseline
arm, with the training curves.

Input: run folders named ``ARM-sSEED`` holding ``eval/*/confounder_scores.json`` and
``eval/*/scores.json``. Output: ``robustness.json``, ``robustness.md``, ``curves.png``.
"""

from __future__ import annotations

import re
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cfdata.base import jsonfile
from cfdata.base.atomic import write_text
from cfdata.base.errors import ConfigError
from cftrain.analysis.stats import MIN_EPISODES_FOR_STARS, difference, holm, summary
from cftrain.common.manipulation import INERT
from cftrain.training.curve import WINDOW, read_monitor

_RUN = re.compile(r"^(?P<arm>.+)-s(?P<seed>\d+)$")
#: The do-nothing floor's arm name (the score of holding still): shown, never contrasted.
FLOOR = "hold"


def _natural(name: str) -> tuple:
    """P2 before P10."""
    return tuple(int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name))


def _latest(run: Path, name: str) -> Path | None:
    found = sorted(run.glob(f"eval/*/{name}"))
    return found[-1] if found else None


def collect(runs: list[Path]) -> dict:
    """arm -> seed -> {"confounders": {protocol: scores (E,)}, "protocols": {P: mean},
    "episodes": {"protocols": {P: episodes behind that mean}}, "changed": {protocol: the
    agent's changed fraction on the confounder protocols, where measured}}."""
    table: dict = defaultdict(dict)
    for run in runs:
        m = _RUN.match(run.name)
        if m is None:
            raise ConfigError(f"{run}: run folders are named ARM-sSEED")
        entry: dict = {
            "confounders": {},
            "protocols": {},
            "episodes": {"protocols": {}},
            "changed": {},
        }
        conf = _latest(run, "confounder_scores.json")
        if conf is not None:
            for name, p in jsonfile.read(conf)["protocols"].items():
                entry["confounders"][name] = np.array([e["full_integrated"] for e in p["episodes"]])
                if isinstance(p.get("changed_fraction"), int | float):
                    entry["changed"][name] = float(p["changed_fraction"])
        scores = _latest(run, "scores.json")
        if scores is not None:
            for name, p in jsonfile.read(scores)["protocols"].items():
                entry["protocols"][name] = p["full_integrated"]["mean"]
                if "episodes" in p:
                    entry["episodes"]["protocols"][name] = int(p["episodes"])
        table[m["arm"]][int(m["seed"])] = entry
    return dict(table)


@dataclass(frozen=True)
class Contrast:
    """The one contrast an experiment declares primary before it runs: ``arm`` minus
    ``baseline`` on ``protocol``. Reported with its unadjusted interval; every other contrast is
    Holm-adjusted."""

    arm: str
    baseline: str
    protocol: str

    @classmethod
    def from_json(cls, data: dict, where: str = "[primary]") -> Contrast:
        if not isinstance(data, dict) or set(data) != {"arm", "baseline", "protocol"}:
            raise ConfigError(f"{where}: give exactly arm, baseline and protocol")
        if not all(isinstance(v, str) and v for v in data.values()):
            raise ConfigError(f"{where}: arm, baseline and protocol are names")
        return cls(**data)

    def to_json(self) -> dict:
        return {"arm": self.arm, "baseline": self.baseline, "protocol": self.protocol}


def _scores(table: dict, arm: str, key: str, protocol: str) -> np.ndarray:
    """(S, E) of one arm on one protocol: every seed that has it (E = 1 for P0-P11, whose
    files keep only the mean)."""
    rows = [
        np.atleast_1d(e[key][protocol]) for _, e in sorted(table[arm].items()) if protocol in e[key]
    ]
    if len({len(r) for r in rows}) > 1:
        raise ConfigError(f"{arm} on {protocol}: its seeds were evaluated on different episodes")
    return np.stack(rows) if rows else np.zeros((0, 0))


def _has(table: dict, arm: str, key: str, protocol: str) -> bool:
    return arm in table and any(protocol in e[key] for e in table[arm].values())


def analyse(table: dict, baseline: str = "none", primary: Contrast | None = None) -> dict:
    """Per protocol and arm: mean with the two-way (seed + episode) 95% CI and the t-interval over
    seeds; the difference to ``baseline`` on the same episodes (each arm's seeds drawn on
    their own, so a one-row reference is compared with the baseline's mean over all its seeds).

    Every difference except ``primary``'s carries a Holm-adjusted p-value over all of them
    (``p_holm``); ``star`` marks an adjusted p below 0.05 on a cell of at least
    ``MIN_EPISODES_FOR_STARS`` episodes per seed. The floor (:data:`FLOOR`) gets no difference.
    """
    out: dict = {"confounders": {}, "protocols": {}, "baseline": baseline}
    out["primary"] = primary.to_json() if primary else None
    family: list[dict] = []
    for key in ("confounders", "protocols"):
        names = sorted(
            {p for arm in table.values() for e in arm.values() for p in e[key]}, key=_natural
        )
        for protocol in names:
            out[key][protocol] = _row(table, key, protocol, baseline, primary, family)
    found = primary is not None and any(
        c.get("minus_" + baseline, {}).get("primary")
        for k in ("confounders", "protocols")
        for r in out[k].values()
        for c in r.values()
    )
    out["primary_found"] = found
    for d, p in zip(family, holm([d["p"] for d in family]), strict=True):
        d["p_holm"] = p
        d["star"] = p < 0.05 and d["episodes"] >= MIN_EPISODES_FOR_STARS
    out["contrasts"] = len(family)
    out["changed"] = changed_by_arm(table)
    return out


def changed_by_arm(table: dict) -> dict:
    """arm -> the median over its seeds and confounder protocols of the agent's changed
    fraction (:mod:`cftrain.common.manipulation`), for the arms whose evaluations hold it."""
    out = {}
    for arm, seeds in table.items():
        found = [c for e in seeds.values() for c in e.get("changed", {}).values()]
        if found:
            out[arm] = float(np.median(found))
    return out


def _row(
    table: dict, key: str, protocol: str, baseline: str, primary: Contrast | None, family: list
) -> dict:
    """Every arm's cell of one protocol, with its difference to ``baseline`` (added to
    ``family``, the differences Holm adjusts, unless it is the primary one)."""
    row = {}
    for arm in table:
        if not _has(table, arm, key, protocol):
            continue
        scores = _scores(table, arm, key, protocol)
        scores = scores if key == "confounders" else scores.reshape(-1, 1)
        cell = summary(scores)
        cell["episodes"] = _episodes(table, arm, key, protocol)
        if arm not in (baseline, FLOOR) and _has(table, baseline, key, protocol):
            base = _scores(table, baseline, key, protocol)
            base = base if key == "confounders" else base.reshape(-1, 1)
            if base.shape[1] != scores.shape[1]:
                raise ConfigError(
                    f"{arm} and {baseline} on {protocol} were evaluated on different "
                    f"episodes ({scores.shape[1]} and {base.shape[1]})"
                )
            d = difference(scores, base)
            d["episodes"] = cell["episodes"]
            d["primary"] = primary == Contrast(arm, baseline, protocol)
            cell["minus_" + baseline] = d
            if not d["primary"] and d["p"] is not None:
                family.append(d)
        row[arm] = cell
    return row


def _episodes(table: dict, arm: str, key: str, protocol: str) -> int:
    """Episodes behind each seed's number (for P0-P11, the count its scores file gives)."""
    counts = [e.get("episodes", {}).get(key, {}).get(protocol) for e in table[arm].values()]
    counts = [c for c in counts if c is not None]
    if counts:
        return int(min(counts))
    return int(_scores(table, arm, key, protocol).shape[1]) if key == "confounders" else 0


def _cell(c: dict) -> str:
    if c["ci95"] is None:
        return f"{c['mean']:.3f} (one value)"
    lo, hi = c["ci95"]
    return f"{c['mean']:.3f} [{lo:.3f}, {hi:.3f}]"


def _difference_cell(d: dict) -> str:
    text = _cell(d)
    if d.get("primary"):
        p = "" if d["p"] is None else f", p={d['p']:.3f}"
        return f"**{text}** (primary{p})"
    if "p_holm" in d:
        text += f" p_holm={d['p_holm']:.2f}"
    return text + (" *" if d.get("star") else "")


def _changed_lines(changed: dict) -> list[str]:
    """The arms' changed fractions, an inert one named (nothing when none was measured)."""
    if not changed:
        return []
    parts = [
        f"`{arm}` {c:.3f}" + (" (**inert**)" if c < INERT else "")
        for arm, c in sorted(changed.items())
    ]
    return [
        "Changed fraction (the manipulation check: the share of joint-steps whose applied torque "
        "differs from the pretrained actor's on the same state by more than 1% of the cap, "
        "median over seeds and confounder protocols; inert below 0.25): " + ", ".join(parts) + ".",
        "",
    ]


def markdown(result: dict) -> str:
    """Two tables per kind of protocol: means [95% CI], and differences to the baseline (the
    primary contrast in bold; * : Holm-adjusted p < 0.05 on cells of at least 10 episodes)."""
    lines = []
    base = result["baseline"]
    primary = result.get("primary")
    if primary:
        missing = (
            ""
            if result.get("primary_found", True)
            else " It is not in these results yet (its arm, baseline or protocol is missing)."
        )
        lines += [
            f"Primary contrast (declared before the run): `{primary['arm']}` minus "
            f"`{primary['baseline']}` on `{primary['protocol']}`.{missing} Every other "
            f"difference is Holm-adjusted over the {result['contrasts']} others.",
            "",
        ]
    lines += _changed_lines(result.get("changed") or {})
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
        others = [a for a in arms if a not in (base, FLOOR)]
        lines += [
            "",
            f"Difference to `{base}` on the same episodes [two-way 95% CI] (* : "
            f"Holm-adjusted p < 0.05, on cells of at least {MIN_EPISODES_FOR_STARS} episodes "
            "per seed)",
            "",
        ]
        lines += ["| protocol | " + " | ".join(others) + " |", "|---|" + "---|" * len(others)]
        for name, r in rows.items():
            cells = []
            for a in others:
                d = r.get(a, {}).get("minus_" + base)
                cells.append(_difference_cell(d) if d else "")
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def plot_curves(runs: list[Path], out: Path) -> None:
    """Mean training curve per arm (fractional success over 100 episodes), seeds averaged on a
    common step grid."""
    # matplotlib, PIL: imported where used, not at start-up
    import matplotlib

    matplotlib.use("Agg")
    # matplotlib, PIL: imported where used, not at start-up
    import matplotlib.pyplot as plt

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
    if ax.get_legend_handles_labels()[0]:  # arms without a curve draw nothing
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def write_report(
    runs: list[Path],
    out: Path,
    baseline: str = "none",
    meta: dict | None = None,
    primary: Contrast | None = None,
) -> dict:
    result = {**(meta or {}), **analyse(collect(runs), baseline, primary)}
    out.mkdir(parents=True, exist_ok=True)
    jsonfile.write(out / "robustness.json", result)
    write_text(out / "robustness.md", markdown(result))  # whole or not at all
    plot_curves(runs, out / "curves.png")
    return result
