"""Nothing lost under faults: repairs never touch their input, a second writer is refused, an
unrecovered recording is never overwritten, --force moves a run aside."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from cfdata.base.errors import ConfigError, OutputError
from cfdata.base.lock import output_lock
from cfdata.format.reader import open_recording
from cfdata.format.recover import recover
from cfdata.recording.config import RecordConfig
from cfdata.recording.recorder import record
from tests import cli
from tests.helpers import TINY


def _partial_copy(src, dst):
    """A crashed recording: the finished file under its .partial name."""
    dst.write_bytes(src.read_bytes())
    return dst


def test_recover_never_writes_its_input(cf_file, tmp_path):
    partial = _partial_copy(cf_file, tmp_path / "x.mcap.partial")
    before = partial.read_bytes()
    rec = recover(partial)
    assert rec.path == tmp_path / "x.mcap" and rec.complete
    assert partial.read_bytes() == before  # the input is untouched
    assert len(list(rec.episodes())) == len(list(open_recording(partial).episodes()))
    assert not list(tmp_path.glob("*.recovering*"))
    (tmp_path / "x.mcap.recovering").write_bytes(b"left by a killed recovery")
    assert recover(partial, force=True).complete
    assert not list(tmp_path.glob("*.recovering*"))


@pytest.mark.slow
@pytest.mark.parametrize("delay", [0.0, 0.3, 0.8])
def test_a_recover_killed_at_any_moment_leaves_its_input_whole(cf_file, tmp_path, delay):
    partial = _partial_copy(cf_file, tmp_path / "x.mcap.partial")
    before = partial.read_bytes()
    proc = subprocess.Popen(
        [sys.executable, "-m", "cfdata", "recover", str(partial)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    time.sleep(delay)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert partial.read_bytes() == before
    assert not (tmp_path / "x.mcap").exists() or open_recording(tmp_path / "x.mcap").complete
    # whatever the killed one left under its working name, the next recovery replaces it
    r = subprocess.run([sys.executable, "-m", "cfdata", "recover", str(partial), "--force"])
    assert r.returncode == 0 and open_recording(tmp_path / "x.mcap").complete
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.mcap", "x.mcap.partial"]


def test_recover_refuses_an_output_that_is_not_an_mcap_file(cf_file, tmp_path):
    partial = _partial_copy(cf_file, tmp_path / "x.mcap.partial")
    r = cli.run_subprocess("cfdata", "recover", partial, "--out", tmp_path / "r.txt")
    assert ".mcap" in cli.one_line_error(r)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.mcap.partial"]


def test_an_unrecovered_partial_is_never_overwritten(cf_file, tmp_path):
    out = tmp_path / "y.mcap"
    partial = _partial_copy(cf_file, tmp_path / "y.mcap.partial")
    before = partial.read_bytes()
    with pytest.raises(OutputError, match="cfdata recover"):
        record(RecordConfig(out=out, **TINY))
    assert partial.read_bytes() == before
    record(RecordConfig(out=out, **TINY), force=True)
    assert open_recording(out).complete


def test_a_second_writer_of_the_same_output_is_refused(tmp_path):
    out = tmp_path / "z.mcap"
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from pathlib import Path; from cfdata.base.lock import output_lock\n"
            f"with output_lock(Path({str(out)!r})):\n    print('held', flush=True); time.sleep(30)",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(OutputError, match=f"pid {holder.pid}"):
            record(RecordConfig(out=out, **TINY))
        assert not out.exists() and not (tmp_path / "z.mcap.partial").exists()
    finally:
        holder.kill()
        holder.wait()
        holder.stdout.close()
    with output_lock(out):  # released when its holder died
        pass
    assert not (tmp_path / "z.mcap.lock").exists()


def test_a_lock_file_is_gone_after_its_block_even_when_the_block_fails(tmp_path):
    out = tmp_path / "o.mcap"
    with pytest.raises(RuntimeError), output_lock(out):
        assert (tmp_path / "o.mcap.lock").is_file()
        raise RuntimeError("refused")
    assert list(tmp_path.iterdir()) == []


def test_a_writer_that_locked_a_removed_lock_file_locks_the_path_afresh(tmp_path):
    """The race removal opens: B opens the file, A unlinks it and lets go, B locks the unlinked
    inode. B must see that and lock the file at the path, which a third writer then contends."""
    import fcntl
    import os

    from cfdata.base.lock import _open_locked, lock_path

    out = tmp_path / "r.mcap"
    path = lock_path(out)
    stale = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    path.unlink()  # as a finishing holder does
    fd = _open_locked(path, out)
    try:
        assert os.fstat(fd).st_ino == os.stat(path).st_ino
        fcntl.flock(stale, fcntl.LOCK_EX | fcntl.LOCK_NB)  # the old inode is free, unused
        with pytest.raises(OutputError, match="another process"), output_lock(out):
            pass
    finally:
        os.close(fd)
        os.close(stale)


def test_two_fits_into_one_folder_are_refused(fit_file, tmp_path):
    from cfmodels.config import preset
    from cfmodels.fitting import fit

    out = tmp_path / "m"
    with output_lock(out), pytest.raises(OutputError, match="another process"):
        fit([fit_file], preset("default", epochs=1, batch_size=4), out)
    assert not out.exists()


def test_sac_force_moves_the_old_run_aside(tmp_path):
    from cftrain.common.config import Variant
    from cftrain.training.sac import train
    from tests.helpers import tiny

    run = tmp_path / "run"
    train(tiny(Variant.INTERVENE, steps=100, checkpoint_every=50), run)
    old = (run / "checkpoints/latest.json").read_text()
    train(tiny(Variant.INTERVENE, steps=50, checkpoint_every=50, seed=3), run, force=True)
    aside = tmp_path / "run.replaced-1"
    assert (aside / "checkpoints/latest.json").read_text() == old
    assert not (run / "checkpoints/step-000000100").exists()
    assert '"seed": 3' in (run / "config.json").read_text()


def _files(folder) -> dict:
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.slow
@pytest.mark.parametrize("moment", ["before-a-checkpoint", "after-a-checkpoint"])
def test_a_sac_run_killed_by_sigkill_keeps_its_checkpoints_and_resumes(tmp_path, moment):
    run = tmp_path / "run"
    cmd = [sys.executable, "-m", "cftrain", "sac", "--out", str(run), "--variant", "intervene"]
    cmd += ["--steps", "120", "--checkpoint-every", "40", "--learning-starts", "20"]
    cmd += ["--batch-size", "8", "--save-replay-buffer", "--buffer-size", "200"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    latest = run / "checkpoints/latest.json"
    deadline = time.monotonic() + 300
    ready = (run / "config.json").exists if moment == "before-a-checkpoint" else latest.exists
    while not ready() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    kept = {}
    if latest.exists():  # every checkpoint it finished stays as it was
        step_dir = run / "checkpoints" / json.loads(latest.read_text())["dir"]
        kept = _files(step_dir)
        assert {p.name for p in kept} >= {"sac.zip", "replay.npz", "iteration.json"}
    r = subprocess.run([*cmd, "--resume"], capture_output=True)
    assert r.returncode == 0, r.stderr.decode()[-2000:]
    assert "120 steps" in r.stdout.decode()
    if kept:
        assert _files(step_dir) == kept
    final = run / "checkpoints/step-000000120"
    assert (final / "sac.zip").is_file() and (final / "replay.npz").is_file()


def test_checkpoints_fall_where_sb3_trains():
    from cftrain.common.config import SACConfig, TrainConfig

    with pytest.raises(ConfigError, match="multiple of --train-freq"):
        TrainConfig(checkpoint_every=45, sac=SACConfig(train_freq=2)).validate()
    TrainConfig(checkpoint_every=46, sac=SACConfig(train_freq=2)).validate()


def _weights_and_buffer(step_dir):
    import numpy as np
    import torch

    from cfdata.sim.sb3file import load_agent

    model = load_agent(step_dir / "sac.zip", device="cpu")
    params = {k: v.clone() for k, v in model.policy.state_dict().items()}
    if model.log_ent_coef is not None:  # a learned entropy coefficient
        params["log_ent_coef"] = model.log_ent_coef.detach().clone()
    with np.load(step_dir / "replay.npz", allow_pickle=False) as f:
        buffer = {k: f[k].copy() for k in f.files}
    return params, buffer, torch


@pytest.mark.slow
@pytest.mark.parametrize(("train_freq", "every"), [(1, 45), (2, 46)])
def test_a_sac_run_killed_by_sigkill_resumes_bit_for_bit_as_if_never_stopped(
    tmp_path, train_freq, every
):
    """Kill -9 after a checkpoint taken mid-episode, resume: the weights, the entropy
    coefficient and the replay buffer at the end equal those of a run never stopped (the
    episode in progress replayed, the pending transition stored and trained on, every random
    state restored)."""
    import numpy as np

    def cmd(run):
        c = [sys.executable, "-m", "cftrain", "sac", "--out", str(run), "--variant", "intervene"]
        c += ["--steps", "130", "--checkpoint-every", str(every), "--learning-starts", "20"]
        c += ["--batch-size", "8", "--save-replay-buffer", "--buffer-size", "200"]
        return c + ["--episode-steps", "30", "--seed", "5", "--train-freq", str(train_freq)]

    whole, cut = tmp_path / "whole", tmp_path / "cut"
    assert subprocess.run(cmd(whole), capture_output=True).returncode == 0
    latest = cut / "checkpoints/latest.json"
    cli.kill_when(cmd(cut), latest.exists)
    assert latest.exists(), "killed before its first checkpoint"
    resumed_from = json.loads(latest.read_text())["step"]
    assert resumed_from % 30 != 0  # mid-episode (episodes of 30 steps)
    r = subprocess.run([*cmd(cut), "--resume"], capture_output=True)
    assert r.returncode == 0, r.stderr.decode()[-2000:]
    a, buf_a, torch = _weights_and_buffer(whole / "checkpoints/step-000000130")
    b, buf_b, _ = _weights_and_buffer(cut / "checkpoints/step-000000130")
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    assert buf_a.keys() == buf_b.keys()
    for k in buf_a:
        np.testing.assert_array_equal(buf_a[k], buf_b[k], err_msg=k)

    def monitor(run):  # return and length of every finished episode
        return [ln.split(",")[:2] for ln in (run / "monitor.csv").read_text().splitlines()[2:]]

    assert monitor(whole) == monitor(cut)  # the same episodes, the same returns and lengths
