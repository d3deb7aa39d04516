"""The export formats' registry: a format is one module, its tests and its page, and the CLI
offers exactly the formats there are."""

from pathlib import Path

import pytest

from cfdata.cli import app
from cfdata.export import formats
from tests import cli
from tests.cli import one_line_error

ROOT = Path(__file__).resolve().parents[3]


def test_the_formats_are_the_modules_of_the_formats_package():
    modules = sorted(
        p.stem for p in (ROOT / "cfdata/export/formats").glob("*.py") if p.stem != "__init__"
    )
    assert formats.names() == modules and "parquet" in modules


@pytest.mark.parametrize("name", formats.names())
def test_every_format_has_its_writer_its_tests_and_its_page(name):
    fmt = formats.load(name)
    assert callable(fmt.write) and isinstance(fmt.NEEDS, tuple)
    assert isinstance(fmt.OPTIONS, tuple)
    assert (ROOT / f"tests/cfdata/export/formats/test_{name}.py").is_file()
    page = ROOT / f"docs/export/{name}.md"
    assert page.is_file(), f"docs/export/{name}.md: every format has its page"
    assert f"export/{name}.md" in (ROOT / "docs/reading.md").read_text()


def test_the_cli_offers_every_format_and_refuses_any_other(cf_file, tmp_path):
    r = cli.invoke(app, "export", "--help")
    assert all(name in r.output for name in formats.names())
    refused = cli.run_subprocess("cfdata", "export", cf_file, "--format", "hdf5", "--out", tmp_path)
    error = one_line_error(refused)  # the real entry point: a usage error is one line too
    assert "hdf5" in error and all(name in error for name in formats.names())
    assert not any(tmp_path.iterdir())
