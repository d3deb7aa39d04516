"""`cfdata export --format minari` read back by Minari, the environment recovered from its spec."""

import numpy as np

from cfdata.data.layout import LAYOUT
from cfdata.format.reader import open_recording
from tests.cli import invoke


def test_minari_opens_the_export_with_its_spaces(cf_file, tmp_path, monkeypatch):
    r = invoke(
        "cfdata",
        "export",
        cf_file,
        "--format",
        "minari",
        "--out",
        tmp_path,
        "--dataset-id",
        "cf/t-v0",
    )
    assert r.exit_code == 0, r.output
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    import minari

    dataset = minari.load_dataset("cf/t-v0")
    episodes = list(open_recording(cf_file).episodes())
    assert dataset.total_episodes == len(episodes)
    assert dataset.observation_space.shape == (LAYOUT.dim,)
    assert dataset.action_space.shape == (9,) and dataset.action_space.high.max() == 1.0
    for got, ep in zip(dataset.iterate_episodes(), episodes, strict=True):
        np.testing.assert_array_equal(got.observations, ep.observations)
        np.testing.assert_array_equal(got.actions, ep.actions)
        assert got.truncations[-1] and not got.truncations[:-1].any()
        assert got.infos["episode"][0, 0] == ep.episode
        assert got.infos["privileged_block_mass"][0, 0] == ep.confounders["block_mass"][0]
    assert dataset.spec.env_spec.id == "causalcf/Pushing-v0"
    meta = dataset.storage.metadata
    assert "cfdata" in str(meta["author"]) and "causalcf" in meta["code_permalink"]
    env = dataset.recover_environment()  # the simulator, built from the recorded spec
    obs, _ = env.reset(seed=0)
    assert obs.shape == dataset.observation_space.shape and env.unwrapped.task_name == "pushing"
    env.close()
