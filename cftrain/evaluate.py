"""``cftrain eval``: CausalWorld's evaluation pipeline over the benchmark protocols P0-P11.

The agent is evaluated with the representation that was active in the evaluated checkpoint
(``rep.npy`` beside ``sac.zip``), appended to every observation the pipeline gives it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cfdata._causalworld import causal_world
from cfdata.errors import ConfigError
from cfdata.layout import LAYOUT
from cfdata.tasks import SKIP_FRAME, task_spec

PROTOCOLS = tuple(f"P{i}" for i in range(12))
#: CausalWorld's metric names and the short names of scores.json.
METRICS = {
    "full_integrated_fractional_success": "full_integrated",
    "last_fractional_success": "last",
    "last_integrated_fractional_success": "last_integrated",
}
DEFAULT_EPISODES = 200


@dataclass(frozen=True)
class EvalConfig:
    task: str = "pushing"
    protocols: tuple[str, ...] = PROTOCOLS
    #: Episodes per protocol (the paper: 200).
    episodes: int = DEFAULT_EPISODES
    seed: int = 0

    def validate(self) -> EvalConfig:
        task_spec(self.task)
        unknown = [p for p in self.protocols if p not in PROTOCOLS]
        if unknown or not self.protocols:
            raise ConfigError(f"unknown protocols {unknown}; known: {', '.join(PROTOCOLS)}")
        if self.episodes < 1:
            raise ConfigError("--episodes must be at least 1")
        return self


def _benchmark(task: str):
    causal_world()  # the gym.GoalEnv shim, before the evaluation modules import
    from causal_world.benchmark import PICKING_BENCHMARK, PUSHING_BENCHMARK

    return {"pushing": PUSHING_BENCHMARK, "picking": PICKING_BENCHMARK}[task]


#: The world the agents were trained in (CausalWorld's defaults for the shipped actors too).
WORLD_PARAMS = {
    "skip_frame": SKIP_FRAME,
    "action_mode": "joint_positions",
    "observation_mode": "structured",
    "normalize_observations": True,
    "normalize_actions": True,
}


def pipeline_kwargs(cfg: EvalConfig) -> dict:
    """Arguments of CausalWorld's EvaluationPipeline for ``cfg``."""
    bench = _benchmark(cfg.task)
    return {
        "evaluation_protocols": [
            p for p in bench["evaluation_protocols"] if p.get_name() in cfg.protocols
        ],
        "task_params": {
            "task_generator_id": cfg.task,
            "dense_reward_weights": np.array(task_spec(cfg.task).dense_reward_weights),
            "fractional_reward_weight": 1,
        },
        "world_params": dict(WORLD_PARAMS),
        "initial_seed": cfg.seed,
    }


def evaluate_policy(policy, cfg: EvalConfig, pipeline=None) -> dict:
    """Run ``policy(obs (56,)) -> action (9,)`` through the pipeline (CausalWorld's own unless
    given); returns, per protocol, ``{metric: {"mean", "std"}}`` for the three
    fractional-success metrics and the number of episodes."""
    cfg = cfg.validate()
    if pipeline is None:
        kwargs = pipeline_kwargs(cfg)  # imports CausalWorld with its shim first
        from causal_world.evaluation import EvaluationPipeline

        pipeline = EvaluationPipeline(**kwargs)
    np.random.seed(cfg.seed)  # the protocols sample their interventions from the global numpy
    raw = pipeline.evaluate_policy(policy, fraction=cfg.episodes / DEFAULT_EPISODES)
    out = {}
    for name, scores in raw.items():
        out[name] = {
            short: {"mean": float(scores[f"mean_{m}"]), "std": float(scores[f"std_{m}"])}
            for m, short in METRICS.items()
        }
        out[name]["episodes"] = cfg.episodes
    return out


def _agent(checkpoint: Path, rep: np.ndarray):
    from stable_baselines3 import SAC

    model = SAC.load(checkpoint / "sac.zip", device="cpu")
    width = model.observation_space.shape[0]
    if LAYOUT.dim + len(rep) != width:
        raise ConfigError(
            f"{checkpoint}: the agent reads {width} values, the observation and representation "
            f"give {LAYOUT.dim + len(rep)}"
        )
    return model


def agent_policy(checkpoint: Path):
    """``obs -> action`` of a run checkpoint folder, with its stored representation."""
    rep_path = checkpoint / "rep.npy"
    rep = np.load(rep_path).astype(np.float32) if rep_path.is_file() else np.zeros(0, np.float32)
    model = _agent(checkpoint, rep)

    def policy(obs: np.ndarray) -> np.ndarray:
        x = np.concatenate([np.asarray(obs, dtype=np.float32), rep])
        return model.predict(x, deterministic=True)[0]

    return policy


def evaluate_episode_agent(checkpoint: Path, cf_model: Path, cfg: EvalConfig) -> tuple[dict, float]:
    """Evaluate an ``--rep-mode episode`` checkpoint: U inferred at the start of every
    evaluation episode by probing a twin of it (:mod:`cftrain.probing`) with ``cf_model``, the CF
    model active at that checkpoint. Returns the scores and the largest difference between the
    twin's start observation and the pipeline's."""
    from cfmodels.rep import CausalRepresentation
    from cftrain.probing import EpisodeProbe, probing_pipeline

    cfg = cfg.validate()
    rep = CausalRepresentation.load(cf_model)
    model = _agent(checkpoint, rep.constant)
    current = {"u": rep.constant}
    probe = EpisodeProbe(cfg.task, WORLD_PARAMS, cfg.seed, rep.infer, rep.horizon)

    def policy(obs: np.ndarray) -> np.ndarray:
        x = np.concatenate([np.asarray(obs, dtype=np.float32), current["u"]])
        return model.predict(x, deterministic=True)[0]

    pipeline = probing_pipeline(
        probe, on_start=lambda u: current.update(u=u), **pipeline_kwargs(cfg)
    )
    return evaluate_policy(policy, cfg, pipeline), probe.deviation


def pretrained_policy(task: str):
    from cfdata.actors import PretrainedActor

    actor = PretrainedActor(task)
    return lambda obs: actor.act(np.asarray(obs, dtype=np.float32))


def write_scores(scores: dict, meta: dict, out: Path) -> None:
    """``scores.json`` and ``scores.png`` (full-integrated fractional success per protocol)."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "scores.json").write_text(json.dumps({**meta, "protocols": scores}, indent=2))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(scores)
    means = [scores[p]["full_integrated"]["mean"] for p in names]
    fig, ax = plt.subplots(figsize=(max(4, 0.6 * len(names) + 1), 3.2))
    ax.bar(names, means)
    ax.set_ylim(0, 1)
    ax.set_ylabel("full-integrated fractional success")
    ax.set_title(meta.get("label", ""))
    fig.tight_layout()
    fig.savefig(out / "scores.png", dpi=100)
    plt.close(fig)
