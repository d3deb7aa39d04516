"""Conversion between in-memory records and the protobuf messages of :mod:`cfdata.format.schema`.

Both directions live here so that the writer and the reader cannot drift apart.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import fields

import numpy as np
from google.protobuf.message import Message

from cfdata.data.interventions import Intervention, InterventionEvent
from cfdata.data.records import Episode, Role, TripletLink
from cfdata.format import schema


def to_json(obj) -> str:
    """JSON for CausalWorld's dicts (numpy arrays and scalars included), keys sorted."""

    def default(o):
        if isinstance(o, np.ndarray):
            return o.tolist()
        if isinstance(o, np.generic):
            return o.item()
        return str(o)

    return json.dumps(obj, default=default, sort_keys=True)


def event_to_proto(ev: InterventionEvent, episode: int, triplet: int):
    iv = ev.intervention
    return schema.InterventionEventMsg(
        episode=episode,
        triplet=triplet,
        target=iv.target.value,
        value_before=list(ev.value_before),
        value_after=list(ev.value_after),
        scope=iv.scope.value,
        step=ev.episode_step,
        space=iv.space.value,
        accepted=ev.accepted,
        requested=list(iv.value),
        observation=list(ev.observation or ()),
        object=iv.obj or "",
    )


def event_from_proto(m) -> InterventionEvent:
    iv = Intervention(
        m.target,
        tuple(m.requested),
        scope=m.scope,
        step=m.step,
        space=m.space,
        obj=m.object or None,
    )
    seen = tuple(m.observation) if len(m.observation) else None
    return InterventionEvent(
        iv, tuple(m.value_before), tuple(m.value_after), m.accepted, m.step, seen
    )


def info_to_proto(ep: Episode):
    return schema.EpisodeInfoMsg(
        episode=ep.episode,
        role=ep.role.value,
        triplet=ep.triplet,
        seed=ep.seed,
        task=ep.task,
        actor=ep.actor,
        steps=len(ep),
        confounders=schema.named_values(ep.confounders),
        world_params_json=to_json(ep.world_params),
        task_params_json=to_json(ep.task_params),
        initial_state_json=to_json(ep.initial_state),
    )


#: TripletLink fields that map one to one onto the Triplet message.
_LINK_SCALARS = tuple(f.name for f in fields(TripletLink) if f.name != "confounders")


def link_to_proto(t: TripletLink):
    scalars = {name: getattr(t, name) for name in _LINK_SCALARS}
    return schema.TripletLinkMsg(**scalars, confounders=schema.named_values(t.confounders))


def link_from_proto(m) -> TripletLink:
    scalars = {name: getattr(m, name) for name in _LINK_SCALARS}
    return TripletLink(**scalars, confounders=schema.from_named_values(m.confounders))


def episode_to_block(ep: Episode, links: list[TripletLink], info=None) -> bytes:
    """The EpisodeBlock bytes of ``ep``; ``info`` reuses an already built EpisodeInfo."""
    block = schema.EpisodeBlockMsg(
        info=info if info is not None else info_to_proto(ep),
        observation_dim=ep.observations.shape[1],
        action_dim=ep.actions.shape[1],
        interventions=[event_to_proto(e, ep.episode, ep.triplet) for e in ep.interventions],
        triplets=[link_to_proto(t) for t in links],
    )
    block.observations.extend(ep.observations.ravel().tolist())
    block.actions.extend(ep.actions.ravel().tolist())
    block.rewards.extend(ep.rewards.tolist())
    block.fractional_success.extend(ep.fractional_success.tolist())
    block.times.extend(ep.times.tolist())
    return block.SerializeToString()


def _check_count(name: str, held: int, claimed: int) -> None:
    """The counts a block claims (steps x width) against the values it holds."""
    if held != claimed:
        raise ValueError(f"{name}: {held} values where the block's counts give {claimed}")


def episode_from_block(data: bytes) -> tuple[Episode, list[TripletLink]]:
    block = schema.EpisodeBlockMsg.FromString(data)
    info = block.info
    n = info.steps
    d = block.observation_dim
    a = block.action_dim
    _check_count("observations", len(block.observations), (n + 1) * d)
    _check_count("actions", len(block.actions), n * a)
    for name, claimed in (("rewards", n), ("fractional_success", n), ("times", n + 1)):
        _check_count(name, len(getattr(block, name)), claimed)
    obs = np.array(block.observations, dtype=np.float32).reshape(n + 1, d)
    actions = np.array(block.actions, dtype=np.float32).reshape(n, a)
    ep = Episode(
        episode=info.episode,
        role=Role(info.role),
        seed=info.seed,
        task=info.task,
        actor=info.actor,
        observations=obs,
        actions=actions,
        rewards=np.array(block.rewards, dtype=np.float64),
        fractional_success=np.array(block.fractional_success, dtype=np.float64),
        times=np.array(block.times, dtype=np.float64),
        triplet=info.triplet,
        confounders=schema.from_named_values(info.confounders),
        world_params=json.loads(info.world_params_json or "{}"),
        task_params=json.loads(info.task_params_json or "{}"),
        initial_state=json.loads(info.initial_state_json or "{}"),
        interventions=tuple(event_from_proto(m) for m in block.interventions),
    )
    return ep, [link_from_proto(t) for t in block.triplets]


def serialise_rows(
    make: Callable[[], Message],
    setter: Callable[[Message], Callable[[Sequence], None]],
    columns: Sequence[np.ndarray],
) -> list[bytes]:
    """Messages of one type that differ only in their numbers: one message from ``make()``,
    filled by ``setter(msg)(row)`` for each row of ``columns`` (one (N,) array per number, the
    setter setting every number) and serialised by protobuf each time -> the N messages' bytes.

    Example:
        >>> import numpy as np
        >>> from cfdata.format.codec import serialise_rows
        >>> from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
        >>> def setter(msg):
        ...     def set_row(row):
        ...         msg.x, msg.y, msg.z = row
        ...     return set_row
        ...
        >>> rows = serialise_rows(Vector3, setter, [np.array([1.0, 0.0])] * 3)
        >>> [Vector3.FromString(b).x for b in rows]
        [1.0, 0.0]
    """
    msg = make()
    set_row = setter(msg)
    out = []
    for row in zip(*(np.asarray(c).tolist() for c in columns), strict=True):
        set_row(row)
        out.append(msg.SerializeToString())
    return out
