import json
from dataclasses import replace

import numpy as np
import pytest
from stable_baselines3 import SAC

from cfdata.base.errors import ConfigError
from cftrain.common.config import Variant
from cftrain.common.runfolder import RunFolder
from cftrain.training.curve import read_monitor
from cftrain.training.sac import train
from tests.helpers import tiny, tiny_sac

TINY_SAC = tiny_sac()


@pytest.mark.parametrize("variant", [Variant.NO_INTERVENE, Variant.INTERVENE])
def test_plain_variants_train_and_checkpoint(variant, tmp_path):
    result = train(tiny(variant), tmp_path / "run")
    assert result.steps == 150
    latest = json.loads((tmp_path / "run/checkpoints/latest.json").read_text())
    assert latest["step"] == 150
    assert not (tmp_path / "run/checkpoints/step-000000150/rep.npy").exists()
    model = SAC.load(tmp_path / "run/checkpoints/step-000000150/sac.zip")
    assert model.observation_space.shape == (56,)
    assert (tmp_path / "run/curve.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("mode", ["constant", "probe-privileged"])
def test_cf_intervene_reads_the_representation(mode, cf_model, tmp_path):
    train(tiny(Variant.CF_INTERVENE, cf_model, rep_mode=mode), tmp_path / "run")
    folder = tmp_path / "run/checkpoints/step-000000150"
    rep = np.load(folder / "rep.npy")
    model = SAC.load(folder / "sac.zip")
    assert model.observation_space.shape == (56 + len(rep),)
    buffer_obs = model.replay_buffer.observations if model.replay_buffer else None
    assert buffer_obs is None or buffer_obs.shape[-1] == 56 + len(rep)
    if mode == "constant":
        assert np.array_equal(rep, np.load(cf_model / "causal_rep.npy"))


def test_transfer_takes_a_model_of_another_task(picking_cf_model, cf_model, tmp_path):
    result = train(tiny(Variant.TRANSFER, picking_cf_model), tmp_path / "run")
    assert result.steps == 150
    with pytest.raises(ConfigError, match="another task"):
        train(tiny(Variant.TRANSFER, cf_model), tmp_path / "bad")
    with pytest.raises(ConfigError, match="use --variant transfer"):
        train(tiny(Variant.CF_INTERVENE, picking_cf_model), tmp_path / "bad")
    assert not (tmp_path / "bad").exists()


@pytest.mark.slow
def test_causalcf_iter_records_refits_and_updates_the_representation(cf_model, tmp_path):
    cfg = tiny(
        Variant.CAUSALCF_ITER,
        cf_model,
        iter_start=100,
        iter_every=100,
        iter_triplets=3,
        iter_epochs=1,
    )
    result = train(cfg, tmp_path / "run")
    assert result.iterations == 1
    assert (tmp_path / "run/iterations/iter-001.mcap").is_file()
    (refit,) = json.loads((tmp_path / "run/iterations/history.json").read_text())
    assert refit["step"] == 100 and refit["copy_c_mse_moving"] > 0
    folder = tmp_path / "run/checkpoints/step-000000150"
    assert (folder / "cf/model.pt").is_file()
    assert np.array_equal(np.load(folder / "rep.npy"), np.load(folder / "cf/causal_rep.npy"))
    assert not np.array_equal(np.load(folder / "rep.npy"), np.load(cf_model / "causal_rep.npy"))


@pytest.mark.slow
def test_resume_continues_from_the_last_checkpoint(tmp_path):
    train(tiny(Variant.INTERVENE, steps=100), tmp_path / "run")
    with pytest.raises(ConfigError, match="--resume"):
        train(tiny(Variant.INTERVENE, steps=100), tmp_path / "run")
    with pytest.raises(ConfigError, match="different run"):
        train(tiny(Variant.INTERVENE, steps=200, seed=5), tmp_path / "run", resume=True)
    result = train(tiny(Variant.INTERVENE, steps=200), tmp_path / "run", resume=True)
    assert result.steps == 200
    model = SAC.load(tmp_path / "run/checkpoints/step-000000200/sac.zip")
    assert model.num_timesteps == 200


def test_variants_check_their_cf_model(cf_model):
    with pytest.raises(ConfigError, match="needs --cf-model"):
        tiny(Variant.CF_INTERVENE).validate()
    with pytest.raises(ConfigError, match="takes no --cf-model"):
        tiny(Variant.INTERVENE, cf_model).validate()


def test_monitor_has_one_row_per_episode_with_fractional_success(tmp_path):
    cfg = tiny(Variant.INTERVENE, steps=900, checkpoint_every=450)
    cfg = replace(cfg, sac=replace(TINY_SAC, learning_starts=880))
    train(cfg, tmp_path / "run")
    steps, success = read_monitor(tmp_path / "run/monitor.csv")
    assert steps.tolist() == [834]
    assert 0.0 <= success[0] <= 1.0


def test_a_resumed_run_drops_episodes_logged_after_its_checkpoint(tmp_path):
    run = RunFolder(tmp_path)
    run.monitor.write_text('#{"t_start": 0}\nr,l,t,fractional_success\n1,834,1,0.5\n2,834,2,0.6\n')
    run.truncate_monitor(1000)
    steps, success = read_monitor(run.monitor)
    assert steps.tolist() == [834] and success.tolist() == [0.5]


def test_a_run_folders_config_and_monitor_are_written_whole_or_not_at_all(tmp_path, monkeypatch):
    """A process killed while writing them leaves the old file or none, never half of one."""
    from cfdata.base import atomic

    run = RunFolder(tmp_path / "run")
    run.root.mkdir()
    monitor = '#{"t_start": 0}\nr,l,t,fractional_success\n1,834,1,0.5\n2,834,2,0.6\n'
    run.monitor.write_text(monitor)

    def dies(src, dst):  # the moment of the rename
        raise OSError("killed")

    monkeypatch.setattr(atomic.os, "replace", dies)
    with pytest.raises(OSError, match="killed"):
        run.prepare({"seed": 0}, resume=False, force=False)
    with pytest.raises(OSError, match="killed"):
        run.truncate_monitor(1000)
    assert not run.config.exists() and run.monitor.read_text() == monitor
    assert sorted(p.name for p in run.root.iterdir()) == ["monitor.csv"]  # no temporary left


def test_tensorboard_holds_sb3s_scalars_and_a_resume_appends_to_them(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    cfg = tiny(Variant.NO_INTERVENE, steps=100, episode_steps=20, tensorboard=True)
    train(cfg, tmp_path / "run")
    train(replace(cfg, steps=200), tmp_path / "run", resume=True)
    assert [p.name for p in (tmp_path / "run/tensorboard").iterdir()] == ["SAC_1"]
    acc = EventAccumulator(str(tmp_path / "run/tensorboard/SAC_1")).Reload()
    steps = [e.step for e in acc.Scalars("rollout/ep_rew_mean")]
    assert steps == sorted(steps) and steps[0] <= 100 < steps[-1] <= 200
    assert "train/actor_loss" in acc.Tags()["scalars"]


def test_training_leaves_nothing_in_the_temp_folder(tmp_path, monkeypatch):
    """SB3's default logger makes an empty SB3-<time> folder in the temp folder per run."""
    import tempfile

    temp = tmp_path / "temp"
    temp.mkdir()
    monkeypatch.setenv("TMPDIR", str(temp))
    monkeypatch.setattr(tempfile, "tempdir", None)  # re-read TMPDIR
    train(tiny(Variant.INTERVENE, steps=60, checkpoint_every=60), tmp_path / "run")
    assert not list(temp.glob("SB3-*"))
