"""``cfdata export --format minari``: recordings as a Minari dataset (Farama's standard for
offline RL), which ``minari.load_dataset`` opens with its observation and action spaces.

One Minari episode per recorded episode, ids 0.. in file order. ``observations`` (N + 1, 56) as
the agent saw them, ``actions`` (N, 9) in [-1, 1], ``rewards`` (N,), ``terminations`` all false
(CausalWorld episodes end on time only) and ``truncations`` true at the last step. ``infos``,
each (N + 1, 1), one row per observation: ``episode`` (the recorded id), ``triplet`` (-1: none),
``role`` (0 factual, 1 counterfactual, 2 plain), ``fractional_success`` (NaN at the reset
observation) and ``privileged_<confounder>``: the true confounders, for evaluation only. The
triplet links and the intervention events are in the Parquet export (``--format parquet``).

The dataset is written to ``OUT/DATASET_ID`` (under a fresh name beside it until complete); read
it with ``MINARI_DATASETS_PATH=OUT`` and ``minari.load_dataset(DATASET_ID)``.
"""

from __future__ import annotations

import os
import shutil
import warnings
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from cfdata.base.atomic import PARTIAL_TAG, fresh, swap_folder
from cfdata.base.errors import ConfigError
from cfdata.base.lock import output_lock
from cfdata.base.outputs import check_replaceable, mark_written
from cfdata.base.version import version
from cfdata.data.layout import ACTION_HIGH, ACTION_LOW, ACTIONS, LAYOUT, N_JOINTS
from cfdata.data.records import Episode, Role
from cfdata.export.inputs import NORMALISATION, PRIVILEGED, open_all
from cfdata.format.reader import open_recording

NEEDS = ("minari",)
OPTIONS = ("dataset_id",)
ROLES = {Role.FACTUAL: 0, Role.COUNTERFACTUAL: 1, Role.PLAIN: 2}


@contextmanager
def _datasets_path(path: Path):
    """Minari finds its datasets through ``MINARI_DATASETS_PATH``: point it at ``path``."""
    before = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(path)
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = before


def buffer(ep: Episode, episode_id: int, confounders: list[str]):
    """A Minari EpisodeBuffer of one recorded episode."""
    # gymnasium, minari: imported where used, not at start-up
    from minari.data_collector import EpisodeBuffer

    rows = len(ep) + 1
    success = np.concatenate([[np.nan], ep.fractional_success]).astype(np.float64)
    infos = {
        "episode": np.full(rows, ep.episode, np.int64),
        "triplet": np.full(rows, ep.triplet, np.int64),
        "role": np.full(rows, ROLES[ep.role], np.int64),
        "fractional_success": success,
    }
    for c in confounders:
        value = ep.confounders.get(c, (np.nan,))[0]
        infos[PRIVILEGED.replace(".", "_") + c] = np.full(rows, value, np.float64)
    # (rows, 1): Minari 0.5's Arrow storage cannot read back infos of shape (rows,)
    infos = {k: v.reshape(rows, 1) for k, v in infos.items()}
    truncations = np.zeros(len(ep), bool)
    truncations[-1:] = True
    return EpisodeBuffer(
        id=episode_id,
        seed=None,  # item seeds are 63-bit, more than Minari keeps; see infos and the recording
        observations=ep.observations.astype(np.float32),
        actions=ep.actions.astype(np.float32),
        rewards=ep.rewards.astype(np.float64),
        terminations=np.zeros(len(ep), bool),
        truncations=truncations,
        infos=infos,
    )


#: Who made a dataset, in Minari's metadata.
AUTHOR = "cfdata (the causalcf toolkit)"


def permalink() -> str:
    """The code that wrote a dataset: the toolkit's version and the exporting module."""
    return f"causalcf {version()}: cfdata.export.formats.minari"


def _described_env(task: str, observation_space, action_space):
    """A gymnasium environment that only names its spec and spaces: Minari records the spec
    (``causalcf/Pushing-v0``, :mod:`cfdata.sim.gym_envs`) without the exporter building the
    simulator, and ``recover_environment()`` builds it where it is installed."""
    # gymnasium: imported where used, not at start-up
    import gymnasium as gym

    # gymnasium: imported where used, not at start-up
    from cfdata.sim.gym_envs import env_spec

    class Described(gym.Env):
        spec = env_spec(task)

        def __init__(self) -> None:
            self.observation_space = observation_space
            self.action_space = action_space

    return Described()


def spaces(action_dim: int, dim: int = LAYOUT.dim):
    # gymnasium: imported where used, not at start-up
    import gymnasium as gym

    observation = gym.spaces.Box(-np.inf, np.inf, (dim,), np.float32)
    action = gym.spaces.Box(ACTION_LOW, ACTION_HIGH, (action_dim,), np.float32)
    return observation, action


def export_minari(
    files: list[Path],
    out: Path,
    dataset_id: str,
    force: bool = False,
    allow_incomplete: bool = False,
) -> tuple[Path, int]:
    """Write the Minari dataset ``dataset_id`` under ``out``; returns its folder and the number
    of episodes. Written under a fresh ``DATASET_ID.partial-XXXXXXXX`` beside it and swapped
    in when complete (:func:`cfdata.base.atomic.swap_folder`)."""
    out = Path(out)
    target = out / dataset_id
    check_replaceable(target, force)
    recordings, _ = open_all(files, allow_incomplete)
    episodes = [ep for r in recordings for ep in r.episodes()]
    if not episodes:
        raise ConfigError("no complete episode to export")
    confounders = sorted({c for ep in episodes for c in ep.confounders})
    with output_lock(target):  # its folder is made: the fresh folder goes beside the target
        partial = fresh(target, PARTIAL_TAG, folder=True)  # this export's own datasets path
        try:
            _create(partial, dataset_id, recordings, episodes, confounders)
            swap_folder(partial / dataset_id, target)
        finally:
            shutil.rmtree(partial, ignore_errors=True)
    return target, len(episodes)


def _create(partial: Path, dataset_id: str, recordings, episodes, confounders) -> None:
    """The Minari dataset ``dataset_id`` under the datasets path ``partial``, marked as written."""
    # gymnasium, minari: imported where used, not at start-up
    import minari

    first = recordings[0]
    observation_space, action_space = spaces(first.header.action_dim or N_JOINTS, first.layout.dim)
    with _datasets_path(partial), warnings.catch_warnings():
        # no evaluation env of its own: the recording's is the one to evaluate in
        warnings.filterwarnings("ignore", category=UserWarning, module="minari")
        minari.create_dataset_from_buffers(
            dataset_id,
            [buffer(ep, k, confounders) for k, ep in enumerate(episodes)],
            env=_described_env(recordings[0].task, observation_space, action_space),
            algorithm_name=", ".join(sorted({ep.actor for ep in episodes})),
            author={AUTHOR},
            code_permalink=permalink(),
            description=(
                f"CausalWorld {recordings[0].task} ({recordings[0].mode}) recorded by "
                f"cfdata: {ACTIONS}. Observations as the agent saw them; {NORMALISATION}. "
                "infos privileged_* hold the true confounders, for evaluation only."
            ),
            data_format="arrow",
        )
    mark_written(partial / dataset_id, "cfdata export --format minari")


def write(files: list[Path], cfg) -> str:
    """``cfdata export --format minari`` (an :class:`~cfdata.export.config.ExportConfig`): the
    dataset id from ``--dataset-id`` or ``causalcf/TASK/MODE-v0`` of the first recording."""
    dataset_id = cfg.dataset_id
    if not dataset_id:
        first = open_recording(files[0])
        dataset_id = f"causalcf/{first.task}/{first.mode}-v0"
    path, episodes = export_minari(files, cfg.out, dataset_id, cfg.force, cfg.allow_incomplete)
    return (
        f"{path}: {episodes} episodes; load with MINARI_DATASETS_PATH={cfg.out} and "
        f"minari.load_dataset({dataset_id!r})"
    )
