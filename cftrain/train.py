"""``cftrain sac``: stable-baselines3 SAC on a variant's environment, checkpointed, resumable."""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import CallbackList

from cfmodels.fit import device_for
from cftrain.callbacks import Checkpoints, Iteration, Progress, ProgressReport
from cftrain.config import RepMode, TrainConfig, Variant
from cftrain.curve import plot_curve
from cftrain.envs import make_env
from cftrain.representation import load_representation
from cftrain.runfolder import RunFolder


@dataclass
class RunState:
    """What changes during a run besides SAC: the appended representation and, with
    causalcf-iter, the CF model it comes from."""

    rep: np.ndarray | None = None
    cf_dir: Path | None = None
    iteration: int = 0
    history: list[dict] = field(default_factory=list)


@dataclass
class TrainResult:
    run: RunFolder
    steps: int
    iterations: int


def new_sac(cfg: TrainConfig, env, device) -> SAC:
    s = cfg.sac
    return SAC(
        "MlpPolicy",
        env,
        learning_rate=s.learning_rate,
        buffer_size=s.buffer_size,
        learning_starts=s.learning_starts,
        batch_size=s.batch_size,
        tau=s.tau,
        gamma=s.gamma,
        train_freq=s.train_freq,
        gradient_steps=s.gradient_steps,
        ent_coef=s.ent_coef,
        policy_kwargs={"net_arch": list(s.net_arch)},
        seed=cfg.seed,
        device=device,
        verbose=0,
    )


def train(
    cfg: TrainConfig,
    out: Path,
    *,
    resume: bool = False,
    force: bool = False,
    progress: Progress | None = None,
) -> TrainResult:
    """Train SAC for ``cfg.steps`` environment steps in the run folder ``out``."""
    cfg = cfg.validate()
    torch.set_num_threads(cfg.threads)
    device = device_for(cfg.device)
    rep = load_representation(cfg) if cfg.variant.uses_representation else None
    run = RunFolder(Path(out))
    run.prepare(cfg.to_json(), resume, force)
    latest = run.latest() if resume else None
    state = RunState(rep=rep.constant if rep is not None else None)
    if latest is not None:
        step, folder = latest
        if (folder / "cf").is_dir():
            from cfmodels.rep import CausalRepresentation

            state.cf_dir, rep = folder / "cf", CausalRepresentation.load(folder / "cf")
        if state.rep is not None:  # checked against the model's width by the wrapper below
            state.rep = np.load(folder / "rep.npy")
        run.truncate_monitor(step)
    env, wrapper = make_env(cfg, rep, run.monitor, append=latest is not None)
    if wrapper is not None:
        wrapper.set_representation(state.rep)
    if latest is not None:
        model = SAC.load(latest[1] / "sac.zip", env=env, device=device)
        if (latest[1] / "replay.pkl").is_file():
            model.load_replay_buffer(latest[1] / "replay.pkl")
    else:
        model = new_sac(cfg, env, device)
    checkpoints = Checkpoints(run, cfg.checkpoint_every, state, cfg.save_replay_buffer)
    callbacks = [checkpoints]
    if progress is not None:
        callbacks.append(ProgressReport(progress))
    if cfg.variant is Variant.CAUSALCF_ITER:
        callbacks.append(
            Iteration(cfg.iter_start, cfg.iter_every, _refitter(cfg, run, state, wrapper))
        )
    remaining = cfg.steps - model.num_timesteps
    if remaining > 0:
        model.learn(remaining, callback=CallbackList(callbacks), reset_num_timesteps=latest is None)
    if run.latest() is None or run.latest()[0] != model.num_timesteps:
        checkpoints.save()
    env.close()
    plot_curve(run.monitor, run.root / "curve.png", title=f"{cfg.task} {cfg.variant.value}")
    return TrainResult(run, model.num_timesteps, state.iteration)


class AgentActor:
    """The SAC agent as a cfdata actor: raw observation -> action, with the representation
    that is active appended."""

    def __init__(self, model: SAC, state: RunState) -> None:
        self.model, self.state = model, state
        self.name = "sac-agent"

    def act(self, obs: np.ndarray) -> np.ndarray:
        x = np.concatenate([obs, self.state.rep]) if self.state.rep is not None else obs
        return np.asarray(self.model.predict(x, deterministic=True)[0], dtype=np.float32)


def _refitter(cfg: TrainConfig, run: RunFolder, state: RunState, wrapper):
    """causalcf-iter: record ``iter_triplets`` triplets with the agent into the run folder,
    refit the CF model from its last weights on them, update the representation."""
    from cfdata.config import RecordConfig
    from cfdata.record import record_shard
    from cfmodels import checkpoint
    from cfmodels.fit import fit
    from cfmodels.rep import CausalRepresentation

    def refit(model: SAC, step: int) -> None:
        k = state.iteration + 1
        run.iterations.mkdir(parents=True, exist_ok=True)
        path = run.iterations / f"iter-{k:03d}.mcap"
        rec = RecordConfig(
            task=cfg.task,
            count=cfg.iter_triplets,
            horizon=CausalRepresentation.load(state.cf_dir or cfg.cf_model).horizon,
            seed=cfg.seed * 1000 + k,
            out=path,
        ).validate()
        record_shard(rec, 0, lambda n: None, actor=AgentActor(model, state))
        init = state.cf_dir or Path(cfg.cf_model)
        fit_cfg = replace(
            checkpoint.load_model(init).config,
            epochs=cfg.iter_epochs,
            seed=cfg.seed + k,
            holdout="none",
            device="cpu",
        )
        out = run.root / "cf" / f"iter-{k:03d}"
        result = fit([path], fit_cfg, out, force=True, init=init)
        new = CausalRepresentation.load(out)
        state.cf_dir, state.iteration = out, k
        state.rep = new.constant
        if wrapper is not None:
            if cfg.rep_mode is RepMode.EPISODE:
                wrapper.encoder = new.infer
            wrapper.set_representation(new.constant)
        state.history.append(
            {
                "step": step,
                "iteration": k,
                "triplets": str(path),
                "model": str(out),
                "val_mse_moving": result.metrics["val_mse_moving"],
                "copy_c_mse_moving": result.metrics["copy_c_mse_moving"],
            }
        )
        (run.iterations / "history.json").write_text(json.dumps(state.history, indent=2))

    return refit
