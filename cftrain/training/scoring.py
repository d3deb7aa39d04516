"""The training run's periodic scores: every ``--score-every`` steps (and before the first
update), the deterministic policy on a fixed set of seeded episodes of the training
distribution, with the manipulation check against the pretrained actor and the std of the
policy's noise on the states it met.

Before any update a residual run's deterministic policy is r = 0, its episodes the actor's bit
for bit (``--residual-form substep``): the first row is the actor's score on those episodes, the
baseline every later row is paired with. Rows go to ``RUN/scores.csv`` (``step, score,
changed_fraction, torque_change, noise_std``) and to SB3's logger (``scores/...`` in
TensorBoard).
"""

from __future__ import annotations

import csv

import numpy as np

from cfdata.sim.actors import PretrainedActor
from cftrain.common.build import build_agent
from cftrain.common.config import TrainConfig
from cftrain.common.episodes import EpisodeWorld, episode_seeds, run_episode
from cftrain.common.manipulation import CHECK_EPISODES, TorqueWatch
from cftrain.common.runfolder import RunFolder
from cftrain.common.sb3 import BaseCallback

COLUMNS = ("step", "score", "changed_fraction", "torque_change", "noise_std")


class _Protocol:
    """The training distribution as an episode world takes it: the run's ranges and corner."""

    def __init__(self, cfg: TrainConfig) -> None:
        self.ranges = cfg.confounder_range
        self.excluded = cfg.excluded


#: The protocol index the score episodes' seeds are drawn with (none of the evaluations' own).
SCORE_PROTOCOL = 1_000_003


def score_policy(cfg: TrainConfig, model, rep, pool, constant) -> dict:
    """One row: the deterministic policy of ``model`` on the run's fixed score episodes, the
    manipulation check against the pretrained actor on its own states (a pass of its own on the
    first of them), and the noise std."""
    agent = build_agent(cfg, model, rep, pool, constant, cfg.seed)
    watch = TorqueWatch(agent, agent.reference or PretrainedActor(cfg.task))
    world = EpisodeWorld(_Protocol(cfg), cfg.task)
    seeds = episode_seeds(cfg.seed, SCORE_PROTOCOL, cfg.score_episodes)
    try:
        scores = [run_episode(world, agent, s, cfg.episode_steps)["full_integrated"] for s in seeds]
        for s in seeds[:CHECK_EPISODES]:  # the check's own pass
            run_episode(world, watch, s, cfg.episode_steps)
    finally:
        world.close()
    summary = watch.summary()
    return {
        "score": float(np.mean(scores)),
        "changed_fraction": summary["changed_fraction"],
        "torque_change": summary["torque_change"],
        "noise_std": noise_std(model),
    }


def noise_std(model, recent: int = 1000) -> float:
    """The mean std (before tanh) of the policy's Gaussian on the last ``recent`` observations
    of its replay buffer (the states training met; NaN before the first)."""
    import torch  # the policy's own tensors

    buffer = model.replay_buffer
    n = buffer.buffer_size if buffer.full else buffer.pos
    if n == 0:
        return float("nan")
    idx = (np.arange(buffer.pos - min(n, recent), buffer.pos)) % buffer.buffer_size
    obs = buffer.observations[idx, 0]
    with torch.no_grad():
        _, log_std, _ = model.actor.get_action_dist_params(
            torch.as_tensor(obs, device=model.device)
        )
    return float(log_std.exp().mean())


class PolicyScores(BaseCallback):
    """Every ``cfg.score_every`` steps, and once before the first update of a fresh run, a row of
    :func:`score_policy` in ``RUN/scores.csv`` and in SB3's logger."""

    def __init__(self, cfg: TrainConfig, run: RunFolder, rep, pool, state) -> None:
        super().__init__()
        self.cfg, self.run, self.rep, self.pool, self.state = cfg, run, rep, pool, state

    def _on_training_start(self) -> None:
        if self.num_timesteps == 0:
            self.score()

    def _on_step(self) -> bool:
        if self.num_timesteps % self.cfg.score_every == 0:
            self.score()
        return True

    def score(self) -> None:
        row = {"step": self.num_timesteps}
        kept = np.random.get_state()  # building a CausalWorld seeds numpy's global generator
        try:
            row |= score_policy(self.cfg, self.model, self.rep, self.pool, self.state.rep)
        finally:
            np.random.set_state(kept)
        for key in COLUMNS[1:]:
            self.logger.record(f"scores/{key}", row[key])
        fresh = not self.run.scores.is_file()
        with open(self.run.scores, "a", newline="") as f:
            writer = csv.writer(f)
            if fresh:
                writer.writerow(COLUMNS)
            writer.writerow([row["step"], *(f"{row[k]:.6g}" for k in COLUMNS[1:])])
