"""The Parquet export of the tiny recording, shared by the export tests."""

import pytest

from cfdata.cli import app
from tests import cli


@pytest.fixture(scope="module")
def parquet(cf_file, tmp_path_factory):
    """``cfdata export CF_FILE --out DIR`` (the default format), once per module."""
    out = tmp_path_factory.mktemp("export") / "cf"
    assert cli.invoke(app, "export", cf_file, "--out", out).exit_code == 0
    return out
