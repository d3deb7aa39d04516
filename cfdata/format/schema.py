"""The MCAP format of cfdata recordings: topics, schema version and protobuf messages.

Writer and reader share this one module. The Python names of the protobuf classes end in ``Msg``
(``TripletLinkMsg`` is the message of :class:`cfdata.data.records.TripletLink`), so that
they never collide with the records they carry. Messages are protobuf, defined here in code (one
``cfdata.proto`` file descriptor; the commented source ships as ``cfdata/format/cfdata.proto``) and
embedded in every file as a FileDescriptorSet, so any MCAP
tool decodes them without this package. Poses and joints also go on the Foxglove well-known
schemas so a file opens as a 3D scene.

Layout of a file:
    metadata ``cfdata.recording``     schema version, task, mode, versions, layout, spaces, config
    topic ``/cfdata/episode``         EpisodeInfo, one per episode
    topic ``/cfdata/step``            Step, one per observation (step 0 is the reset observation)
    topic ``/cfdata/intervention``    InterventionEvent, every attempted intervention
    topic ``/cfdata/triplet``         TripletLink, links a factual and a counterfactual episode
    topic ``/robot_description``      std_msgs/msg/String (CDR): the scene URDF, once
    topic ``/tf``                     foxglove.FrameTransforms: block, goal, every joint
    topic ``/joint_states``           foxglove.JointStates: the 9 joints, by URDF name
    topic ``/scene``                  foxglove.SceneUpdate: block and goal cubes
    attachment ``episode-NNNNNNNN``   EpisodeBlock: the whole episode as packed arrays, written last
                                      (one record per episode: the fast path of the reader)
    metadata ``cfdata.summary``       counts, written when the file is finished
"""

from __future__ import annotations

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

from cfdata.base import atomic

#: 2: messages renamed InterventionEvent and TripletLink; a triplet names its do-intervention
#: (``intervention_event``) instead of leaving the reader to guess it.
SCHEMA_VERSION = 2
PROFILE = "cfdata"
RECORDING_METADATA = "cfdata.recording"
SUMMARY_METADATA = "cfdata.summary"

TOPIC_EPISODE = "/cfdata/episode"
TOPIC_STEP = "/cfdata/step"
TOPIC_INTERVENTION = "/cfdata/intervention"
TOPIC_TRIPLET = "/cfdata/triplet"
TOPIC_TF = "/tf"
TOPIC_JOINTS = "/joint_states"
TOPIC_SCENE = "/scene"
TOPIC_ROBOT_DESCRIPTION = "/robot_description"

EPISODE_ATTACHMENT_PREFIX = "episode-"
EPISODE_BLOCK_MEDIA_TYPE = "application/x-protobuf; proto=cfdata.EpisodeBlock"

PARTIAL_SUFFIX = atomic.PARTIAL_SUFFIX  # a recording still being written

_F = descriptor_pb2.FieldDescriptorProto
_TYPES = {
    "double": _F.TYPE_DOUBLE,
    "float": _F.TYPE_FLOAT,
    "uint32": _F.TYPE_UINT32,
    "int32": _F.TYPE_INT32,
    "uint64": _F.TYPE_UINT64,
    "int64": _F.TYPE_INT64,
    "bool": _F.TYPE_BOOL,
    "string": _F.TYPE_STRING,
}

# name -> [(field, type, repeated)]; a type not in _TYPES is a message of this file.
_MESSAGES: dict[str, list[tuple[str, str, bool]]] = {
    "NamedValue": [("name", "string", False), ("value", "double", True)],
    "EpisodeInfo": [
        ("episode", "uint32", False),
        ("role", "string", False),  # factual | counterfactual | plain
        ("triplet", "int64", False),  # -1 when not part of a triplet
        ("seed", "uint64", False),
        ("task", "string", False),
        ("actor", "string", False),
        ("steps", "uint32", False),  # number of actions; observations = steps + 1
        ("confounders", "NamedValue", True),
        ("world_params_json", "string", False),
        ("task_params_json", "string", False),
        ("initial_state_json", "string", False),
    ],
    "Step": [
        ("episode", "uint32", False),
        ("index", "uint32", False),
        ("time", "double", False),  # seconds since the episode start
        ("observation", "float", True),
        ("action", "float", True),  # the action that led here (empty at index 0)
        ("reward", "double", False),
        ("fractional_success", "double", False),
    ],
    "InterventionEvent": [
        ("episode", "uint32", False),
        ("triplet", "int64", False),
        ("target", "string", False),
        ("value_before", "double", True),
        ("value_after", "double", True),
        ("scope", "string", False),  # start | step
        ("step", "uint32", False),
        ("space", "string", False),  # A | B | AB
        ("accepted", "bool", False),
        ("requested", "double", True),
        ("observation", "float", True),  # step scope: the observation it produced
        ("object", "string", False),  # the object of a block or goal target; empty: the default
    ],
    "TripletLink": [
        ("index", "uint32", False),
        ("seed", "uint64", False),
        ("factual_episode", "uint32", False),
        ("ab_start", "uint32", False),  # AB = factual observations [ab_start, ab_start + T)
        ("ab_length", "uint32", False),
        ("counterfactual_episode", "uint32", False),
        ("c_index", "uint32", False),  # C = counterfactual observation c_index, D follows it
        ("d_length", "uint32", False),
        ("intervention_target", "string", False),
        ("confounders", "NamedValue", True),
        # the do-intervention: its position in the counterfactual episode's interventions
        ("intervention_event", "int32", False),
    ],
    "EpisodeBlock": [
        ("info", "EpisodeInfo", False),
        ("observation_dim", "uint32", False),
        ("action_dim", "uint32", False),
        ("observations", "float", True),  # (steps + 1) * observation_dim, row-major
        ("actions", "float", True),  # steps * action_dim
        ("rewards", "double", True),  # steps
        ("fractional_success", "double", True),  # steps
        ("times", "double", True),  # steps + 1
        ("interventions", "InterventionEvent", True),
        ("triplets", "TripletLink", True),  # triplets completed by this episode
    ],
}


def _file_descriptor() -> descriptor_pb2.FileDescriptorProto:
    fd = descriptor_pb2.FileDescriptorProto(name="cfdata.proto", package="cfdata", syntax="proto3")
    for name, fields in _MESSAGES.items():
        msg = fd.message_type.add(name=name)
        for number, (fname, ftype, repeated) in enumerate(fields, start=1):
            f = msg.field.add(name=fname, number=number)
            f.label = _F.LABEL_REPEATED if repeated else _F.LABEL_OPTIONAL
            if ftype in _TYPES:
                f.type = _TYPES[ftype]
            else:
                f.type = _F.TYPE_MESSAGE
                f.type_name = f".cfdata.{ftype}"
    return fd


_POOL = descriptor_pool.DescriptorPool()
_FILE = _POOL.Add(_file_descriptor())


def _cls(name: str) -> type:
    return message_factory.GetMessageClass(_POOL.FindMessageTypeByName(f"cfdata.{name}"))


NamedValueMsg = _cls("NamedValue")
EpisodeInfoMsg = _cls("EpisodeInfo")
StepMsg = _cls("Step")
InterventionEventMsg = _cls("InterventionEvent")
TripletLinkMsg = _cls("TripletLink")
EpisodeBlockMsg = _cls("EpisodeBlock")

#: topic -> message class of our own file (Foxglove topics are registered by the writer).
TOPIC_MESSAGES = {
    TOPIC_EPISODE: EpisodeInfoMsg,
    TOPIC_STEP: StepMsg,
    TOPIC_INTERVENTION: InterventionEventMsg,
    TOPIC_TRIPLET: TripletLinkMsg,
}


def named_values(d: dict[str, tuple[float, ...] | float]) -> list:
    return [
        NamedValueMsg(name=k, value=list(v) if isinstance(v, tuple | list) else [v])
        for k, v in d.items()
    ]


def from_named_values(items) -> dict[str, tuple[float, ...]]:
    return {nv.name: tuple(nv.value) for nv in items}


def proto_text() -> str:
    """The messages of :data:`_FILE` as ``.proto`` source without comments (what
    ``cfdata/format/cfdata.proto`` says, comments aside)."""
    names = {v: k for k, v in _TYPES.items()}
    lines = ['syntax = "proto3";', "package cfdata;"]
    for msg in _file_descriptor().message_type:
        lines.append(f"message {msg.name} {{")
        for f in msg.field:
            kind = (
                f.type_name.removeprefix(".cfdata.") if f.type == _F.TYPE_MESSAGE else names[f.type]
            )
            repeated = "repeated " if f.label == _F.LABEL_REPEATED else ""
            lines.append(f"  {repeated}{kind} {f.name} = {f.number};")
        lines.append("}")
    return "\n".join(lines)
