"""The robustness experiment, end to end and resumable (finished steps are skipped):
can an agent that reads U adapt to confounders it cannot see?

    python benchmarks/robustness.py                 # the CPU budget: about 3 h on 2 cores
    python benchmarks/robustness.py --quick         # a smoke run of every stage, minutes

1. CF data: counterfactual triplets over the wide ranges, pretrained actor (seed 21).
2. CF model: `cfmodels fit` (default preset); its U probes scored on a fresh recording (seed 22)
   that no design choice was tuned on.
3. The value-of-information map (no learning), `benchmarks/voi_map.py` into OUT/voi.
4. Arms x seeds: SAC as a residual over the pretrained actor (``--residual-form``, default
   torque: the form that reaches the motors), confounders latched per episode from the ranges
   minus a held-out corner; arms none, online, shuffled, oracle (privileged).
5. Every final checkpoint on the confounder protocols (the same seeded episodes for every arm,
   as long as a training episode) and on P0-P11.
   Stages 4-5 are one `cftrain sweep OUT/sweep.toml` (written from these options; with
   --jobs > 1 on a local Ray, a trial per core at a time).
6. The report: means with crossed-bootstrap 95% CIs, differences to `none` (the primary
   contrast, oracle minus none in range, declared here before the runs; the rest Holm-adjusted),
   the pretrained actor's and the do-nothing floor's rows, training curves, wall times
   (`OUT/report/robustness.md`);
   `--report-only` writes it from the runs evaluated so far.

Every command is printed, so any single step can be redone by hand; a step whose output exists
is skipped, and a killed SAC run resumes from its last checkpoint with its replay buffer (the
buffer holds every step of a run, so its size is the run's steps).
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
import time
from pathlib import Path

BIN = Path(sys.executable).parent
RANGES = ["block_mass=0.015:0.4", "floor_friction=0.3:1.2"]
CORNER = "block_mass=0.3:0.4,floor_friction=1.0:1.2"
PROTOCOLS = [
    f"in-range@{','.join(RANGES)}!{CORNER}",
    f"corner@{CORNER}",
    "beyond@block_mass=0.4:0.6,floor_friction=0.3:1.2",
]
#: The contrast declared primary before the experiment runs; every other one is Holm-adjusted.
PRIMARY = {"arm": "oracle", "baseline": "none", "protocol": "in-range"}
#: arm -> the options of `cftrain sac` that make it.
ARMS = {
    "none": ["--variant", "intervene", "--rep-mode", "none"],
    "online": ["--variant", "cf-intervene", "--rep-mode", "online"],
    "shuffled": ["--variant", "cf-intervene", "--rep-mode", "shuffled"],
    "oracle": ["--variant", "intervene", "--rep-mode", "oracle"],
    "constant": ["--variant", "cf-intervene", "--rep-mode", "constant"],
}


def run(cmd: list, log: Path | None = None, stdout_only: bool = False) -> float:
    """Run ``cmd`` (printed), its output into ``log`` (only stdout with ``stdout_only``);
    returns the wall time."""
    cmd = [str(c) for c in cmd]
    print("$", shlex.join([Path(cmd[0]).name, *cmd[1:]]), flush=True)
    t0 = time.perf_counter()
    if log is not None:
        log.parent.mkdir(parents=True, exist_ok=True)
    with open(log or "/dev/null", "w") as out:
        err = subprocess.DEVNULL if stdout_only else subprocess.STDOUT
        subprocess.run(cmd, check=True, stdout=out, stderr=err)
    return time.perf_counter() - t0


def ranges() -> list[str]:
    return [a for r in RANGES for a in ("--confounder-range", r)]


def cf_stage(args, times: dict) -> Path:
    data, model = args.out / "cf-data", args.out / "cf"
    if not list(data.glob("wide*.mcap")):
        times["cf_record"] = run(
            [
                BIN / "cfdata",
                "record",
                "--count",
                args.cf_triplets,
                "--workers",
                2,
                "--seed",
                21,
                *ranges(),
                "--out",
                data / "wide.mcap",
                "--force",
            ],
        )
    if not (model / "model.pt").is_file():
        again = "--resume" if (model / "checkpoint.pt").is_file() else "--force"
        times["cf_fit"] = run(
            [
                BIN / "cfmodels",
                "fit",
                *sorted(data.glob("wide*.mcap")),
                "--out",
                model,
                "--epochs",
                args.cf_epochs,
                "--seed",
                0,
                again,
            ],
        )
    fresh, probe = args.out / "cf-fresh/fresh.mcap", args.out / "cf-probe.json"
    if not fresh.is_file():
        run(
            [
                BIN / "cfdata",
                "record",
                "--count",
                args.fresh_triplets,
                "--seed",
                22,
                *ranges(),
                "--out",
                fresh,
                "--force",
            ]
        )
    if not probe.is_file():
        run([BIN / "cfmodels", "eval", fresh, "--model", model, "--json"], probe, True)
    return model


#: arm -> the TrainConfig fields that make it (the sweep's [arms.*] tables).
ARM_FIELDS = {
    arm: {opts[i].removeprefix("--").replace("-", "_"): opts[i + 1] for i in (0, 2)}
    for arm, opts in ARMS.items()
}


def has_primary(args) -> bool:
    return {PRIMARY["arm"], PRIMARY["baseline"]} <= set(args.arms)


def sweep_spec(args, cf_model: Path) -> dict:
    """Stages 4-5 as a `cftrain sweep` config: arms x seeds, each trained then evaluated."""
    arms = {}
    for arm in args.arms:
        fields = dict(ARM_FIELDS[arm])
        if fields["variant"] == "cf-intervene":
            fields["cf_model"] = str(cf_model)
        arms[arm] = fields
    return {
        "out": str(args.out / "arms"),
        "seeds": list(args.seeds),
        "base": {
            "steps": args.steps,
            "residual": True,
            "residual_form": args.residual_form,
            "episode_steps": args.episode_steps,
            "confounder_range": RANGES,
            "heldout_corner": [CORNER],
            "checkpoint_every": args.checkpoint_every,
            "save_replay_buffer": True,
            "sac": {"learning_starts": 1000, "buffer_size": args.steps},
        },
        "arms": arms,
        "eval_confounders": {
            "protocols": PROTOCOLS,
            "episodes": args.episodes,
            "seed": 0,
            "steps": args.episode_steps,
        },
        "eval": {"episodes": args.p_episodes, "seed": 0},
        **({"primary": PRIMARY} if has_primary(args) else {}),
    }


def sweep_stage(args, cf_model: Path, times: dict) -> list[Path]:
    """`cftrain sweep` (with --jobs > 1 on a local Ray: a trial per core at a time); finished
    trials are skipped, a killed one resumes from its last checkpoint."""
    from cftrain.sweeps.config import dumps

    config = args.out / "sweep.toml"
    config.write_text(dumps(sweep_spec(args, cf_model)) + "\n")
    ray = ["--ray", "local"] if args.jobs > 1 else []
    times["sweep (this invocation)"] = run([BIN / "cftrain", "sweep", config, *ray])
    return finished(args)


def reference_jobs(args) -> list[Path]:
    """The pretrained actor (the level every arm starts at) and the do-nothing floor (holding
    still) on the same protocols, episodes and horizon; one "seed" each: both are deterministic
    and the episodes are the same for every seed."""
    from cfdata.base import jsonfile
    from cfdata.sim.actors import PretrainedActor
    from cftrain.common.knobs import HoldStill
    from cftrain.evaluation.confounder_eval import evaluate_confounders
    from cftrain.evaluation.protocols import ConfounderProtocol

    out = []
    for name, make in (("pretrained", lambda: PretrainedActor("pushing")), ("hold", HoldStill)):
        folder = args.out / "reference" / f"{name}-s0"
        step = folder / "eval" / "step-000000000"
        scores = step / "confounder_scores.json"
        meta = {"label": name, "seed": 0, "steps": args.episode_steps, "episodes": args.episodes}
        if scores.is_file() and any(jsonfile.read(scores).get(k) != v for k, v in meta.items()):
            scores.unlink()  # made with other settings: made again
        if not scores.is_file():
            print(f"$ ({name} on the confounder protocols)", flush=True)
            protocols = tuple(ConfounderProtocol.parse(p) for p in PROTOCOLS)
            result = evaluate_confounders(
                make(), protocols, args.episodes, 0, steps=args.episode_steps
            )
            step.mkdir(parents=True, exist_ok=True)
            jsonfile.write(scores, {**meta, "protocols": result})
        if name == "pretrained" and not (step / "scores.json").is_file():
            run_cmd = [BIN / "cftrain", "eval", "--actor", "pretrained", "--episodes"]
            run([*run_cmd, args.p_episodes, "--seed", 0, "--out", step, "--resume"])
        out.append(folder)
    return out


def finished(args) -> list[Path]:
    """The arm runs evaluated on the confounder protocols so far."""
    return [
        r
        for arm in args.arms
        for seed in args.seeds
        if list((r := args.out / "arms" / f"{arm}-s{seed}").glob("eval/*/confounder_scores.json"))
    ]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument(
        "--out", type=Path, default=None, help="runs/robust (--quick: runs/robust-quick)"
    )
    ap.add_argument("--arms", nargs="+", default=["none", "online", "shuffled", "oracle"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    ap.add_argument("--steps", type=int, default=50_000)
    ap.add_argument("--episode-steps", type=int, default=300)
    ap.add_argument(
        "--residual-form",
        default="torque",
        choices=["torque", "target"],
        help="the residual's form (target: the earlier arms', which barely reach the motors)",
    )
    ap.add_argument("--checkpoint-every", type=int, default=10_000)
    ap.add_argument("--episodes", type=int, default=20, help="per confounder protocol")
    ap.add_argument("--p-episodes", type=int, default=2, help="per protocol of P0-P11")
    ap.add_argument("--cf-triplets", type=int, default=6000)
    ap.add_argument("--cf-epochs", type=int, default=40)
    ap.add_argument("--fresh-triplets", type=int, default=600)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="tiny sizes: a smoke run of every stage")
    ap.add_argument(
        "--report-only",
        action="store_true",
        help="train nothing: the report of the runs evaluated so far (and the reference)",
    )
    args = ap.parse_args()
    if args.quick:
        args.steps, args.episode_steps, args.checkpoint_every = 400, 100, 200
        args.episodes, args.p_episodes, args.seeds = 2, 1, args.seeds[:1]
        args.cf_triplets, args.cf_epochs, args.fresh_triplets = 60, 2, 20
    args.out = args.out or Path("runs/robust-quick" if args.quick else "runs/robust")
    args.out.mkdir(parents=True, exist_ok=True)
    times_path = args.out / "times.json"
    times = json.loads(times_path.read_text()) if times_path.is_file() else {}
    if args.report_only:
        report(finished(args), args, times)
        return
    t0 = time.perf_counter()
    cf_model = cf_stage(args, times)
    if not (args.out / "voi" / "voi.json").is_file():
        voi = [sys.executable, Path(__file__).parent / "voi_map.py", "--out", args.out / "voi"]
        quick = ["--quick"] if args.quick else []
        times["voi"] = run([*voi, *quick], log=args.out / "voi.txt")
    runs = sweep_stage(args, cf_model, times)
    times["this invocation"] = time.perf_counter() - t0
    times_path.write_text(json.dumps(times, indent=2))
    report(runs, args, times)


def report(runs: list[Path], args, times: dict) -> None:
    """``OUT/report/``: the arms and the pretrained actor's reference row."""
    from cftrain.analysis.robustness import Contrast, write_report

    runs = [*runs, *reference_jobs(args)]
    meta = {"steps": args.steps, "seeds": args.seeds, "arms": args.arms, "times": times}
    primary = Contrast(**PRIMARY) if has_primary(args) else None
    write_report(runs, args.out / "report", meta=meta, primary=primary)
    print((args.out / "report/robustness.md").read_text())


if __name__ == "__main__":
    main()
