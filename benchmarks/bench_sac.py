"""Representation overhead in SAC training (run by hand: python benchmarks/bench_sac.py).

SAC steps per second (the paper's settings, one torch thread) on the intervene environment with
the constant representation appended by the wrapper, against plain SB3 SAC on the same
environment without it, alternated and best of 2. Target: at most 3% slower. The SAC figure
includes the wider input layers (56 + R inputs); environment steps per second with and without
the wrapper (random actions, no learning) isolate the wrapper itself. Also the extra cost of one
``episode``-mode reset (probing rollout of T-1 steps, encoder, restart) against a plain reset.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).parent))
from common import best_of  # noqa: E402

from cfdata.recording.config import RecordConfig  # noqa: E402
from cfdata.recording.recorder import record  # noqa: E402
from cfmodels.config import preset  # noqa: E402
from cfmodels.fitting import fit  # noqa: E402
from cftrain.common.config import SACConfig, TrainConfig, Variant  # noqa: E402
from cftrain.common.envs import make_env  # noqa: E402
from cftrain.training.representation import load_representation  # noqa: E402
from cftrain.training.sac import new_sac  # noqa: E402


def cf_model(tmp: Path) -> Path:
    files = record(RecordConfig(count=24, workers=2, seed=0, out=tmp / "cf.mcap"))
    cfg = preset("default", epochs=2, holdout="none")
    return fit(files, cfg, tmp / "cf", cache_dir=tmp / "cache").out


def sac_speed(cfg: TrainConfig, rep, steps: int) -> float:
    env, _ = make_env(cfg, rep)
    model = new_sac(cfg, env, "cpu")
    t = time.perf_counter()
    model.learn(steps)
    speed = steps / (time.perf_counter() - t)
    env.close()
    return speed


def env_speed(env, steps: int = 2000) -> float:
    """Environment steps per second under random actions (no learning)."""
    env.reset(seed=0)
    t = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cf-model", type=Path)
    ap.add_argument("--steps", type=int, default=3000)
    args = ap.parse_args()
    torch.set_num_threads(1)
    tmp = Path(tempfile.mkdtemp(prefix="cftrain-bench-"))
    folder = args.cf_model or cf_model(tmp)
    sac = replace(SACConfig(), learning_starts=1000)
    plain = TrainConfig(variant=Variant.INTERVENE, sac=sac)
    with_rep = TrainConfig(variant=Variant.CF_INTERVENE, cf_model=folder, sac=sac)
    rep = load_representation(with_rep)
    speeds: dict[str, list[float]] = {"plain": [], "rep": []}
    for _ in range(2):
        speeds["plain"].append(sac_speed(plain, None, args.steps))
        speeds["rep"].append(sac_speed(with_rep, rep, args.steps))
    env_plain, _ = make_env(plain)
    env_rep, _ = make_env(with_rep, rep)
    env_speeds = [(env_speed(env_plain), env_speed(env_rep)) for _ in range(2)]
    env_episode, _ = make_env(replace(with_rep, rep_mode="probe-privileged"), rep)
    env_plain.reset(seed=0)
    env_episode.reset(seed=0)
    t_plain = best_of(env_plain.reset, 20)
    t_episode = best_of(env_episode.reset, 20)
    plain_s, rep_s = max(speeds["plain"]), max(speeds["rep"])
    print(
        json.dumps(
            {
                "steps": args.steps,
                "sac_plain_steps_per_s": round(plain_s, 1),
                "sac_with_rep_steps_per_s": round(rep_s, 1),
                "slowdown": round(1 - rep_s / plain_s, 4),
                "target_slowdown": 0.03,
                "rep_width": int(rep.dim),
                "env_plain_steps_per_s": round(max(e[0] for e in env_speeds), 1),
                "env_with_rep_wrapper_steps_per_s": round(max(e[1] for e in env_speeds), 1),
                "plain_reset_ms": round(1000 * t_plain, 2),
                "episode_mode_reset_ms": round(1000 * t_episode, 2),
                "episode_mode_extra_ms_per_episode": round(1000 * (t_episode - t_plain), 2),
                "probe_steps_per_episode": rep.horizon - 1,
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
