"""A gymnasium environment over the CausalWorld tasks of :mod:`cfdata.data.tasks`.

It adds what the raw simulator lacks: the 5-tuple step API with the time limit reported as
truncation, float32 observations, fast resets, typed interventions with validation, a seeded
generator of the project's own, and exact factual/counterfactual branching from one start state.
"""

from __future__ import annotations

import copy
import dataclasses
from typing import Any

import gymnasium as gym
import numpy as np

from cfdata.base.errors import InterventionError
from cfdata.data import interventions as ivs
from cfdata.data.interventions import Intervention, InterventionEvent, Scope, Space
from cfdata.data.targets import OBJECT_KIND
from cfdata.data.tasks import task_spec
from cfdata.sim import control
from cfdata.sim.control import Controller, TorqueCheck, TorqueHook, WorldView
from cfdata.sim.ranges import ConfounderRange, range_space
from cfdata.sim.world import FAST_RESET_PERIOD, WorldSpec

__all__ = ["FAST_RESET_PERIOD", "CausalWorldEnv", "present_value", "pybullet_value"]

#: Targets latched without CausalWorld's feasibility check: changes of dynamics (no pose moves)
#: and of the goal, a visual object with no collision (:meth:`CausalWorldEnv._latch_all`).
UNCHECKED = frozenset(
    {
        ivs.Target.BLOCK_MASS,
        ivs.Target.FLOOR_FRICTION,
        ivs.Target.STAGE_FRICTION,
        ivs.Target.GOAL_POSE,
    }
)
#: Scalar targets whose applied value is read back from the simulator and must equal the request.
_READ_BACK = (ivs.Target.BLOCK_MASS, ivs.Target.FLOOR_FRICTION, ivs.Target.STAGE_FRICTION)


class CausalWorldEnv(gym.Env):
    """CausalWorld ``task`` with structured observations and joint-position actions.

    Args:
        task: one of :data:`cfdata.data.tasks.TASK_NAMES`.
        space: intervention space used for validation and sampling (A, B or AB).
        seed: seed of the environment's own generator (``self.rng``).
        fast_reset: skip URDF reloading on reset (bit-identical trajectories).
        ranges: explicit confounder ranges (``Space.RANGE``), beyond spaces A and B.

    Observations are float32 of shape ``(layout.dim,)`` (the task's layout, ``self.layout``);
    actions are float32 in [-1, 1]^9. An intervention on a block or goal names its object where
    the task has several (stacking2's ``tool_block_2``); without one it is the task's first
    (:meth:`resolve`).
    ``reset(options={"interventions": [...]})`` starts from the task's default state with those
    start-scope interventions latched; a plain ``reset()`` restarts the latched start.

    ``torque_hook`` (a :class:`cfdata.sim.control.TorqueHook`, None by default) is asked at every
    simulation sub-step of :meth:`step` for the torque the controller asks of the motors;
    ``torque_check`` (a :class:`cfdata.sim.control.TorqueCheck`) is handed, at every step, the
    torques sent and those of its pending action probed on the same state. ``last_torques`` holds
    the torques (S, 9) the last step sent where either was set.
    """

    metadata = {"render_modes": []}
    #: Latch :data:`UNCHECKED` targets without CausalWorld's feasibility check (False: every
    #: latch through CausalWorld's ``set_starting_state``, the reference path).
    unchecked = True

    def __init__(
        self,
        task: str = "pushing",
        space: Space | str = Space.A,
        seed: int | None = None,
        fast_reset: bool = True,
        ranges: tuple[ConfounderRange, ...] = (),
    ) -> None:
        self.spec_ = task_spec(task)
        self.ranges = {r.target: r for r in ranges}
        self.task_name = task
        self.space = Space(space)
        self._cw = WorldSpec(task).build(self.space, 0 if seed is None else int(seed), fast_reset)
        self._task = self._cw.get_task()
        self.layout = self.spec_.layout
        if self._cw.observation_space.shape != (self.layout.dim,):
            raise RuntimeError(f"unexpected observation shape {self._cw.observation_space.shape}")
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (self.layout.dim,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, self._cw.action_space.shape, np.float32)
        self.max_episode_steps = self._cw._max_episode_length + 1
        self.dt = float(self._cw.dt)
        self.rng = np.random.default_rng(seed)
        self.events: list[InterventionEvent] = []
        self.step_index = 0
        self.torque_hook: TorqueHook | None = None
        self.torque_check: TorqueCheck | None = None
        self.last_torques: np.ndarray | None = None

    # -- gymnasium API ---------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self.events = []
        self.step_index = 0
        options = options or {}
        obs = None
        if "interventions" in options:
            self._cw.reset_default_state()
            if options["interventions"]:
                obs = self._latch_all(list(options["interventions"]))  # resets to the new start
        if obs is None:
            obs = self._cw.reset()
        return obs.astype(np.float32), {}

    def restart(self) -> np.ndarray:
        """Back to the latched start of this episode, keeping its recorded events (after a
        probe of the episode: the world is exactly as at its start)."""
        self.step_index = 0
        return self._cw.reset().astype(np.float32)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        (obs, reward, done, info), self.last_torques = control.step(
            self._cw, np.asarray(action, dtype=np.float64), self.torque_hook, self.torque_check
        )
        self.step_index += 1
        truncated = self.step_index >= self.max_episode_steps
        terminated = bool(done) and not truncated
        out = {"fractional_success": float(info["fractional_success"]), "success": info["success"]}
        return obs.astype(np.float32), float(reward), terminated, truncated, out

    def close(self) -> None:
        self._cw.close()

    # -- interventions ---------------------------------------------------------------------
    def space_dict(self, space: Space | None = None) -> dict:
        sp = Space(space or self.space)
        if sp is Space.RANGE:
            return range_space(self._cw.get_intervention_space_a_b(), self.ranges.values())
        return {
            Space.A: self._cw.get_intervention_space_a,
            Space.B: self._cw.get_intervention_space_b,
            Space.AB: self._cw.get_intervention_space_a_b,
        }[sp]()

    def state_variables(self) -> dict:
        return self._cw.get_current_state_variables()

    def _stage_variables(self) -> dict:
        """The stage's part of :meth:`state_variables` (the arena and the objects: every key
        :func:`cfdata.data.interventions.current_value` reads), without the robot's (about
        0.25 ms a read, mostly pybullet's visual-shape queries for the finger colours)."""
        return self._cw._stage.get_current_variable_values()

    def objects(self, target: ivs.Target) -> tuple[str | None, ...]:
        """The objects ``target`` can name in this task, in the layout's order: (None,) for a
        friction and where the task's one object is the target's default (pushing's
        ``tool_block``), else their names (stacking2's ``tool_block_1``, ``tool_block_2``)."""
        if target not in ivs.OBJECT_TARGETS:
            return (None,)
        if OBJECT_KIND[target] == "goal" and self.spec_.goal_object is not None:
            return (self.spec_.goal_object,)
        names = tuple(b.prefix for b in self.layout.of_kind(OBJECT_KIND[target]))
        if names == (ivs.object_of(target),):
            return (None,)
        if not names:
            raise InterventionError(f"{target}: task {self.task_name} has no such object")
        return names

    def resolve(self, iv: Intervention) -> Intervention:
        """``iv`` with its object named where the task has no object of the default name (and
        the default name left out where it is the task's one object); an object the task does
        not have raises."""
        if iv.target not in ivs.OBJECT_TARGETS:
            return iv
        objects = self.objects(iv.target)
        if iv.obj is None:
            return iv if objects[0] is None else dataclasses.replace(iv, obj=objects[0])
        if objects == (None,) and iv.obj == ivs.object_of(iv.target):
            return dataclasses.replace(iv, obj=None)
        if iv.obj not in objects:
            known = [ivs.object_of(iv.target, o) for o in objects]
            raise InterventionError(
                f"{iv.label}: task {self.task_name} has no {iv.obj}; its objects: {known}"
            )
        return iv

    def sample(
        self,
        target: ivs.Target,
        space: Space | None = None,
        obj: str | None = None,
        **kw: Any,
    ) -> Intervention:
        """Sample an intervention on ``target`` (on object ``obj``, the task's first without
        one) from ``space`` with ``self.rng``; a target with an explicit range is always drawn
        from it."""
        sp = Space.RANGE if target in self.ranges else Space(space or self.space)
        if obj is None:
            obj = self.objects(target)[0]
        return ivs.sample(target, self.space_dict(sp), self.rng, sp=sp, obj=obj, **kw)

    def latch(self, iv: Intervention) -> np.ndarray:
        """Latch a start-scope intervention into the episode start (this resets the episode)."""
        return self._latch_all([iv])

    def _latch_all(self, items: list[Intervention]) -> np.ndarray:
        """Latch ``items`` into the episode start, in as few CausalWorld calls as give the same
        world. Events are kept in the order of ``items``; a refused call raises for its whole
        group.

        Block mass, the frictions and the goal pose (:data:`UNCHECKED`) are latched together
        without CausalWorld's feasibility check (:meth:`_latch_unchecked`); that check (a pybullet
        ``saveState``, one step and a restore: about 7.5 ms a call) cannot refuse them: a
        dynamics change leaves every pose as it was, and the goal is a visual object with no
        collision. Anything that moves or resizes the block goes through CausalWorld's own
        ``set_starting_state``, check included, grouped by
        :func:`cfdata.data.interventions.latch_groups`.
        """
        items = [self.resolve(iv) for iv in items]
        for iv in items:
            if iv.scope is not Scope.START:
                raise InterventionError(f"latch() takes start-scope interventions, got {iv.scope}")
            ivs.check_in_space(iv, self.space_dict(iv.space))
        events: dict[int, InterventionEvent] = {}
        obs = None
        fast = [
            i
            for i, iv in enumerate(items)
            if iv.target in UNCHECKED and self.unchecked and iv.obj not in ivs.TOWERS
        ]
        checked = [i for i in range(len(items)) if i not in fast]
        if fast:
            variables = self._stage_variables()
            before = {i: ivs.current_value(items[i].target, variables, items[i].obj) for i in fast}
            obs = self._latch_unchecked([items[i] for i in fast])
            self._read_back(items, {i: (before[i], True) for i in fast}, events)
            self._refuse_unapplied(items, fast, events)
        for group in ivs.latch_groups([items[i] for i in checked]):
            group = [checked[g] for g in group]
            variables = self._stage_variables()
            before = [ivs.current_value(items[i].target, variables, items[i].obj) for i in group]
            ok = True
            for d in ivs.merged_calls([items[i] for i in group]):
                success, obs = self._cw.set_starting_state(d, check_bounds=False)
                ok = ok and success is not False
                if not ok:
                    break
            self._read_back(items, {i: (b, ok) for i, b in zip(group, before, strict=True)}, events)
            self._refuse_unapplied(items, group, events)
        self.events.extend(events[i] for i in range(len(items)))
        self.step_index = 0
        return np.asarray(obs, dtype=np.float32)

    def _refuse_unapplied(
        self, items: list[Intervention], group: list[int], events: dict[int, InterventionEvent]
    ) -> None:
        """Raise for ``group`` when any of its events was refused or not applied (the events so
        far are kept): never record a value the simulator does not hold."""
        if all(events[i].accepted for i in group):
            return
        self.events.extend(events[i] for i in sorted(events))
        refused = ", ".join(f"{items[i].label}={list(items[i].value)}" for i in group)
        raise InterventionError(f"CausalWorld refused {refused} (infeasible or not applied)")

    def _read_back(
        self,
        items: list[Intervention],
        done: dict[int, tuple],
        events: dict[int, InterventionEvent],
    ) -> None:
        """Events of the latched ``items[i]`` for ``i`` in ``done`` (-> (value before, call
        succeeded)): the value after as the simulator holds it (pybullet's own for the read-back
        targets, which must equal the request)."""
        variables = self._stage_variables()
        for i, (before, ok) in done.items():
            iv = items[i]
            after = ivs.current_value(iv.target, variables, iv.obj)
            if iv.target in _READ_BACK:
                after = self.physical_value(iv.target, iv.obj)  # what pybullet holds
            read_back = iv.target not in _READ_BACK or np.allclose(
                after, iv.value, rtol=0, atol=1e-9
            )
            events[i] = InterventionEvent(iv, before, after, ok and read_back, 0, None)

    def _latch_unchecked(self, items: list[Intervention]) -> np.ndarray:
        """CausalWorld's ``set_starting_state`` for interventions of :data:`UNCHECKED`, without
        its feasibility check: the latched start is restored, each intervention applied through
        the stage (as CausalWorld applies it), the new start saved, and the episode reset.
        CausalWorld's own bookkeeping (its tracker, the stored start) is kept as its call
        keeps it."""
        task = self._task
        task._robot.clear()
        if task.restore_state(task._current_starting_state):
            self._cw._reset_observations_space()
        task._task_solved = False
        for d in sorted(
            (d for iv in items for d in ivs.to_causal_world(iv)),
            key=lambda d: not any(k.endswith("friction") for k in d),  # as latch_groups orders
        ):
            d = dict(task._handle_contradictory_interventions(copy.deepcopy(d)))
            robot, stage, generator = task.divide_intervention_dict(d)
            if robot or generator:
                raise RuntimeError(f"not a stage intervention: {d}")
            self._cw._tracker.do_intervention(task, d)
            task._stage.apply_interventions(stage)
            task._adjust_variable_spaces_after_intervention(d)
        task._current_starting_state = task.save_state()
        task._set_task_state()
        return self._cw.reset()

    def intervene(self, iv: Intervention) -> np.ndarray:
        """Apply a step-scope intervention to the current world; returns the new observation."""
        if iv.scope is not Scope.STEP:
            raise InterventionError(f"intervene() takes step-scope interventions, got {iv.scope}")
        iv = self.resolve(iv)
        ivs.check_in_space(iv, self.space_dict(iv.space))
        before = ivs.current_value(iv.target, self._stage_variables(), iv.obj)
        ok = True
        obs = None
        for d in ivs.to_causal_world(iv):
            success, obs = self._cw.do_intervention(d, check_bounds=False)
            ok = ok and success is not False
            if not ok:
                break
        events: dict[int, InterventionEvent] = {}
        self._read_back([iv], {0: (before, ok)}, events)
        seen = None if obs is None else tuple(np.asarray(obs, np.float32).tolist())
        event = dataclasses.replace(events[0], episode_step=self.step_index, observation=seen)
        self.events.append(event)
        if not event.accepted:
            raise InterventionError(f"CausalWorld refused {iv.label}={list(iv.value)} (infeasible)")
        return np.asarray(obs, dtype=np.float32)

    def physical_value(self, target: ivs.Target, obj: str | None = None) -> tuple[float, ...]:
        """What pybullet itself holds for a read-back target (:func:`pybullet_value`) on object
        ``obj`` (the task's first without one)."""
        obj = self.objects(target)[0] if obj is None else obj
        return pybullet_value(self._cw, target, obj)

    def applied_value(self, target: ivs.Target, obj: str | None = None) -> tuple[float, ...]:
        """The present value of ``target`` (on object ``obj``): from pybullet for the read-back
        targets (and refused where CausalWorld's stored copy differs from it), else from
        CausalWorld."""
        obj = self.objects(target)[0] if obj is None else obj
        stored = ivs.current_value(target, self._stage_variables(), obj)
        if target not in _READ_BACK:
            return stored
        held = self.physical_value(target, obj)
        if not np.allclose(held, stored, rtol=0, atol=1e-9):
            raise InterventionError(
                f"CausalWorld stores {target}{'' if obj is None else ' of ' + obj}={list(stored)} "
                f"but pybullet holds {list(held)}"
            )
        return held

    # -- exact branching -------------------------------------------------------------------
    def snapshot_start(self) -> dict:
        """A copy of the latched episode start (state and all latched interventions)."""
        return copy.deepcopy(self._task._current_starting_state)

    def restore_start(self, snapshot: dict) -> None:
        """Make ``snapshot`` the latched start again; the next ``reset()`` starts from it."""
        self._task._current_starting_state = copy.deepcopy(snapshot)

    # -- the robot and the scene, for what acts on them ----------------------------------------
    def controller(self) -> Controller:
        """CausalWorld's joint controller constants for this world's robot."""
        return Controller.of(self._cw)

    def view(self) -> WorldView:
        """The fingertips' Jacobians and positions and the objects' positions, as they stand."""
        return WorldView(self._cw)

    def observation_bound(self, key: str) -> tuple[np.ndarray, np.ndarray]:
        """CausalWorld's raw (low, high) bounds of observation ``key`` (a robot key such as
        ``end_effector_positions`` or a stage key such as ``tool_block_cartesian_position``)."""
        robot = self._cw._robot._robot_observations
        stage = self._cw._stage._stage_observations
        for part in (robot, stage):
            if key in part._lower_bounds:
                low = np.asarray(part._lower_bounds[key], np.float64)
                return low, np.asarray(part._upper_bounds[key], np.float64)
        raise KeyError(f"no observation {key!r} in task {self.task_name}")

    def observe(self) -> np.ndarray:
        """The structured observation of the world as it stands (D,) float32."""
        return np.asarray(self._task.filter_structured_observations(), np.float32)

    def raise_fingers(self) -> np.ndarray:
        """The fingers moved to CausalWorld's raised pose, at rest; returns the observation."""
        robot = self._cw._robot
        robot.reset_state(joint_positions=robot.get_joint_positions_raised())
        return self.observe()

    def set_object_velocity(self, velocity, name: str = "tool_block") -> float:
        """PRIVILEGED (no actuator: the simulator's state set directly): object ``name``'s linear
        velocity set to ``velocity`` (3,) m/s in every physics client, its angular velocity to
        zero; returns the speed pybullet then holds (clients that disagree raise)."""
        # pybullet: imported where used, not at start-up
        import pybullet

        block = self._cw._stage.get_rigid_objects()[name]
        v = [float(x) for x in velocity]
        held = set()
        for body, client in zip(block._block_ids, block._pybullet_client_ids, strict=True):
            pybullet.resetBaseVelocity(body, v, [0.0, 0.0, 0.0], physicsClientId=client)
            now = pybullet.getBaseVelocity(body, physicsClientId=client)[0]
            held.add(round(float(np.linalg.norm(now)), 9))
        if len(held) != 1:
            raise RuntimeError(f"pybullet's clients hold different speeds of {name}: {held}")
        return held.pop()

    def object_bound(self, name: str, variable: str) -> tuple[np.ndarray, np.ndarray]:
        """CausalWorld's (low, high) bounds of ``variable`` of object ``name`` (for example
        ``linear_velocity``)."""
        obj = self._cw._stage.get_rigid_objects()[name]
        key = f"{name}_{variable}"
        return np.asarray(obj._lower_bounds[key]), np.asarray(obj._upper_bounds[key])

    # -- metadata ----------------------------------------------------------------------------
    def world_params(self) -> dict:
        return self._cw.get_world_params()

    def task_params(self) -> dict:
        return self._task.get_task_params()

    def observation_bounds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Raw (low, high) bounds of every observation value and a mask of normalised values."""
        robot = self._cw._robot._robot_observations
        stage = self._cw._stage._stage_observations
        low = np.concatenate([robot._low, stage._low]).astype(np.float64)
        high = np.concatenate([robot._high, stage._high]).astype(np.float64)
        raw = np.concatenate(
            [robot._observation_is_not_normalized, stage._observation_is_not_normalized]
        ).astype(bool)
        return low, high, ~raw


def pybullet_value(world, target: ivs.Target, obj: str | None = None) -> tuple[float, ...]:
    """What pybullet itself holds for a read-back target (a block's mass, floor or stage
    friction; ``obj`` names the block where the task has several) in the CausalWorld
    environment ``world`` (or a gym wrapper of it, such as the evaluation pipeline's), in every
    physics client it keeps, not CausalWorld's stored copy (its state variables report the
    block mass it stored). Clients that disagree raise."""
    # pybullet: imported where used, not at start-up
    import pybullet
    from causal_world.configs.world_constants import WorldConstants

    if target not in _READ_BACK:
        raise ValueError(f"{target} is not read back from pybullet")
    stage = world.unwrapped._stage
    if target is ivs.Target.BLOCK_MASS:
        block = stage.get_rigid_objects()[ivs.object_of(target, obj)]
        pairs = zip(block._block_ids, block._pybullet_client_ids, strict=True)
        values = {pybullet.getDynamicsInfo(b, -1, physicsClientId=c)[0] for b, c in pairs}
    else:
        floor = target is ivs.Target.FLOOR_FRICTION
        body = WorldConstants.FLOOR_ID if floor else WorldConstants.STAGE_ID
        clients = stage._rigid_objects_client_instances
        values = {pybullet.getDynamicsInfo(body, -1, physicsClientId=c)[1] for c in clients}
    if len(values) != 1:
        raise InterventionError(f"pybullet's clients hold different {target}: {values}")
    return (float(values.pop()),)


def present_value(world, target: ivs.Target, obj: str | None = None) -> tuple[float, ...]:
    """The value of ``target`` (on object ``obj``) the simulation of ``world`` (as
    :func:`pybullet_value`) holds now: pybullet's own for block mass and the frictions,
    CausalWorld's for the rest."""
    if target in _READ_BACK:
        return pybullet_value(world, target, obj)
    variables = world.unwrapped._stage.get_current_variable_values()
    return ivs.current_value(target, variables, obj)
