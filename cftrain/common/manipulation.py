"""The manipulation check: does an adjustment of the actor change what the motors receive?

CausalWorld's joint controller holds a step's joint target for its 3 sub-steps and recomputes
the torque from the moving state at each (:mod:`cfdata.sim.control`): once ``|target - q|``
passes ``cap / kp`` (0.036 rad) the torque is at its cap whatever the target, so an adjustment
that moves a far target still farther changes nothing the motors feel, and an adjustment that
acts on one sub-step's torque may be undone on the next.

The check is exact over every sub-step: :class:`TorqueWatch` runs a policy and, at every step,
the step's torques (S, 9) as pybullet receives them are compared with those another policy (the
unadjusted actor) would have sent *from the same state*, the world saved, that policy's action
and hook run, the world restored (:func:`cfdata.sim.control.probe_torques`). Either policy may
drive: ``on="own"`` checks on the adjusted policy's own states, ``on="reference"`` on the
actor's. A joint-sub-step is **changed** when the two torques differ by more than
:data:`TOLERANCE` of the cap; an episode's **changed fraction** is the share of its
joint-sub-steps that are changed and its **torque change** the mean ``|dtau| / cap``, both over
the steps where the adjustment acts (a strike's first steps; every step for the others). A knob
or an agent is reported by the median over episodes, and one whose changed fraction is below
:data:`INERT` is **inert**: it has no authority over the motors, so a null result for it says
nothing about the value of what it could have used. The torque change tells a 1%-of-cap change
everywhere (changed fraction about 1, torque change 0.01) from full authority.

The check's floor, the same action probed beside itself: no difference on pushing, and on picking
0.08% of joint-sub-steps changed and a torque change of 3e-5, all on the later sub-steps of a
step (pybullet's restore of the contact solver's warm start; the first sub-step is exact).

A checked episode is not the unchecked one bit for bit (that restore, again), so scores never
come from a checked pass: every evaluation scores its episodes unchecked and runs the check on
the first :data:`CHECK_EPISODES` of them in a pass of its own, so that an adjustment at its
neutral value scores exactly as the actor on the same episodes. A probe (a pybullet
``saveState``, the step's sub-steps, the restore) costs about four plain steps
(``python benchmarks/substep_check.py --probe-cost``: 4.0, 2.8-7.8 over 5 rounds).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cfdata.sim.control import TorqueHook, controller
from cfdata.sim.policy import Policy, hook_of

#: A joint-sub-step is changed when the torques differ by more than this share of the cap.
TOLERANCE = 0.01
#: A knob or agent whose median changed fraction is below this is inert.
INERT = 0.25
#: Who drives the episode a watch checks: the adjusted policy, or the reference actor.
ON = ("own", "reference")
#: Episodes of each protocol or cell the check's own pass runs (the first ones of its seeds).
CHECK_EPISODES = 3


def reference_of(policy) -> Policy | None:
    """The unadjusted actor a policy adjusts: a knob's ``base``, a residual agent's base actor
    (``reference``), or None."""
    ref = getattr(policy, "reference", None)
    return ref if ref is not None else getattr(policy, "base", None)


@dataclass
class TorqueWatch:
    """A policy that acts as ``policy`` (``on="own"``) or as ``reference`` (``on="reference"``)
    and records, at every step where ``policy`` acts (its ``acting`` after the step, True when it
    has none), ``|dtau| / cap`` (S, 9) between the torques the two send from the same state
    (:mod:`cftrain.common.manipulation`). It is its own check (:class:`cfdata.sim.control.
    TorqueCheck`): the world it steps in probes the other policy's action and hook. ``begin``
    starts a new episode's record (and is passed on); :meth:`split` starts one without."""

    policy: Policy
    reference: Policy
    on: str = "own"
    cap: float = field(default_factory=lambda: controller().cap)
    records: list[list[np.ndarray]] = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.on not in ON:
            raise ValueError(f"a watch checks on {' or '.join(ON)} states, not {self.on!r}")
        self.name = getattr(self.policy, "name", "watched")
        self._drive: tuple[np.ndarray, TorqueHook | None] | None = None
        self._other: tuple[np.ndarray, TorqueHook | None] | None = None

    @property
    def check(self) -> TorqueWatch:
        return self

    @property
    def hook(self) -> TorqueHook | None:
        """The hook of the policy that drives this step."""
        return None if self._drive is None else self._drive[1]

    def split(self) -> None:
        """A new episode's record, nothing passed on."""
        if not self.records or self.records[-1]:
            self.records.append([])

    def begin(self, obs: np.ndarray, info: dict) -> None:
        self.records.append([])
        if hasattr(self.policy, "begin"):
            self.policy.begin(obs, info)
        if hasattr(self.reference, "begin"):
            self.reference.begin(obs, info)

    @property
    def episodes(self):
        """A privileged probe agent's episode encoder, passed on (``run_episode`` asks)."""
        return getattr(self.policy, "episodes", None)

    def start_episode(self, first_obs: np.ndarray, step, restart) -> np.ndarray:
        """An episode starts where the rollout tells the policy so: a probe agent's
        ``start_episode`` (it probes the episode and restarts it) is passed on, with a new
        record unless :meth:`begin` just made one; a policy without one is begun
        (:meth:`begin`), so that a knob's step count starts again."""
        inner = getattr(self.policy, "start_episode", None)
        if inner is None:
            if not self.records or self.records[-1]:
                self.begin(first_obs, {})
            return first_obs
        self.split()
        return inner(first_obs, step, restart)

    def act(self, obs: np.ndarray) -> np.ndarray:
        if not self.records:
            self.records.append([])
        own = (self.policy.act(obs), hook_of(self.policy))
        ref = (self.reference.act(obs), hook_of(self.reference))
        self._drive, self._other = (own, ref) if self.on == "own" else (ref, own)
        return self._drive[0]

    def pending(self) -> tuple[np.ndarray, TorqueHook | None] | None:
        return self._other

    def record(self, sent: np.ndarray, probed: np.ndarray) -> None:
        if getattr(self.policy, "acting", True):
            self.records[-1].append(np.abs(np.asarray(sent) - np.asarray(probed)) / self.cap)

    def fractions(self) -> list[float]:
        """The changed fraction of every episode watched so far (over the steps where the
        policy acts)."""
        return [float(np.mean(np.array(e) > TOLERANCE)) if e else 0.0 for e in self.records]

    def magnitudes(self) -> list[float]:
        """The torque change (mean ``|dtau| / cap``) of every episode watched so far."""
        return [float(np.mean(e)) if e else 0.0 for e in self.records]

    def summary(self) -> dict:
        """:func:`check` of the episodes watched so far."""
        return check(self.fractions(), self.magnitudes())


#: What :func:`check` gives a table of scores, beside the per-episode figures.
CHECK_KEYS = ("changed_fraction", "torque_change", "inert")


def check(fractions: list[float], magnitudes: list[float] | None = None) -> dict:
    """``changed_fraction`` and ``torque_change`` (medians over episodes), the per-episode
    figures and ``inert``."""
    median = float(np.median(fractions)) if len(fractions) else None
    out = {
        "changed_fraction": median,
        "changed_per_episode": [round(f, 4) for f in fractions],
        "inert": median is not None and median < INERT,
    }
    if magnitudes is not None:
        out["torque_change"] = float(np.median(magnitudes)) if len(magnitudes) else None
        out["torque_change_per_episode"] = [round(m, 5) for m in magnitudes]
    return out
