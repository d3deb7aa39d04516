"""The value-of-information map before any learning (``cftrain.analysis.voi``): pushing, picking and
the positive control (``kick``, ``cftrain.analysis.kick``).

    python benchmarks/voi_map.py                       # every task, 2 workers
    python benchmarks/voi_map.py --tasks kick          # the positive control alone
    python benchmarks/voi_map.py --tasks pushing --knobs effort effort_strike
    python benchmarks/voi_map.py --quick               # a smoke run

A grid of block mass x floor friction per task. Each cell is scored in parts, each kept in
``OUT/cells/TASK/CELL/PART.json`` as it finishes, so a killed run resumes where it stopped and a
knob added later runs alone: ``reference`` (the do-nothing floor and the pretrained actor) and one
part per knob (every value on the same seeded episodes as the reference, with each episode's
changed fraction on the knob's own states: ``cftrain.common.manipulation``). The control's one part
holds every kick speed and the unkicked floor. ``benchmarks/manipulation_check.py`` fills in the
changed fractions of parts imported from an earlier run (``--import-episodes``), on the
pretrained actor's states. Writes ``OUT/voi.json`` and ``OUT/voi.md`` from every part there is
(``--export DIR``: also into DIR, with every part in ``cells.json``, as ``docs/results/voi``
holds them). ``--import-cells DIR/cells.json --analyse-only`` analyses an exported map again.
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cfdata.base import jsonfile
from cfdata.base.atomic import write_text
from cftrain.analysis.voi import Grid, actor_key, knob_voi
from cftrain.common.knobs import is_actor
from cftrain.evaluation.confounder_eval import episode_seeds


@dataclass(frozen=True)
class Setting:
    """A grid, its horizon in steps, its knobs (name -> values), the CausalWorld task it runs
    (None: the setting's own name) and its paired episodes per cell (``--episodes`` overrides)."""

    grid: Grid
    horizon: int
    knobs: dict
    task: str | None = None
    episodes: int = 20


#: Pushing: the training ranges (mass 0.015-0.4 kg, friction 0.3-1.2), 300 steps (the push is
#: over by then). Picking: the masses where its success falls from about 0.9 to 0.1, the whole
#: 834-step episode (it must lift). The kick: friction columns of 0.06-0.25 (below the regime
#: where blocks tip), one mass bin (a slide does not depend on mass), 150 steps (the block is at
#: rest by step 71 at the latest: v / (mu g) at 0.5 m/s and friction 0.06). ``picking-mass``:
#: picking over five mass bins of 0.05-0.13 kg (where its success falls; it does not depend on
#: the floor's friction, one column), 40 paired episodes a cell, with the effort cap and the
#: fingertips' squeeze (newtons towards the block's centre, on top of the actor's) and the
#: lift-rate cap (newtons per m/s of a tip's rise above 0.05 m/s while the block is lifted).
SETTINGS = {
    "pushing": Setting(
        Grid((0.015, 0.1, 0.25, 0.4), (0.3, 0.6, 0.9, 1.2)),
        300,
        {
            "strike": [0.5, 1.0, 1.5, 2.0, 3.0],
            "gain": [0.5, 1.0, 1.5, 2.0, 3.0],
            "scale": [0.8, 0.9, 1.0, 1.1, 1.2],
            "effort": [0.25, 0.5, 0.75, 1.0],
            "effort_strike": [0.25, 0.5, 0.75, 1.0],
            "approach": [0.25, 0.5, 0.75, 1.0],
            "delay": [0.0, 5.0, 10.0, 20.0],
        },
    ),
    "picking": Setting(
        Grid((0.015, 0.05, 0.09, 0.13), (0.3, 0.6, 0.9, 1.2)),
        834,
        {"gain": [0.5, 1.0, 1.5, 2.0, 3.0], "scale": [0.8, 0.9, 1.0, 1.1, 1.2]},
    ),
    "picking-mass": Setting(
        Grid((0.05, 0.066, 0.082, 0.098, 0.114, 0.13), (0.3, 1.2)),
        834,
        {
            "effort": [0.25, 0.5, 0.75, 1.0],
            "squeeze": [0.0, 0.5, 1.0, 2.0],
            "lift": [0.0, 10.0, 40.0, 160.0],
        },
        task="picking",
        episodes=40,
    ),
    "kick": Setting(
        Grid((0.05, 0.1), (0.06, 0.1, 0.16, 0.25)),
        150,
        {"kick": [0.22, 0.26, 0.3, 0.34, 0.38, 0.42, 0.46, 0.5]},
    ),
}
CONTROL = "kick"


def setting(task: str, quick: bool) -> Setting:
    s = SETTINGS[task]
    if not quick:
        return s
    knobs = {k: v[:2] for k, v in s.knobs.items()}
    return Setting(s.grid, 40 if task != CONTROL else 60, knobs, s.task, 4)


def world_task(name: str) -> str:
    """The CausalWorld task a setting runs."""
    return SETTINGS[name].task or name


def episodes(name: str, given: int | None, quick: bool) -> int:
    """Paired episodes per cell of a setting: ``given`` (``--episodes``) or the setting's own."""
    return given or setting(name, quick).episodes


def parts(task: str, knobs: list[str] | None) -> list[str]:
    """The parts of one cell: the reference and the knobs asked for (the control: one)."""
    if task == CONTROL:
        return [CONTROL]
    return ["reference", *(k for k in SETTINGS[task].knobs if knobs is None or k in knobs)]


def _part_job(task: str, index: int, part: str, args: dict, path: str) -> str:
    from threadpoolctl import threadpool_limits

    from cftrain.analysis.kick import score_kick_cell
    from cftrain.analysis.voi import score_cell

    s = setting(task, args["quick"])
    protocol = s.grid.protocols()[index]
    seeds = episode_seeds(args["seed"], index, episodes(task, args["episodes"], args["quick"]))
    t0 = time.perf_counter()
    world = world_task(task)
    with threadpool_limits(1):
        if task == CONTROL:
            out = score_kick_cell(protocol, seeds, s.knobs[CONTROL], s.horizon)
        elif part == "reference":
            out = score_cell(world, protocol, seeds, {}, s.horizon)
        else:
            out = score_cell(world, protocol, seeds, {part: s.knobs[part]}, s.horizon, False)
    out.update(cell=protocol.name, horizon=s.horizon, changed_on="own states", check=CHECK)
    out["seconds"] = time.perf_counter() - t0
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    jsonfile.write(Path(path), out)
    return path


def part_path(out: Path, task: str, cell: str, part: str) -> Path:
    return out / "cells" / task / cell / f"{part}.json"


#: What a part's knobs and check are: the torque knobs at every sub-step, the check over every
#: sub-step. A knob part without it holds the earlier once-a-step knobs and first-sub-step check.
CHECK = "substep"


def stale(path: Path, part: str) -> bool:
    """Whether an existing knob part was made by the earlier knobs and check (its figures do not
    mix with this code's under the same names)."""
    from cftrain.common.knobs import CONTROLLED

    return part in CONTROLLED and jsonfile.read(path).get("check") != CHECK


def run_parts(args: argparse.Namespace, out: Path) -> None:
    """Every missing part, ``args.workers`` at a time, with progress lines."""
    jobs = []
    for task in args.tasks:
        for index, protocol in enumerate(setting(task, args.quick).grid.protocols()):
            for part in parts(task, args.knobs):
                path = part_path(out, task, protocol.name, part)
                if path.is_file() and stale(path, part):
                    raise SystemExit(
                        f"{path}: made by the earlier once-a-step knobs and check; use another "
                        "--out (or remove it) to map the knobs as they act now"
                    )
                if not path.is_file():
                    jobs.append((task, index, part, str(path)))
    cells = sum(len(setting(t, args.quick).grid.protocols()) for t in args.tasks)
    print(f"{len(jobs)} parts to run ({cells} cells in all)", flush=True)
    opts = {"quick": args.quick, "seed": args.seed, "episodes": args.episodes}
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        futures = [pool.submit(_part_job, t, i, p, opts, path) for t, i, p, path in jobs]
        for n, f in enumerate(as_completed(futures), 1):
            print(
                f"[{n}/{len(futures)}] {f.result()} ({time.perf_counter() - t0:.0f} s)", flush=True
            )


def _read_parts(out: Path, task: str, args: argparse.Namespace) -> tuple[list, dict]:
    """The cells' reference parts and, per knob, the cells' parts (knobs with every cell)."""
    s = setting(task, args.quick)
    names = [p.name for p in s.grid.protocols()]
    found: dict = {}
    for part in parts(task, None):
        paths = [part_path(out, task, n, part) for n in names]
        if all(p.is_file() for p in paths):
            found[part] = [jsonfile.read(p) for p in paths]
    for part, cells in found.items():
        for index, c in enumerate(cells):
            if c["seeds"] != episode_seeds(
                args.seed, index, episodes(task, args.episodes, args.quick)
            ):
                raise SystemExit(f"{out}: {task}/{part} of other settings; use another --out")
    return found.pop("reference", None), found


def _changed(cells: list[dict], kind: str, values: list[float]) -> np.ndarray | None:
    """(C, K, E) changed fractions of one knob's parts (NaN for the value that is the actor; E
    the episodes the check ran, the first of each cell's)."""
    if any("changed" not in c for c in cells):
        return None
    measured = [len(x) for c in cells for x in c["changed"].values()]
    e = max(measured) if measured else len(cells[0]["seeds"])
    nan = [float("nan")] * e
    return np.array(
        [
            [nan if is_actor(kind, v) else c["changed"][actor_key(kind, v)] for v in values]
            for c in cells
        ]
    )


def analyse(task: str, out: Path, args: argparse.Namespace) -> dict | None:
    """voi.json's entry of one task from the parts there are (None when there are none)."""
    from cftrain.analysis.kick import control_voi

    s = setting(task, args.quick)
    reference, knobs = _read_parts(out, task, args)
    if task == CONTROL:
        if CONTROL not in knobs:
            return None
        control = control_voi(s.knobs[CONTROL], knobs[CONTROL], s.grid, args.seed)
        control["changed_on"] = "the block's speed read back after the kick"
        return _header(task, knobs[CONTROL], s) | {"knobs": {CONTROL: control}}
    if reference is None:
        return None
    result = _header(task, reference, s) | {
        "hold": [float(np.mean(c["scores"]["hold"])) for c in reference],
        "pretrained": [float(np.mean(c["scores"]["pretrained"])) for c in reference],
        "knobs": {},
    }
    for kind, cells in knobs.items():
        values = s.knobs[kind]
        scores = np.array(
            [
                [(r if is_actor(kind, v) else c)["scores"][actor_key(kind, v)] for v in values]
                for r, c in zip(reference, cells, strict=True)
            ]
        )  # (C, K, E)
        entry = knob_voi(values, scores, s.grid, args.seed, _changed(cells, kind, values))
        entry["changed_on"] = cells[0].get("changed_on")
        result["knobs"][kind] = entry
    return result


def _header(task: str, cells: list[dict], s: Setting) -> dict:
    return {
        "grid": {"mass": s.grid.mass, "friction": s.grid.friction},
        "cells": [c["cell"] for c in cells],
        "horizon": s.horizon,
        "episodes": len(cells[0]["seeds"]),
    }


def _knob_line(kind: str, k: dict) -> str:
    lo, hi = k["ci95"]
    mono = [a for a, ok in k["monotone"].items() if ok] or ["neither"]
    cf = k.get("changed_fraction")
    check = "not measured" if cf is None else f"{cf:.3f} (on {k.get('changed_on')})"
    return (
        f"{kind}: VoI (cross-validated) {k['voi']:+.3f} [{lo:+.3f}, {hi:+.3f}] (95%, bootstrap "
        f"over paired episodes); in-sample {k['in_sample']:+.3f}; best single value "
        f"{k['best_single']:g}; best value monotone in: {', '.join(mono)}; changed fraction "
        f"{check}; **{k.get('verdict') or ('has value' if k['has_value'] else 'no value')}**."
    )


def _knob_table(r: dict, kind: str, k: dict) -> list[str]:
    floor = r.get("hold") or k.get("hold")
    head = "| cell | hold (floor) | " + " | ".join(f"{kind}={v:g}" for v in k["values"])
    lines = [head + " |", "|---|---|" + "---|" * len(k["values"])]
    for c, name in enumerate(r["cells"]):
        row = k["means"][c]
        best = int(np.argmax(row))
        cells = [f"**{v:.3f}**" if i == best else f"{v:.3f}" for i, v in enumerate(row)]
        lines.append(f"| {name} | {floor[c]:.3f} | " + " | ".join(cells) + " |")
    return lines


def _control_lines(k: dict) -> list[str]:
    sh = k["shuffled"]
    best = ", ".join(
        f"{b:g} (physics {p:.3f} at mean friction {f:.3f})"
        for b, p, f in zip(
            k["best_per_cell"], k["best_speed_physics"], k["friction_mean"], strict=True
        )
    )
    return [
        f"Best speed per friction column: {best}.",
        "",
        f"Friction labels shuffled ({sh['shuffles']} shuffles): VoI {sh['voi_mean']:+.3f} on "
        f"average (range {sh['voi_range'][0]:+.3f} to {sh['voi_range'][1]:+.3f}); lower bound "
        f"above 0 in {sh['lower_bound_above_0']} of {sh['shuffles']}.",
        "",
    ]


def markdown(results: dict) -> str:
    lines = []
    for task, r in results.items():
        lines += [
            f"### {task}: {r['episodes']} paired episodes per cell, {r['horizon']} steps",
            "",
            "Mean full-integrated fractional success; best value per cell in bold.",
            "",
        ]
        for kind, k in r["knobs"].items():
            lines += [*_knob_table(r, kind, k), "", _knob_line(kind, k), ""]
            if task == CONTROL:
                lines += _control_lines(k)
    return "\n".join(lines)


def import_episodes(path: Path, out: Path, args: argparse.Namespace) -> None:
    """Parts from an earlier run's ``episodes.json`` (task -> cell -> scores of every actor),
    for the parts not there yet; their changed fractions are left to
    ``benchmarks/manipulation_check.py``."""
    earlier = jsonfile.read(path)
    for task in args.tasks:
        if task not in earlier or task == CONTROL:
            continue
        for cell, c in earlier[task].items():
            for part in parts(task, args.knobs):
                names = ["hold", "pretrained"] if part == "reference" else None
                scores = {
                    n: v
                    for n, v in c["scores"].items()
                    if (n in names if names else n.startswith(f"{part}="))
                }
                target = part_path(out, task, cell, part)
                if scores and not target.is_file():
                    keep = {k: c[k] for k in ("seeds", "confounders", "horizon")}
                    target.parent.mkdir(parents=True, exist_ok=True)
                    jsonfile.write(
                        target, {**keep, "cell": cell, "scores": scores, "from": str(path)}
                    )


def import_cells(path: Path, out: Path) -> None:
    """The parts of an exported ``cells.json`` (task -> cell -> part) into ``out``, for the
    parts not there yet: an exported map analysed again (``--analyse-only``) with today's
    statistics."""
    for task, cells in jsonfile.read(path).items():
        for cell, found in cells.items():
            for part, data in found.items():
                target = part_path(out, task, cell, part)
                if not target.is_file():
                    target.parent.mkdir(parents=True, exist_ok=True)
                    jsonfile.write(target, data)


def _rounded(x):
    if isinstance(x, dict):
        return {k: _rounded(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_rounded(v) for v in x]
    return round(x, 6) if isinstance(x, float) else x


def export(out: Path, folder: Path, results: dict) -> None:
    """The map into ``folder``: ``voi.json``, ``voi.md`` and ``cells.json`` (task -> cell ->
    part, every part there is, to 6 decimals; confounders in the reference parts only); the
    control's entry and cells also in ``positive-kick/``."""
    cells: dict = {}
    for path in sorted((out / "cells").glob("*/*/*.json")):
        task, cell, part = path.parts[-3], path.parts[-2], path.stem
        data = jsonfile.read(path)
        if part not in ("reference", CONTROL):
            data.pop("confounders", None)
        cells.setdefault(task, {}).setdefault(cell, {})[part] = _rounded(data)
    control = folder / "positive-kick"
    folder.mkdir(parents=True, exist_ok=True)
    jsonfile.write(folder / "voi.json", results)
    (folder / "voi.md").write_text(markdown(results))
    compact = lambda path, obj: write_text(path, jsonfile.dumps(obj))  # noqa: E731
    compact(folder / "cells.json", {t: c for t, c in cells.items() if t != CONTROL})
    if CONTROL in results:
        control.mkdir(exist_ok=True)
        jsonfile.write(control / "voi.json", results[CONTROL])
        (control / "voi.md").write_text(markdown({CONTROL: results[CONTROL]}))
        compact(control / "cells.json", cells.get(CONTROL, {}))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", nargs="+", default=list(SETTINGS), choices=list(SETTINGS))
    ap.add_argument("--knobs", nargs="+", default=None, help="run only these knobs' parts")
    ap.add_argument(
        "--episodes",
        type=int,
        default=None,
        help="paired episodes per cell (default: 20; 40 for picking-mass)",
    )
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None, help="default runs/voi (--quick: -quick)")
    ap.add_argument("--quick", action="store_true", help="4 episodes, 40 steps, 2 values")
    ap.add_argument("--import-episodes", type=Path, default=None, help="an earlier episodes.json")
    ap.add_argument(
        "--import-cells", type=Path, default=None, help="an exported cells.json (its parts)"
    )
    ap.add_argument("--analyse-only", action="store_true", help="run nothing; write the map")
    ap.add_argument("--export", type=Path, default=None, help="also write the map into a folder")
    args = ap.parse_args()
    out = args.out or Path("runs/voi-quick" if args.quick else "runs/voi")
    if args.import_episodes:
        import_episodes(args.import_episodes, out, args)
    if args.import_cells:
        import_cells(args.import_cells, out)
    if not args.analyse_only:
        run_parts(args, out)
    results = {t: r for t in SETTINGS if (r := analyse(t, out, args)) is not None}
    jsonfile.write(out / "voi.json", results)
    (out / "voi.md").write_text(markdown(results))
    if args.export:
        export(out, args.export, results)
    print(markdown(results))
    print(json.dumps({t: {k: v["voi"] for k, v in r["knobs"].items()} for t, r in results.items()}))


if __name__ == "__main__":
    main()
