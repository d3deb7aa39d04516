"""SB3 callbacks of a training run: checkpoints, progress, CF-model iteration."""

from __future__ import annotations

import shutil
import time
from collections import deque
from collections.abc import Callable

import numpy as np

from cfdata.sim.sb3file import save_replay
from cftrain.common import replayable
from cftrain.common.runfolder import RunFolder
from cftrain.common.sb3 import BaseCallback

#: The replay buffer beside a checkpoint: plain arrays, never a pickle.
REPLAY_FILE = "replay.npz"

#: ``progress(steps_done, recent_success)`` now and then.
Progress = Callable[[int, float | None], None]


class Checkpoints(BaseCallback):
    """Every ``every`` steps: the SAC model, the representation active then, the replay buffer
    (optional) and the current CF model (when it is refitted during the run); then latest.json."""

    def __init__(self, run: RunFolder, every: int, state, replay: bool) -> None:
        super().__init__()
        self.run = run
        self.every = every
        self.state = state
        self.replay = replay

    def _on_step(self) -> bool:
        if self.num_timesteps % self.every == 0:
            self.save(pending=self._pending())
        return True

    def _pending(self) -> dict:
        """The transition of this step, which SB3 stores only after the callbacks."""
        loc = self.locals
        return {
            "last_obs": self.model._last_obs,
            "buffer_action": loc["buffer_actions"],
            "new_obs": loc["new_obs"],
            "reward": loc["rewards"],
            "done": loc["dones"],
            "infos": loc["infos"],
        }

    def save(self, pending: dict | None = None) -> None:
        """The checkpoint of this step, with what an exact resume needs
        (:mod:`cftrain.common.replayable`; ``pending``: see
        :func:`cftrain.common.replayable.save`)."""
        step = self.num_timesteps
        folder = self.run.checkpoint(step)
        folder.mkdir(parents=True, exist_ok=True)
        self.model.save(folder / "sac.zip")
        if self.state.rep is not None:
            np.save(folder / "rep.npy", self.state.rep)
        if self.replay:
            save_replay(self.model, folder / REPLAY_FILE)
        if self.state.cf_dir is not None and self.state.cf_dir != folder / "cf":
            shutil.copytree(self.state.cf_dir, folder / "cf", dirs_exist_ok=True)
        self.state.save(folder)
        replayable.save(self.model, folder, pending)
        self.run.mark_latest(step)


class ProgressReport(BaseCallback):
    """Calls ``progress`` every ``every`` steps with the mean fractional success of the last 100
    finished episodes."""

    def __init__(self, progress: Progress, every: int = 100) -> None:
        super().__init__()
        self.progress = progress
        self.every = every
        self.recent: deque[float] = deque(maxlen=100)
        self.t0 = time.perf_counter()

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", []):
            if "episode" in info:
                self.recent.append(float(info.get("fractional_success", np.nan)))
        if self.num_timesteps % self.every == 0:
            self.progress(self.num_timesteps, float(np.mean(self.recent)) if self.recent else None)
        return True


class Iteration(BaseCallback):
    """causalcf-iter: at ``start`` steps and every ``every`` after, ``refit(model, step)``
    records triplets with the current agent and refits the CF model. No refit at the run's last
    step ``end``: no step would train with its representation. Put it before
    :class:`Checkpoints`, so that a checkpoint at a refit's step holds the refit."""

    def __init__(self, start: int, every: int, end: int, refit: Callable) -> None:
        super().__init__()
        self.start = start
        self.every = every
        self.end = end
        self.refit = refit

    def _on_step(self) -> bool:
        n = self.num_timesteps
        if self.start <= n < self.end and (n - self.start) % self.every == 0:
            self.refit(self.model, n)
        return True


class CriticWarmup(BaseCallback):
    """Only the critic learns until step ``until``: every gradient of the actor's parameters
    (and of a learned entropy coefficient) is zeroed through torch's own tensor hooks, so Adam,
    whose moments then stay at zero, leaves them exactly where they started while the critic
    learns its value from the transitions it collects (a residual run's: the pretrained
    actor's, with r = 0 plus the small noise). At the release both optimizers' states are
    cleared: the actor then starts as with a fresh Adam (its step count 0), not with the bias
    correction of the thousands of empty steps the warm-up counted. :meth:`hold` installs the
    hooks (before a resumed run's pending update as well as at training start)."""

    def __init__(self, until: int) -> None:
        super().__init__()
        self.until = until
        self._handles: list = []

    @property
    def frozen(self) -> bool:
        return bool(self._handles)

    def _frozen_params(self, model) -> list:
        params = list(model.actor.parameters())
        if getattr(model, "ent_coef_optimizer", None) is not None:
            params.append(model.log_ent_coef)
        return params

    def hold(self, model) -> None:
        """The hooks, while ``model`` is still within the warm-up (once)."""
        if self._handles or model.num_timesteps >= self.until:
            return
        zero = lambda g: g.new_zeros(g.shape)  # noqa: E731
        self._handles = [p.register_hook(zero) for p in self._frozen_params(model)]

    def _on_training_start(self) -> None:
        self.hold(self.model)

    def _on_step(self) -> bool:
        if self._handles and self.num_timesteps >= self.until:
            self.release()
            self.model.actor.optimizer.state.clear()
            if getattr(self.model, "ent_coef_optimizer", None) is not None:
                self.model.ent_coef_optimizer.state.clear()
        return True

    def _on_training_end(self) -> None:
        self.release()

    def release(self) -> None:
        for handle in self._handles:
            handle.remove()
        self._handles = []


class AnchorToActor(BaseCallback):
    """A residual run's policy held near the actor: the actor's loss gains ``weight`` times the
    batch mean of ``||mu(s)||^2``, ``mu`` its mean action before tanh (r = 0 is the pretrained
    actor). Added through torch's own hooks: each forward of the policy's mean layer that
    builds a graph (the actor's loss; never the critic's targets or acting) adds
    ``2 weight mu / B`` to that output's gradient, the gradient of the term."""

    def __init__(self, weight: float) -> None:
        super().__init__()
        self.weight = weight
        self._handle = None

    def hold(self, model) -> None:
        """The hook on ``model``'s mean layer (once; before a resumed run's pending update as
        well as at training start)."""
        if self._handle is not None:
            return
        weight = self.weight

        def forward(module, inputs, out):
            if out.requires_grad:
                held = out.detach()
                out.register_hook(lambda g: g + (2.0 * weight / held.shape[0]) * held)

        self._handle = model.actor.mu.register_forward_hook(forward)

    def _on_training_start(self) -> None:
        self.hold(self.model)

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        if self._handle is not None:
            self._handle.remove()
            self._handle = None
