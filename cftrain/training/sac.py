"""``cftrain sac``: stable-baselines3 SAC on a variant's environment, checkpointed, resumable."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import torch

from cfdata.base.errors import ConfigError
from cfdata.base.lock import output_lock
from cfdata.base.outputs import check_output_folder
from cfdata.sim.sb3file import load_agent, load_replay
from cfmodels.checkpoint import load_array
from cfmodels.fitting import device_for
from cfmodels.rep import CausalRepresentation
from cftrain.common import replayable
from cftrain.common.config import TrainConfig, Variant
from cftrain.common.envs import make_env
from cftrain.common.runfolder import RunFolder
from cftrain.common.sb3 import SAC, CallbackList, Logger, configure_logger
from cftrain.training.callbacks import (
    REPLAY_FILE,
    AnchorToActor,
    Checkpoints,
    CriticWarmup,
    Iteration,
    Progress,
    ProgressReport,
)
from cftrain.training.curve import plot_curve
from cftrain.training.iteration import IterationState, Refit
from cftrain.training.representation import load_representation
from cftrain.training.scoring import PolicyScores


@dataclass
class TrainResult:
    run: RunFolder
    steps: int
    iterations: int


def new_sac(cfg: TrainConfig, env, device) -> SAC:
    """SAC with the run's settings. A residual run starts as the actor: its mean action zero and,
    with ``residual_log_std``, its noise small; with ``residual_warmup`` it takes no uniform-random
    first steps (``learning_starts`` 0: from its first step it acts, r near 0, and the critic
    learns, :class:`cftrain.training.callbacks.CriticWarmup`)."""
    s = cfg.sac
    warm = cfg.residual and cfg.residual_warmup is not None
    model = SAC(
        "MlpPolicy",
        env,
        learning_rate=s.learning_rate,
        buffer_size=s.buffer_size,
        learning_starts=0 if warm else s.learning_starts,
        batch_size=s.batch_size,
        tau=s.tau,
        gamma=s.gamma,
        train_freq=s.train_freq,
        gradient_steps=s.gradient_steps,
        ent_coef=s.ent_coef if s.target_entropy is None else f"auto_{s.ent_coef}",
        target_entropy="auto" if s.target_entropy is None else s.target_entropy,
        policy_kwargs={"net_arch": list(s.net_arch)},
        seed=cfg.seed,
        device=device,
        verbose=0,
    )
    if cfg.residual:
        zero_mean_actions(model)
        if cfg.residual_log_std is not None:
            small_noise(model, cfg.residual_log_std)
    return model


def zero_mean_actions(model: SAC) -> None:
    """The actor's mean action starts at zero (its last layer's weights and bias zeroed), so a
    residual agent starts exactly at the base actor's level."""
    with torch.no_grad():
        model.actor.mu.weight.zero_()
        model.actor.mu.bias.zero_()


def small_noise(model: SAC, log_std: float) -> None:
    """The actor's log std head starts at ``log_std`` everywhere (weights zeroed, bias set):
    exploration noise of about ``e^log_std`` of full scale before tanh (SB3's own starts near
    e^0, a near-random residual)."""
    with torch.no_grad():
        model.actor.log_std.weight.zero_()
        model.actor.log_std.bias.fill_(log_std)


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
    check_output_folder(Path(out))
    with output_lock(Path(out)):
        return _train(cfg, Path(out), resume, force, progress)


def _train(cfg: TrainConfig, out: Path, resume: bool, force: bool, progress) -> TrainResult:
    torch.set_num_threads(cfg.threads)
    device = device_for(cfg.device)
    rep = load_representation(cfg) if cfg.variant.uses_representation else None
    run = RunFolder(Path(out))
    run.check(cfg.to_json(), resume, force)
    latest = run.latest() if resume else None
    state = IterationState(rep=rep.constant if rep is not None else None)
    model = None
    if latest is not None:  # everything a resume reads, before anything is written
        state, rep = _resumed(latest, state, rep)
        model = _resumed_agent(cfg, latest[1], device)
    run.prepare(cfg.to_json(), resume, force)
    if latest is not None:
        run.truncate_monitor(latest[0])
    run.truncate_scores(latest[0] if latest is not None else -1)  # a fresh start keeps none
    pool = cfg.arm.pool(run.root, cfg, rep, build=True)  # fixed when the run starts, kept
    env, wrapper = make_env(cfg, rep, run.monitor, append=latest is not None, pool=pool)
    if wrapper is not None and state.rep is not None and hasattr(wrapper, "set_representation"):
        wrapper.set_representation(state.rep)
    if model is None:
        model = new_sac(cfg, env, device)
    else:
        set_env(model, env)
    _set_logger(model, cfg, run, fresh=latest is None)
    checkpoints = Checkpoints(run, cfg.checkpoint_every, state, cfg.save_replay_buffer)
    scores = PolicyScores(cfg, run, rep, pool, state) if cfg.score_every else None
    callbacks = _callbacks(cfg, run, state, wrapper, checkpoints, progress, scores)
    if latest is not None:  # the episode in progress and everything random, as they were
        for held in callbacks:  # a pending update under the warm-up and the anchor too
            if isinstance(held, CriticWarmup | AnchorToActor):
                held.hold(model)
        replayable.restore(model, latest[1], cfg.steps)
    _learn(model, cfg, callbacks, latest is None)
    if run.latest() is None or run.latest()[0] != model.num_timesteps:
        checkpoints.save()
    env.close()
    plot_curve(run.monitor, run.root / "curve.png", title=f"{cfg.task} {cfg.variant.value}")
    return TrainResult(run, model.num_timesteps, state.iteration)


def _resumed_agent(cfg: TrainConfig, checkpoint: Path, device) -> SAC:
    """The agent of a checkpoint (never unpickled), with its replay buffer when saved."""
    model = load_agent(checkpoint / "sac.zip", device=device)
    # its train_freq is pickled in the zip and not rebuilt (cfdata.sim.sb3file): the run's own
    model.train_freq = cfg.sac.train_freq
    model._convert_train_freq()
    if cfg.save_replay_buffer and (checkpoint / REPLAY_FILE).is_file():
        load_replay(model, checkpoint / REPLAY_FILE)
    return model


def _set_logger(model: SAC, cfg: TrainConfig, run: RunFolder, fresh: bool) -> None:
    """SB3's own TensorBoard output (a resume appends to SAC_1); without it, a logger with no
    outputs (SB3's default one would make an empty SB3-<time> temp folder)."""
    model.tensorboard_log = str(run.tensorboard) if cfg.tensorboard else None
    if cfg.tensorboard:
        logger = configure_logger(model.verbose, model.tensorboard_log, "SAC", fresh)
    else:
        logger = Logger(folder=None, output_formats=[])
    model.set_logger(logger)


def _callbacks(cfg, run, state, wrapper, checkpoints, progress, scores=None) -> list:
    """The critic's warm-up (a residual run), the iteration refits (causalcf-iter), the periodic
    scores, the checkpoints, then the progress report."""
    callbacks = []
    if cfg.residual and cfg.residual_warmup:
        callbacks.append(CriticWarmup(cfg.residual_warmup))
    if cfg.residual and cfg.residual_anchor:
        callbacks.append(AnchorToActor(cfg.residual_anchor))
    if scores is not None:
        callbacks.append(scores)
    if cfg.variant is Variant.CAUSALCF_ITER:
        refit = Refit(cfg, run, state, wrapper)
        callbacks.append(Iteration(cfg.iter_start, cfg.iter_every, cfg.steps, refit))
    callbacks.append(checkpoints)
    if progress is not None:
        callbacks.append(ProgressReport(progress))
    return callbacks


def _learn(model: SAC, cfg: TrainConfig, callbacks: list, fresh: bool) -> None:
    """SB3's ``learn`` for the steps the run still has to do."""
    remaining = cfg.steps - model.num_timesteps
    if remaining > 0:
        model.learn(
            remaining,
            callback=CallbackList(callbacks),
            reset_num_timesteps=fresh,
            tb_log_name="SAC",
        )


def set_env(model: SAC, env) -> None:
    """The resumed agent on this run's environment (its spaces must be the checkpoint's)."""
    try:
        model.set_env(env)
    except (ValueError, AssertionError) as exc:
        msg = f"the checkpoint's agent does not fit this run's environment ({exc})"
        raise ConfigError(msg) from None


def _resumed(latest: tuple[int, Path], state: IterationState, rep):
    """The iteration state and representation of the checkpoint a run resumes from."""
    folder = latest[1]

    saved_rep = load_array(folder / "rep.npy") if state.rep is not None else None
    state = IterationState.load(folder, saved_rep)  # rep width checked by the wrapper
    if state.cf_dir is not None:
        rep = CausalRepresentation.load(state.cf_dir)
    return state, rep
