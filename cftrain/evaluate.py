"""``cftrain eval``: CausalWorld's evaluation pipeline over the benchmark protocols P0-P11.

The agent is evaluated as an :class:`cftrain.agent.AgentPolicy` with the representation that
was active in the evaluated checkpoint (``rep.npy`` beside ``sac.zip``), or, for
``--rep-mode episode`` runs, with U from a probed twin of every evaluation episode (privileged).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from cfdata.base import jsonfile
from cfdata.base.errors import CfdataError, ConfigError
from cfdata.format.layout import LAYOUT
from cfdata.recording.config import EPISODE_STEPS
from cfdata.recording.modes import item_seed
from cfdata.sim.policy import Policy
from cfdata.sim.world import WorldSpec, benchmark, evaluation_module
from cftrain.agent import AgentPolicy, Residual
from cftrain.config import DEFAULT_EPISODES, METRICS, PROTOCOLS, EvalConfig, RepMode, TrainConfig

__all__ = ["DEFAULT_EPISODES", "METRICS", "PROTOCOLS", "EvalConfig", "evaluate", "evaluate_policy"]


def pipeline_kwargs(cfg: EvalConfig, protocol: str) -> dict:
    """Arguments of CausalWorld's EvaluationPipeline for one protocol of ``cfg``: the task's
    world as :class:`cfdata.sim.world.WorldSpec` builds it for training."""
    spec = WorldSpec(cfg.task)
    return {
        "evaluation_protocols": [
            p for p in benchmark(cfg.task)["evaluation_protocols"] if p.get_name() == protocol
        ],
        "task_params": spec.task_params(),
        "world_params": spec.world_params(),
        "initial_seed": cfg.seed,
    }


def protocol_seed(seed: int, protocol: str) -> int:
    """The numpy seed of one protocol: its interventions depend on the seed and the protocol
    alone, not on which protocols ran before it (so that a resumed evaluation is exact)."""
    return item_seed(seed, PROTOCOLS.index(protocol), 13) % 2**32


def evaluate_protocol(
    policy: Policy, cfg: EvalConfig, protocol: str, make_pipeline=None, progress=None
) -> dict:
    """Run ``policy`` (obs (56,) -> action (9,)) through a pipeline of one protocol
    (``make_pipeline(**kwargs)``, CausalWorld's own by default); returns
    ``{metric: {"mean", "std"}}`` for the three fractional-success metrics and the number of
    episodes. ``progress(1)`` after each episode (every 834 steps of the pipeline's)."""
    make_pipeline = make_pipeline or evaluation_module().EvaluationPipeline
    pipeline = make_pipeline(**pipeline_kwargs(cfg, protocol))
    np.random.seed(protocol_seed(cfg.seed, protocol))  # the protocols sample from global numpy
    act, steps = policy.act, [0]

    def step(obs):
        steps[0] += 1
        if progress and steps[0] % EPISODE_STEPS == 0 and steps[0] // EPISODE_STEPS <= cfg.episodes:
            progress(1)
        return act(np.asarray(obs, np.float32))

    raw = pipeline.evaluate_policy(step, fraction=cfg.episodes / DEFAULT_EPISODES)
    unreported = cfg.episodes - min(cfg.episodes, steps[0] // EPISODE_STEPS)
    if progress and unreported:  # episodes the step count did not see end
        progress(unreported)
    scores = raw[protocol]
    out: dict = {
        short: {"mean": float(scores[f"mean_{m}"]), "std": float(scores[f"std_{m}"])}
        for m, short in METRICS.items()
    }
    out["episodes"] = cfg.episodes
    return out


def evaluate_policy(policy: Policy, cfg: EvalConfig) -> dict:
    """:func:`evaluate_protocol` for every protocol of ``cfg``: protocol -> scores."""
    return {name: evaluate_protocol(policy, cfg, name) for name in cfg.protocols}


def _agent(checkpoint: Path, width: int, trust_pickle: bool = False):
    from cfdata.sim.sb3file import load_agent

    # nothing unpickled unless trust_pickle
    model = load_agent(checkpoint / "sac.zip", trust_pickle=trust_pickle, device="cpu")
    if model.observation_space.shape[0] != LAYOUT.dim + width:
        raise ConfigError(
            f"{checkpoint}: the agent reads {model.observation_space.shape[0]} values, the "
            f"observation and representation give {LAYOUT.dim + width}"
        )
    return model


def run_of(checkpoint: Path) -> Path:
    """The run folder of a checkpoint folder ``RUN/checkpoints/step-N``."""
    return Path(checkpoint).parents[1]


def run_agent(cfg: TrainConfig, checkpoint: Path, seed: int = 0, trust_pickle: bool = False):
    """The agent of a run checkpoint exactly as it trained, and the CF model active at that
    checkpoint (or None): its representation mode and its residual over the pretrained actor."""
    from cfdata.sim.actors import PretrainedActor
    from cftrain.envs import episode_rep

    rep = None
    if cfg.rep_mode.needs_cf_model:
        from cfmodels.rep import CausalRepresentation

        cf_dir = checkpoint / "cf" if (checkpoint / "cf").is_dir() else Path(cfg.cf_model)
        rep = CausalRepresentation.load(cf_dir)
    residual = Residual(PretrainedActor(cfg.task), cfg.residual_alpha) if cfg.residual else None
    if cfg.rep_mode in (RepMode.NONE, RepMode.CONSTANT, RepMode.PROBE_PRIVILEGED):
        constant = rep.constant if rep is not None else None
        if cfg.rep_mode is RepMode.CONSTANT and (checkpoint / "rep.npy").is_file():
            from cfmodels.checkpoint import load_array

            constant = load_array(checkpoint / "rep.npy").astype(np.float32)
        width = 0 if constant is None else len(constant)
        agent = AgentPolicy(_agent(checkpoint, width, trust_pickle), constant, residual=residual)
    else:
        pool = None
        if cfg.rep_mode is RepMode.SHUFFLED:
            from cftrain import shuffle_pool

            pool = shuffle_pool.load(run_of(checkpoint) / shuffle_pool.FILE, rep.dim)
        per_episode = episode_rep(cfg, rep, seed, pool)
        model = _agent(checkpoint, per_episode.width, trust_pickle)
        agent = AgentPolicy(model, episode_rep=per_episode, residual=residual)
    return agent, rep


def _true_confounders(env, names: list[str]) -> dict[str, tuple[float, ...]]:
    """PRIVILEGED: the evaluation world's own mass and friction, for an oracle agent."""
    from cfdata.format.interventions import Target, current_value

    state = env.get_current_state_variables()
    return {n: current_value(Target(n), state) for n in names}


def run_protocol(
    train_cfg: TrainConfig, checkpoint: Path, cfg: EvalConfig, protocol: str, progress=None
) -> dict:
    """One protocol through CausalWorld's pipeline with a fresh agent of a run checkpoint (so that
    no state crosses protocols); every episode starts with what the agent's mode sees at a start.
    Returns the protocol's scores (with the twin's start deviation for a privileged probe)."""
    agent, rep = run_agent(train_cfg, checkpoint, cfg.seed, cfg.trust_pickle)
    if train_cfg.rep_mode is RepMode.PROBE_PRIVILEGED:
        from cftrain.probing import EpisodeProbe, probing_pipeline

        probe = EpisodeProbe(cfg.task, cfg.seed, rep.infer, rep.horizon)

        def make(**kwargs):
            return probing_pipeline(probe, lambda u: setattr(agent, "rep", u), **kwargs)

        scores = evaluate_protocol(agent, cfg, protocol, make, progress)
        return {**scores, "probe_start_deviation": probe.deviation}
    if agent.episode_rep is None:
        return evaluate_protocol(agent, cfg, protocol, progress=progress)
    from cftrain.probing import episode_pipeline

    names = [r.target.value for r in train_cfg.confounder_range]

    def on_start(obs, env) -> None:
        info = {"confounders": _true_confounders(env, names)} if names else {}
        agent.begin(obs, info)

    return evaluate_protocol(
        agent, cfg, protocol, lambda **kw: episode_pipeline(on_start, **kw), progress
    )


def label_of(cfg: TrainConfig) -> str:
    """``variant``, with the representation mode when there is one, and ``(privileged)``."""
    label = cfg.variant.value
    if cfg.rep_mode is not RepMode.NONE and not (
        cfg.rep_mode is RepMode.CONSTANT and cfg.variant.uses_representation
    ):
        label += f" {cfg.rep_mode.value}"
    if cfg.residual:
        label += " residual"
    return label + (" (privileged)" if cfg.rep_mode.privileged else "")


@dataclass(frozen=True)
class EvalResult:
    label: str
    scores: dict
    out: Path


def evaluate(cfg: EvalConfig, progress=None) -> EvalResult:
    """``cftrain eval``: evaluate a run's checkpoint (or the pretrained actor), protocol by
    protocol (kept as each finishes, see :mod:`cftrain.protocol_log`); writes ``scores.json``
    and ``scores.png`` into the output folder. ``progress(1)`` after each episode."""
    from cfdata.base.lock import output_lock
    from cftrain.protocol_log import ProtocolLog

    cfg = cfg.validate()
    if cfg.actor is not None:
        from cfdata.sim.actors import PretrainedActor

        label = f"pretrained {cfg.task}"
        out = cfg.out or Path("runs/eval") / f"pretrained-{cfg.task}"
        step = None

        def one(name: str, progress=None) -> dict:
            return evaluate_protocol(PretrainedActor(cfg.task), cfg, name, progress=progress)
    else:
        config, path = checkpoint_of(cfg)
        cfg = replace(cfg, task=config.task)
        label, out, step = label_of(config), cfg.out or cfg.run / "eval" / path.name, path.name

        def one(name: str, progress=None) -> dict:
            return run_protocol(config, path, cfg, name, progress)

    identity = {
        "label": label, "task": cfg.task, "run": str(cfg.run) if cfg.run else None, "step": step,
        "seed": cfg.seed, "episodes": cfg.episodes,
    }  # fmt: skip
    with output_lock(out):
        log = ProtocolLog.open(out / "scores.json", identity, cfg.resume, cfg.force)
        if log.complete is None:
            todo = [name for name in cfg.protocols if name not in log.done]
            if progress and len(todo) < len(cfg.protocols):  # those kept from before
                progress((len(cfg.protocols) - len(todo)) * cfg.episodes)
            if cfg.ray is not None:
                from cftrain.ray_eval import run_protocols

                each = (lambda n: progress(n * cfg.episodes)) if progress else None
                run_protocols(one, todo, cfg.ray, log.save, each)
            else:
                for name in todo:
                    log.save(name, one(name, progress))
            content = {"label": label, "task": cfg.task, "seed": cfg.seed, "run": identity["run"]}
            deviations = [s["probe_start_deviation"] for s in log.done.values()
                          if "probe_start_deviation" in s]  # fmt: skip
            if deviations:
                content["probe_start_deviation"] = max(deviations)
            log.complete = log.finish(content, list(cfg.protocols))
        scores = {p: log.complete["protocols"][p] for p in cfg.protocols}
        plot_scores(scores, label, out)
    return EvalResult(label, scores, out)


def checkpoint_of(cfg) -> tuple[TrainConfig, Path]:
    """A run's config and the folder of the checkpoint ``cfg.checkpoint`` (the latest when
    None) of ``cfg.run``."""
    from cftrain.runfolder import RunFolder

    folder = RunFolder(cfg.run)
    if not folder.config.is_file():
        raise ConfigError(f"{cfg.run}: not a cftrain run folder")
    try:
        config = TrainConfig.from_json(jsonfile.read(folder.config))
    except (ValueError, KeyError, TypeError, CfdataError):
        raise ConfigError(f"{folder.config}: not a valid run config") from None
    latest = folder.latest()
    if latest is None:
        raise ConfigError(f"{cfg.run}: no checkpoint yet")
    step = cfg.checkpoint if cfg.checkpoint is not None else latest[0]
    path = folder.checkpoint(step)
    if not (path / "sac.zip").is_file():
        raise ConfigError(f"{cfg.run}: no checkpoint at step {step}")
    return config, path


def plot_scores(scores: dict, label: str, out: Path) -> None:
    """``scores.png``: full-integrated fractional success per protocol."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(scores)
    means = [scores[p]["full_integrated"]["mean"] for p in names]
    fig, ax = plt.subplots(figsize=(max(4, 0.6 * len(names) + 1), 3.2))
    ax.bar(names, means)
    ax.set_ylim(0, 1)
    ax.set_ylabel("full-integrated fractional success")
    ax.set_title(label)
    fig.tight_layout()
    fig.savefig(out / "scores.png", dpi=100)
    plt.close(fig)
