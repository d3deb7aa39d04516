"""SAC learner throughput, side by side on the real environment (run by hand).

    python benchmarks/bench_learner.py [--steps 3000]
    PYTHONPATH=/path/to/sbx-packages python benchmarks/bench_learner.py   # adds SBX

The intervene variant with the constant representation appended by the wrapper (a small CF model
fitted here), one core, the paper's SAC settings: SB3 as ``cftrain sac`` runs it; SB3 with its
cheap settings changed (a gradient step every 4 steps, 4 at a time; batch 128); and SBX's SAC
(JAX on the CPU), when the ``sbx`` package can be imported, on the same environment. Steps per
second over ``--steps`` steps after ``learning_starts`` (every step of the timed part learns).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).parent))
from bench_sac import cf_model  # noqa: E402

from cftrain.common.config import SACConfig, TrainConfig, Variant  # noqa: E402
from cftrain.common.envs import make_env  # noqa: E402
from cftrain.training.representation import load_representation  # noqa: E402
from cftrain.training.sac import new_sac  # noqa: E402

WARMUP = 1000


def timed(model, steps: int) -> float:
    model.learn(WARMUP)  # the warm-up: random actions, no gradient step
    t = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    return steps / (time.perf_counter() - t)


def sb3(cfg: TrainConfig, rep, steps: int) -> float:
    env, _ = make_env(cfg, rep)
    try:
        return timed(new_sac(cfg, env, "cpu"), steps)
    finally:
        env.close()


def sbx(cfg: TrainConfig, rep, steps: int) -> float | None:
    try:
        from sbx import SAC as SBXSAC
    except ImportError:
        return None
    env, _ = make_env(cfg, rep)
    s = cfg.sac
    model = SBXSAC(
        "MlpPolicy",
        env,
        learning_rate=s.learning_rate,
        buffer_size=s.buffer_size,
        learning_starts=WARMUP,
        batch_size=s.batch_size,
        tau=s.tau,
        gamma=s.gamma,
        train_freq=s.train_freq,
        gradient_steps=s.gradient_steps,
        policy_kwargs={"net_arch": list(s.net_arch)},
        seed=cfg.seed,
        verbose=0,
    )
    try:
        return timed(model, steps)
    finally:
        env.close()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=3000)
    args = ap.parse_args()
    torch.set_num_threads(1)
    os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false")
    tmp = Path(tempfile.mkdtemp(prefix="cftrain-learner-"))
    folder = cf_model(tmp)
    base = SACConfig(learning_starts=WARMUP)
    cfg = TrainConfig(variant=Variant.CF_INTERVENE, cf_model=folder, sac=base, episode_steps=300)
    rep = load_representation(cfg)
    tuned = TrainConfig(
        variant=Variant.CF_INTERVENE,
        cf_model=folder,
        episode_steps=300,
        sac=SACConfig(learning_starts=WARMUP, train_freq=4, gradient_steps=4, batch_size=128),
    )
    out = {
        "sb3_steps_per_s": sb3(cfg, rep, args.steps),
        "sb3_tuned_steps_per_s": sb3(tuned, rep, args.steps),
        "sbx_steps_per_s": sbx(cfg, rep, args.steps),
    }
    out["sb3_tuned_over_sb3"] = out["sb3_tuned_steps_per_s"] / out["sb3_steps_per_s"]
    if out["sbx_steps_per_s"] is not None:
        out["sbx_over_sb3"] = out["sbx_steps_per_s"] / out["sb3_steps_per_s"]
    print(json.dumps({k: (round(v, 2) if v else v) for k, v in out.items()}, indent=2))


if __name__ == "__main__":
    main()
