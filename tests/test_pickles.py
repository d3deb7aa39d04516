"""Agents load without unpickling: a crafted pickle in a run folder never runs."""

import base64
import json
import pickle
import zipfile

import pytest
from typer.testing import CliRunner

from cfdata.sim.sb3file import UnsafeAgentError, load_agent
from cftrain.cli import app
from cftrain.common.config import Variant
from cftrain.training.sac import train
from tests.helpers import tiny


class _Payload:
    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))  # creates the marker file when unpickled


def _craft(zip_path, marker, key="_last_obs"):
    """Put a payload into an entry of an SB3 zip's JSON data (an existing or a new key)."""
    with zipfile.ZipFile(zip_path) as z:
        files = {n: z.read(n) for n in z.namelist()}
    data = json.loads(files["data"])
    blob = base64.b64encode(pickle.dumps(_Payload(marker))).decode()
    data[key] = {":type:": "<class 'object'>", ":serialized:": blob}
    files["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(zip_path, "w") as z:
        for name, content in files.items():
            z.writestr(name, content)


@pytest.fixture
def run(tmp_path):
    folder = tmp_path / "run"
    train(tiny(Variant.INTERVENE, steps=100, checkpoint_every=50), folder)
    return folder


def test_a_payload_in_a_rebuilt_entry_is_never_unpickled(run, tmp_path):
    marker = tmp_path / "ran"
    zip_path = run / "checkpoints/step-000000100/sac.zip"
    _craft(zip_path, marker)
    model = load_agent(zip_path, device="cpu")
    assert model.num_timesteps == 100 and not marker.exists()
    r = CliRunner().invoke(app, ["eval", str(run), "--protocols", "P0", "--episodes", "1"])
    assert r.exit_code == 0, r.output
    assert not marker.exists()


def test_an_entry_that_could_only_be_unpickled_is_refused_in_one_line(run, tmp_path):
    from tests.cli import one_line_error

    marker = tmp_path / "ran"
    _craft(run / "checkpoints/step-000000100/sac.zip", marker, key="evil")
    with pytest.raises(UnsafeAgentError, match="--trust-pickle"):
        load_agent(run / "checkpoints/step-000000100/sac.zip")
    line = one_line_error(CliRunner().invoke(app, ["eval", str(run), "--episodes", "1"]))
    assert "trust-pickle" in line and not marker.exists()
    args = ["sac", "--out", str(run), "--steps", "150", "--checkpoint-every", "50", "--resume"]
    args += ["--learning-starts", "50", "--batch-size", "16", "--buffer-size", "2000"]
    line = one_line_error(CliRunner().invoke(app, args))
    assert "trust-pickle" in line and not marker.exists()


def test_resume_never_loads_a_replay_pickle(run, tmp_path):
    marker = tmp_path / "ran"
    (run / "checkpoints/step-000000100/replay.pkl").write_bytes(pickle.dumps(_Payload(marker)))
    train(tiny(Variant.INTERVENE, steps=150, checkpoint_every=50), run, resume=True)
    assert not marker.exists()


def test_the_replay_buffer_round_trips_as_plain_arrays(tmp_path):
    import numpy as np

    folder = tmp_path / "run"
    train(tiny(Variant.INTERVENE, steps=100, checkpoint_every=50, save_replay_buffer=True), folder)
    saved = folder / "checkpoints/step-000000100/replay.npz"
    with np.load(saved, allow_pickle=False) as f:
        first = int(f["pos"])
        assert first >= 99 and f["observations"].shape[-1] == 56
    train(
        tiny(Variant.INTERVENE, steps=150, checkpoint_every=50, save_replay_buffer=True),
        folder,
        resume=True,
    )
    with np.load(folder / "checkpoints/step-000000150/replay.npz") as f:
        # continued from the restored buffer: step 100's transition (kept beside the checkpoint:
        # SB3 stores a step's transition after the callbacks) and 49 more; step 150's is again
        # beside its checkpoint
        assert int(f["pos"]) == first + 1 + 49
    with np.load(folder / "checkpoints/step-000000150/resume.npz", allow_pickle=False) as f:
        assert f["new_obs"].shape == (1, 56) and f["buffer_action"].shape == (1, 9)
