"""``cftrain eval``: CausalWorld's evaluation pipeline over the benchmark protocols P0-P11.

The agent is evaluated as an :class:`cftrain.common.agent.AgentPolicy` with the representation that
was active in the evaluated checkpoint (``rep.npy`` beside ``sac.zip``), or, for
``--rep-mode probe-privileged`` runs, with U from a probed twin of every evaluation episode
(privileged): each representation arm starts its episodes as
:mod:`cftrain.common.representations` says.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from cfdata.base import jsonfile
from cfdata.base.errors import CfdataError, ConfigError
from cfdata.data.tasks import task_spec
from cfdata.recording.config import EPISODE_STEPS
from cfdata.recording.seeds import item_seed
from cfdata.sim.actors import PretrainedActor
from cfdata.sim.pipeline import episode_pipeline
from cfdata.sim.policy import Policy
from cfdata.sim.sb3file import load_agent
from cfdata.sim.world import WorldSpec, benchmark
from cftrain.common.build import build_agent
from cftrain.common.config import (
    DEFAULT_EPISODES,
    METRICS,
    PROTOCOLS,
    EvalConfig,
    TrainConfig,
)
from cftrain.common.manipulation import CHECK_EPISODES, CHECK_KEYS, TorqueWatch
from cftrain.common.runfolder import RunFolder
from cftrain.evaluation.ray_eval import run_protocols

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
    policy: Policy,
    cfg: EvalConfig,
    protocol: str,
    make_pipeline=None,
    progress=None,
    reference: Policy | None = None,
) -> dict:
    """Run ``policy`` (obs (D,) -> action (9,), its sub-step hook in every step) through a
    pipeline of one protocol (``make_pipeline(adjusted=..., **kwargs)``,
    :func:`cfdata.sim.pipeline.episode_pipeline` by default); returns ``{metric: {"mean",
    "std"}}`` for the three fractional-success metrics and the number of episodes.
    ``progress(1)`` after each episode (every 834 steps of the pipeline's). With a ``reference``
    (the unadjusted actor), also the manipulation check (:mod:`cftrain.common.manipulation`, on
    the policy's own states, over every sub-step), in a pass of its own over the protocol's
    first :data:`cftrain.common.manipulation.CHECK_EPISODES` episodes: ``changed_fraction``,
    ``torque_change`` and ``inert``. The pipeline's episodes are told apart by their length
    (834 steps each: it stops an episode only at the task's time limit)."""
    make_pipeline = make_pipeline or episode_pipeline
    raw = _run_pipeline(policy, cfg, protocol, make_pipeline, cfg.episodes, progress)
    scores = raw[protocol]
    out: dict = {
        short: {"mean": float(scores[f"mean_{m}"]), "std": float(scores[f"std_{m}"])}
        for m, short in METRICS.items()
    }
    out["episodes"] = cfg.episodes
    if reference is not None:
        watch = TorqueWatch(policy, reference)
        _run_pipeline(watch, cfg, protocol, make_pipeline, min(CHECK_EPISODES, cfg.episodes))
        watch.records = watch.records[:CHECK_EPISODES]
        out.update({k: v for k, v in watch.summary().items() if k in CHECK_KEYS})
    return out


def _run_pipeline(policy, cfg: EvalConfig, protocol: str, make_pipeline, episodes, progress=None):
    """``episodes`` of one protocol through a pipeline, the protocol's own seed set first (its
    episodes are the same whatever their number); a watch's record split per episode."""
    pipeline = make_pipeline(adjusted=policy, **pipeline_kwargs(cfg, protocol))
    np.random.seed(protocol_seed(cfg.seed, protocol))  # the protocols sample from global numpy
    steps = [0]
    split = getattr(policy, "split", None)

    def step(obs):
        steps[0] += 1
        if progress and steps[0] % EPISODE_STEPS == 0 and steps[0] // EPISODE_STEPS <= episodes:
            progress(1)
        if split is not None and (steps[0] - 1) % EPISODE_STEPS == 0:
            split()
        return policy.act(np.asarray(obs, np.float32))

    raw = pipeline.evaluate_policy(step, fraction=episodes / DEFAULT_EPISODES)
    unreported = episodes - min(episodes, steps[0] // EPISODE_STEPS)
    if progress and unreported:  # episodes the step count did not see end
        progress(unreported)
    return raw


def evaluate_policy(policy: Policy, cfg: EvalConfig) -> dict:
    """:func:`evaluate_protocol` for every protocol of ``cfg``: protocol -> scores."""
    return {name: evaluate_protocol(policy, cfg, name) for name in cfg.protocols}


def _agent(checkpoint: Path, width: int, task: str, trust_pickle: bool = False):

    # nothing unpickled unless trust_pickle
    model = load_agent(checkpoint / "sac.zip", trust_pickle=trust_pickle, device="cpu")
    dim = task_spec(task).layout.dim
    if model.observation_space.shape[0] != dim + width:
        raise ConfigError(
            f"{checkpoint}: the agent reads {model.observation_space.shape[0]} values, the "
            f"{task} observation and representation give {dim + width}"
        )
    return model


def run_of(checkpoint: Path) -> Path:
    """The run folder of a checkpoint folder ``RUN/checkpoints/step-N``."""
    return Path(checkpoint).parents[1]


def run_agent(cfg: TrainConfig, checkpoint: Path, seed: int = 0, trust_pickle: bool = False):
    """The agent of a run checkpoint exactly as it trained, and the CF model active at that
    checkpoint (or None): its representation arm and its residual over the pretrained actor."""
    arm = cfg.arm
    rep = None
    if arm.needs_cf_model:
        from cfmodels.rep import CausalRepresentation  # torch, kept off the CLI's start-up

        cf_dir = checkpoint / "cf" if (checkpoint / "cf").is_dir() else Path(cfg.cf_model)
        rep = CausalRepresentation.load(cf_dir)
    constant = rep.constant if rep is not None else None
    if (checkpoint / "rep.npy").is_file():  # the vector active at the checkpoint
        from cfmodels.checkpoint import load_array  # torch, kept off the CLI's start-up

        constant = load_array(checkpoint / "rep.npy").astype(np.float32)
    pool = arm.pool(run_of(checkpoint), cfg, rep)
    width = arm.agent_parts(cfg, rep, seed, pool, constant).width
    model = _agent(checkpoint, width, cfg.task, trust_pickle)
    return build_agent(cfg, model, rep, pool, constant, seed), rep


def run_protocol(
    train_cfg: TrainConfig, checkpoint: Path, cfg: EvalConfig, protocol: str, progress=None
) -> dict:
    """One protocol through CausalWorld's pipeline with a fresh agent of a run checkpoint (so that
    no state crosses protocols); every episode starts with what the agent's arm sees at a start
    (:meth:`~cftrain.common.representations.base.Representation.pipeline`). Returns the
    protocol's scores (with the twin's start deviation for a privileged probe) and the agent's
    changed fraction against the pretrained actor (a residual agent's base; the task's actor for
    the others) on the agent's own states."""
    agent, rep = run_agent(train_cfg, checkpoint, cfg.seed, cfg.trust_pickle)
    reference = agent.reference or PretrainedActor(train_cfg.task)
    pipeline = train_cfg.arm.pipeline(agent, rep, train_cfg, cfg.task, cfg.seed)
    if pipeline is None:
        return evaluate_protocol(agent, cfg, protocol, progress=progress, reference=reference)
    scores = evaluate_protocol(agent, cfg, protocol, pipeline.make, progress, reference)
    return {**scores, **pipeline.extras()}


def label_of(cfg: TrainConfig) -> str:
    """``variant``, with the representation arm unless it is the variant's default, and
    ``(privileged)``."""
    label = cfg.variant.value
    if cfg.rep_mode != cfg.variant.default_rep_mode:
        label += f" {cfg.rep_mode}"
    if cfg.residual:
        label += {"target": " residual", "torque": " torque-residual"}.get(
            cfg.residual_form, f" {cfg.residual_form}-residual"
        )
    return label + (" (privileged)" if cfg.arm.privileged else "")


@dataclass(frozen=True)
class Subject:
    """What an evaluation evaluates: the pretrained actor of a task (``run_config`` None), or a
    run's checkpoint, and where its scores go."""

    label: str
    out: Path
    step: str | None = None
    run_config: TrainConfig | None = None
    checkpoint: Path | None = None

    def protocol(self, cfg: EvalConfig, name: str, progress=None) -> dict:
        """The scores of protocol ``name`` (a fresh agent for each protocol)."""
        if self.run_config is None:
            return evaluate_protocol(PretrainedActor(cfg.task), cfg, name, progress=progress)
        return run_protocol(self.run_config, self.checkpoint, cfg, name, progress)

    def identity(self, cfg: EvalConfig) -> dict:
        """What makes two evaluations the same (kept in their scores, checked on --resume)."""
        return {
            "label": self.label,
            "task": cfg.task,
            "run": str(cfg.run) if cfg.run else None,
            "step": self.step,
            "seed": cfg.seed,
            "episodes": cfg.episodes,
        }


def subject_of(cfg: EvalConfig) -> tuple[EvalConfig, Subject]:
    """The subject ``cfg`` names, and ``cfg`` with the task of the run it evaluates."""
    if cfg.actor is not None:
        out = cfg.out or Path("runs/eval") / f"pretrained-{cfg.task}"
        return cfg, Subject(f"pretrained {cfg.task}", out)
    config, path = checkpoint_of(cfg)
    cfg = replace(cfg, task=config.task)
    out = cfg.out or cfg.run / "eval" / path.name
    return cfg, Subject(label_of(config), out, path.name, config, path)


@dataclass(frozen=True)
class EvalResult:
    label: str
    #: protocol -> {metric: {"mean", "std"}, "episodes": n}, in the order of the protocols
    scores: dict
    out: Path
    #: what ``scores.json`` holds beside the protocols (label, task, seed, run, ...); from
    #: :func:`cftrain.evaluation.output.run_eval`, the whole of ``scores.json``
    content: dict = field(default_factory=dict)


def evaluate(
    cfg: EvalConfig, progress=None, log=None, subject: Subject | None = None
) -> EvalResult:
    """Compute the scores of every protocol of ``cfg`` and return them; writes nothing but the
    ``log`` it is given.

    ``log`` (a :class:`cftrain.evaluation.protocol_log.ProtocolLog`) holds protocols finished
    before, which are not run again, and keeps each protocol as it finishes. ``subject``: what
    :func:`subject_of` gave for ``cfg`` (resolved once by the caller, so that a checkpoint
    written meanwhile changes nothing). ``progress(1)`` after each episode.
    :func:`cftrain.evaluation.output.run_eval` writes ``scores.json`` and ``scores.png``."""
    cfg = cfg.validate()
    if subject is None:
        cfg, subject = subject_of(cfg)
    done = dict(log.done) if log is not None else {}
    todo = [name for name in cfg.protocols if name not in done]
    if progress and len(todo) < len(cfg.protocols):  # those kept from before
        progress((len(cfg.protocols) - len(todo)) * cfg.episodes)

    def keep(name: str, scores: dict) -> None:
        done[name] = scores
        if log is not None:
            log.save(name, scores)

    def one(name: str, progress=None) -> dict:  # a plain function: Ray runs it as a task
        return subject.protocol(cfg, name, progress)

    if cfg.ray is not None:
        each = (lambda n: progress(n * cfg.episodes)) if progress else None
        run_protocols(one, todo, cfg.ray, keep, each)
    else:
        for name in todo:
            keep(name, one(name, progress))
    identity = subject.identity(cfg)
    content = {k: identity[k] for k in ("label", "task", "seed", "run")}
    deviations = [s["probe_start_deviation"] for s in done.values() if "probe_start_deviation" in s]
    if deviations:
        content["probe_start_deviation"] = max(deviations)
    return EvalResult(subject.label, {p: done[p] for p in cfg.protocols}, subject.out, content)


def checkpoint_of(cfg) -> tuple[TrainConfig, Path]:
    """A run's config and the folder of the checkpoint ``cfg.checkpoint`` (the latest when
    None) of ``cfg.run``."""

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
