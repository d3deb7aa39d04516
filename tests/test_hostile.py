"""A hostile-input corpus: truncated, bit-flipped, header-damaged, foreign and non-files, through
every command that reads recordings. No traceback ever, one line for every refusal (exit 2),
and no input is ever changed."""

from __future__ import annotations

import json
import re
import zipfile
from pathlib import Path

import pytest
from mcap.reader import make_reader
from typer.testing import CliRunner

from cfdata.cli import app as cfdata_app
from cfdata.format.denormalise import Denormaliser
from cfdata.format.reader import open_recording
from cfdata.format.writer import RecordingWriter
from cfmodels.cli import app as cfmodels_app
from tests import crafted
from tests.helpers import RawHeader

pytestmark = pytest.mark.slow


def _bytes_variants(src: Path) -> dict[str, bytes]:
    """Cut at (and inside) every chunk and attachment, and one flipped bit in every chunk, every
    attachment, the header and the summary."""
    data = src.read_bytes()
    with open(src, "rb") as f:
        summary = make_reader(f).get_summary()
    chunks = [(c.chunk_start_offset, c.chunk_length) for c in summary.chunk_indexes]
    attachments = [(a.offset, a.length) for a in summary.attachment_indexes]
    out = {"empty": b"", "text": b"hello, not a recording\n", "magic only": data[:8]}
    cuts, flips = {}, {"header": 300, "summary": len(data) - 40}
    for kind, spans in (("chunk", chunks), ("attachment", attachments)):
        for k, (offset, length) in enumerate(spans):
            cuts[f"at {kind} {k}"] = offset
            cuts[f"inside {kind} {k}"] = offset + length // 2
            cuts[f"after {kind} {k}"] = offset + length
            flips[f"{kind} {k}"] = offset + length // 2
    for frac in (0.25, 0.5, 0.9, 0.999):
        cuts[f"at {frac:.0%}"] = int(len(data) * frac)
    seen: set[int] = set()
    for name, pos in cuts.items():
        if pos not in seen and pos < len(data):
            seen.add(pos)
            out[f"cut {name}"] = data[:pos]
    for name, pos in flips.items():
        flipped = bytearray(data)
        flipped[pos] ^= 0x08
        out[f"flip in {name}"] = bytes(flipped)
    return out


def _header_variants(src: Path, tmp: Path) -> dict[str, Path]:
    rec = open_recording(src)
    changes = {
        "no task": lambda h: h.pop("task"),
        "schema version not a number": lambda h: h.update(schema_version="two"),
        "layout not JSON": lambda h: h.update(observation_layout="{"),
        "bounds of the wrong length": lambda h: h.update(observation_low=json.dumps([0.0])),
    }
    out = {}
    for name, change in changes.items():
        header = rec.header.to_metadata()
        change(header)
        path = tmp / f"{name.replace(' ', '-')}.mcap"
        try:
            denorm = Denormaliser.from_header(rec.header)
            with RecordingWriter(path, RawHeader(header), denorm) as w:
                for ep in rec.episodes():
                    w.write_episode(ep)
        except Exception:  # noqa: BLE001 - a header the writer itself cannot take
            continue
        out[name] = path
    return out


def _foreign(tmp: Path) -> Path:
    from mcap.writer import Writer

    path = tmp / "foreign.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema("x", "jsonschema", b"{}")
        cid = w.register_channel("/x", "json", sid)
        w.add_message(cid, 1, b"{}", 1)
        w.finish()
    return path


@pytest.fixture(scope="module")
def corpus(cf_file, tmp_path_factory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("hostile")
    files = {}
    for name, data in {**_bytes_variants(cf_file), **crafted.claims(cf_file)}.items():
        files[name] = tmp / f"{name.replace(' ', '-').replace('%', 'pc')}.mcap"
        files[name].write_bytes(data)
    files.update(_header_variants(cf_file, tmp))
    files["foreign mcap"] = _foreign(tmp)
    (tmp / "a-folder.mcap").mkdir()
    files["a folder"] = tmp / "a-folder.mcap"
    return files


def _commands(path: Path, out: Path, model: Path) -> list[tuple]:
    p = str(path)
    return [
        (cfdata_app, ["info", p]),
        (cfdata_app, ["info", "--json", p]),
        (cfdata_app, ["validate", p]),
        (cfdata_app, ["recover", p, "--out", str(out / "recovered.mcap")]),
        (cfdata_app, ["view", p, "--out", str(out / "v.rrd")]),
        (cfmodels_app, ["fit", p, "--epochs", "1", "--out", str(out / "fit")]),
        (cfmodels_app, ["eval", p, "--model", str(model)]),
        (cfmodels_app, ["rep", p, "--model", str(model), "--out", str(out / "r.npy")]),
        (cfmodels_app, ["viz", p, "--model", str(model), "--out", str(out / "z.rrd")]),
        (cfmodels_app, ["eval", p, "--model", str(model), "--cache-dir", p]),
    ]


def _snapshot(path: Path):
    return path.read_bytes() if path.is_file() else sorted(p.name for p in path.iterdir())


#: the commands of :func:`_commands`, by their first words (each a test of its own, so that the
#: suite's workers share them)
COMMANDS = [" ".join(args[:2]) for _, args in _commands(Path("p"), Path("o"), Path("m"))]


def _as_intact(output: str, path: Path, out: Path) -> str:
    """A command's output with its input and output paths named alike and a table's padding
    and elapsed times dropped (to compare runs)."""
    named = output.replace(str(out), "<out>").replace(str(path), "<in>").replace(path.name, "<in>")
    return re.sub(r"[━─\s]+", " ", re.sub(r"\b\d+(\.\d+)? s\b", "<t>", named))


@pytest.mark.parametrize("command", range(len(COMMANDS)), ids=COMMANDS)
def test_no_command_fails_badly_on_any_hostile_input(corpus, cf_file, cf_model, tmp_path, command):
    """Each command on each hostile input: a one-line refusal (exit 2), ``validate`` reporting
    problems (exit 1), or exit 0; a flipped byte or a false length claim that a command reads
    without refusing must be in a place it never reads: its output is the intact file's
    (anything else is corrupt data read as good). A torn file read as torn, or a header of an
    older writer, may give other output."""
    runner, tried = CliRunner(), 0
    intact = tmp_path / "intact" / cf_file.name
    intact.parent.mkdir()
    intact.write_bytes(cf_file.read_bytes())
    app, args = _commands(intact, tmp_path / "out-intact", cf_model)[command]
    r = runner.invoke(app, args)
    expected = (r.exit_code, _as_intact(r.output, intact, tmp_path / "out-intact"))
    for n, (name, source) in enumerate(corpus.items()):
        path = source  # a file goes under the intact file's name, so that outputs compare
        if source.is_file():
            path = tmp_path / f"in-{n}" / intact.name
            path.parent.mkdir()
            path.write_bytes(source.read_bytes())
        before = _snapshot(path)
        app, args = _commands(path, tmp_path / f"out-{n}", cf_model)[command]
        r = runner.invoke(app, args)
        where = f"{name}: {' '.join(args[:1])} exited {r.exit_code}\n{r.output[-800:]}"
        assert r.exception is None or isinstance(r.exception, SystemExit), where
        assert "Traceback" not in r.output, where
        assert r.exit_code in ((0, 1, 2) if args[0] == "validate" else (0, 2)), where
        if r.exit_code == 0 and name.startswith(("flip", "claims")):
            got = (0, _as_intact(r.output, path, tmp_path / f"out-{n}"))
            assert got == expected, f"{name}: exit 0, unlike the intact file\n{got}\n{expected}"
        if r.exit_code == 2:
            lines = [ln for ln in r.output.splitlines() if ln.strip()]
            assert len(lines) == 1 and lines[0].startswith("error:"), where
        if name.startswith(("flip", "claims")) and args[0] == "validate":
            assert r.exit_code != 0, f"{name}: validate did not see the flipped bit"
        tried += 1
        assert _snapshot(path) == before, f"{name}: an input was changed"
    assert tried == len(corpus) >= 30


def _output_cases(cf: Path, model: Path) -> list[tuple[str, list]]:
    """(tool, arguments) writing to ``{dir}`` (an existing folder where a file is wanted),
    ``{file}`` (a file where a folder is wanted) or under a file (``{file}/sub``)."""
    rec = ["record", "--count", 1, "--horizon", 3]
    return [
        ("cfdata", [*rec, "--out", "{dir}.mcap", "--force"]),
        ("cfdata", [*rec, "--out", "{file}/x.mcap"]),
        ("cfdata", ["export", cf, "--out", "{file}"]),
        ("cfdata", ["export", cf, "--out", "{file}/sub"]),
        ("cfdata", ["view", cf, "--out", "{dir}.rrd"]),
        ("cfdata", ["recover", cf, "--out", "{dir}.mcap", "--force"]),
        ("cfdata", ["fetch", f"file://{cf}", "--out", "{file}"]),
        ("cfmodels", ["fit", cf, "--epochs", 1, "--out", "{file}"]),
        ("cfmodels", ["fit", cf, "--epochs", 1, "--out", "{file}/sub"]),
        ("cfmodels", ["rep", cf, "--model", model, "--out", "{dir}.npy"]),
        ("cfmodels", ["viz", cf, "--model", model, "--out", "{dir}.rrd"]),
        ("cftrain", ["sac", "--steps", 10, "--out", "{file}"]),
        ("cftrain", ["eval", "--actor", "pretrained", "--episodes", 1, "--out", "{file}"]),
    ]


def test_an_output_that_cannot_be_written_is_one_line_and_leaves_nothing(
    cf_file, cf_model, tmp_path
):
    """Class 13 of the hostile corpus: every command's output checked before any work."""
    from tests import cli

    for k, (tool, args) in enumerate(_output_cases(cf_file, cf_model)):
        work = tmp_path / f"case-{k}"
        work.mkdir()
        (work / "taken").write_text("a file")
        for name in ("taken-dir.mcap", "taken-dir.rrd", "taken-dir.npy"):
            (work / name).mkdir()
        given = [str(a).format(dir=work / "taken-dir", file=work / "taken") for a in args]
        before = sorted(p.name for p in work.iterdir())
        r = cli.run_subprocess(tool, *given)
        where = f"{tool} {' '.join(given)}\n{r.output[-600:]}"
        assert r.exit_code == 2, where
        cli.one_line_error(r)
        assert sorted(p.name for p in work.iterdir()) == before, where
        assert (work / "taken").read_text() == "a file"


@pytest.fixture(scope="module")
def small_run(tmp_path_factory) -> Path:
    from cftrain.common.config import SACConfig, TrainConfig, Variant
    from cftrain.training.sac import train

    sac = SACConfig(learning_starts=10, batch_size=8, buffer_size=100)
    cfg = TrainConfig(
        variant=Variant.INTERVENE,
        steps=40,
        checkpoint_every=20,
        episode_steps=20,
        sac=sac,
        save_replay_buffer=True,
    )
    run = tmp_path_factory.mktemp("hostile-run") / "run"
    train(cfg, run)
    return run


def _npy_bytes(array) -> bytes:
    import io

    import numpy as np

    buf = io.BytesIO()
    np.save(buf, array)
    return buf.getvalue()


def _npy_claim() -> bytes:
    """A .npy header claiming 10**12 float64 values, followed by 64 bytes."""
    import io

    import numpy as np

    buf = io.BytesIO()
    header = {"descr": "<f8", "fortran_order": False, "shape": (10**12,)}
    np.lib.format.write_array_header_1_0(buf, header)
    return buf.getvalue() + bytes(64)


def _damaged(cf_model: Path, run: Path, fit_file: Path):
    """(name, what to break in a copy at ``d``, the command reading it), class 14: files that
    are not what they claim."""
    import os

    import numpy as np
    import torch

    def drop(key):
        def f(d):
            record = torch.load(d / "m/model.pt", weights_only=True)
            record.pop(key)
            torch.save(record, d / "m/model.pt")

        return f

    def write(rel, data):
        return lambda d: (d / rel).write_bytes(data)

    def object_npy(rel):
        return lambda d: np.save(d / rel, np.array([{"a": 1}], dtype=object), allow_pickle=True)

    def object_buffer(d):
        path = d / "run/checkpoints/step-000000040/replay.npz"
        arrays = dict(np.load(path, allow_pickle=False))
        arrays["observations"] = np.array([{"a": 1}] * 3, dtype=object)
        np.savez(path, **arrays)

    def buffer_claim(d):
        path = d / "run/checkpoints/step-000000040/replay.npz"
        arrays = dict(np.load(path, allow_pickle=False))
        with zipfile.ZipFile(path, "w") as z:
            for k, v in arrays.items():
                z.writestr(f"{k}.npy", _npy_claim() if k == "observations" else _npy_bytes(v))

    sac = ["cftrain", "sac", "--variant", "cf-intervene", "--cf-model", "{d}/m", "--steps", 5]
    sac += ["--out", "{d}/new"]
    resume = ["cftrain", "sac", "--out", "{d}/run", "--steps", 60, "--checkpoint-every", 20]
    resume += ["--learning-starts", 10, "--batch-size", 8, "--buffer-size", 100]
    resume += ["--save-replay-buffer", "--episode-steps", 20, "--resume"]
    evaluate = ["cftrain", "eval", "{d}/run", "--episodes", 1, "--protocols", "P0"]
    report = ["cftrain", "report", "{d}/s.json", "--out", "{d}/r"]
    cases = [
        ("model without task", drop("task"), ["cfmodels", "eval", fit_file, "--model", "{d}/m"]),
        ("model without horizon", drop("horizon"), sac),
        ("rep of objects", object_npy("m/causal_rep.npy"), sac),
        ("rep of random bytes", write("m/causal_rep.npy", os.urandom(200)), sac),
        ("rep claiming 10**12 floats", write("m/causal_rep.npy", _npy_claim()), sac),
        ("replay buffer claiming 10**12 floats", buffer_claim, resume),
        ("replay buffer of objects", object_buffer, resume),
        (
            "replay buffer of bytes",
            write("run/checkpoints/step-000000040/replay.npz", b"x" * 99),
            resume,
        ),
        ("config.json not JSON", write("run/config.json", b"{"), resume),
    ]
    for name, data in (
        ("not JSON", b"{x"),
        ("a list", b"[]"),
        ("empty", b"{}"),
        ("binary", os.urandom(40)),
    ):
        cases.append((f"latest.json {name}", write("run/checkpoints/latest.json", data), evaluate))
        cases.append(
            (f"latest.json {name}, resume", write("run/checkpoints/latest.json", data), resume)
        )
        cases.append((f"report input {name}", write("s.json", data), report))
    return cases


#: the cases of :func:`_damaged` by name (each a test of its own)
DAMAGED = [name for name, _, _ in _damaged(Path("m"), Path("run"), Path("fit"))]


@pytest.mark.parametrize("case", DAMAGED)
def test_files_that_are_not_what_they_claim_are_refused_in_one_line_changing_nothing(
    cf_model, small_run, fit_file, tmp_path, case
):
    """Class 14 and 16: model folders, representations, replay buffers, run indexes and report
    inputs that are not what they claim; a refused command leaves every file as it was."""
    import shutil

    from tests import cli

    damage, command = next(
        (d, c) for n, d, c in _damaged(cf_model, small_run, fit_file) if n == case
    )
    d = tmp_path / "case"
    shutil.copytree(cf_model, d / "m")
    shutil.copytree(small_run, d / "run")
    damage(d)
    before = {p: p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}
    r = cli.run_subprocess(command[0], *[str(c).format(d=d) for c in command[1:]])
    where = f"{case}: {r.output[-600:]}"
    assert r.exit_code == 2, where
    line = cli.one_line_error(r)
    assert "weights_only=False" not in line and "allow_pickle=True" not in line, where
    after = {p: p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}
    assert after == before, f"{case}: a refused command changed files"


def test_a_cache_entry_that_is_a_folder_is_rebuilt(cf_model, fit_file, tmp_path):
    from cfmodels.cache import content_key
    from tests import cli

    (tmp_path / "cache" / f"{content_key(fit_file)}.arrow").mkdir(parents=True)
    r = cli.run_subprocess(
        "cfmodels", "eval", fit_file, "--model", cf_model, "--cache-dir", tmp_path / "cache"
    )
    assert r.exit_code == 0, r.output
    assert (tmp_path / "cache" / f"{content_key(fit_file)}.arrow").is_file()


def test_viz_checks_what_its_siblings_check(cf_model, fit_file, cf_file, tmp_path):
    """Class 15: viz refuses an incomplete recording without --allow-incomplete, a model of
    another horizon and non-finite weights, as eval and rep do; sac refuses such a model."""
    import shutil

    import torch

    from tests import cli

    partial = tmp_path / "x.mcap.partial"
    partial.write_bytes(fit_file.read_bytes()[: int(fit_file.stat().st_size * 0.8)])
    nan_model = tmp_path / "nan"
    shutil.copytree(cf_model, nan_model)
    record = torch.load(nan_model / "model.pt", weights_only=True)
    name = next(k for k, v in record["model"].items() if v.is_floating_point())
    record["model"][name] = torch.full_like(record["model"][name], float("nan"))
    torch.save(record, nan_model / "model.pt")
    viz = ["viz", "--out", tmp_path / "v.rrd"]
    cases = [
        ("cfmodels", [*viz, partial, "--model", cf_model], "is incomplete"),
        ("cfmodels", [*viz, cf_file, "--model", cf_model], "fitted on T ="),
        ("cfmodels", [*viz, fit_file, "--model", nan_model], "non-finite weights"),
        ("cfmodels", ["eval", fit_file, "--model", nan_model], "non-finite weights"),
        (
            "cftrain",
            [
                "sac",
                "--variant",
                "cf-intervene",
                "--cf-model",
                nan_model,
                "--out",
                tmp_path / "run",
            ],
            "non-finite weights",
        ),
    ]
    for tool, args, expected in cases:
        line = cli.one_line_error(cli.run_subprocess(tool, *args))
        assert expected in line, line
    assert not (tmp_path / "v.rrd").exists() and not (tmp_path / "run").exists()
    r = cli.run_subprocess("cfmodels", *viz, partial, "--model", cf_model, "--allow-incomplete")
    assert r.exit_code == 0, r.output


def _two_shards(cf_file, bucket: Path) -> Path:
    """A manifest over two copies of ``cf_file`` in ``bucket``, as the recorder writes it."""
    from cfdata.datasets.manifest import write_manifest

    bucket.mkdir(parents=True)
    shards = [bucket / f"d-0{k}of02.mcap" for k in (1, 2)]
    for s in shards:
        s.write_bytes(cf_file.read_bytes())
    return write_manifest(bucket / "d.mcap", shards, [range(0, 3), range(3, 6)], {})


def _tree(folder: Path) -> dict:
    """Every file and folder under ``folder``, with the files' bytes."""
    return {
        p.relative_to(folder).as_posix(): p.read_bytes() if p.is_file() else None
        for p in sorted(folder.rglob("*"))
    }


def test_a_refused_fetch_leaves_nothing_and_never_touches_a_users_file(cf_file, tmp_path):
    """A fetch refused after it started (a shard that is not its manifest's, a shard not there,
    a manifest that cannot be read) leaves no folder, no manifest without its shards and no
    file of its own; a user's file named like its temporary one is never written or removed."""
    from tests import cli

    manifest = _two_shards(cf_file, tmp_path / "bucket")
    shard, good = tmp_path / "bucket/d-02of02.mcap", manifest.read_bytes()
    work = tmp_path / "work"
    (work / "mine").mkdir(parents=True)
    (work / "mine/notes.txt").write_text("mine")
    (work / "mine/d-01of02.mcap.partial").write_bytes(b"an unrecovered recording of mine")
    before = _tree(work)
    data = shard.read_bytes()
    shard.write_bytes(data[:-1] + bytes([data[-1] ^ 1]))
    cases = [("does not match the SHA-256", lambda: None)]
    cases.append(("d-02of02.mcap is not there", shard.unlink))
    cases.append(("not a readable cfdata manifest", lambda: manifest.write_text("{")))
    for expected, damage in cases:
        damage()
        for out in (work / "a/b", work / "mine"):
            r = cli.run_subprocess("cfdata", "fetch", f"file://{manifest}", "--out", out)
            assert expected in cli.one_line_error(r), r.output
            assert _tree(work) == before, f"{expected}: a refused fetch into {out} left files"
    manifest.write_bytes(good)
    shard.write_bytes(data)
    r = cli.run_subprocess("cfdata", "fetch", f"file://{manifest}", "--out", work / "mine")
    assert r.exit_code == 0, r.output
    after = _tree(work)
    assert {k: after[k] for k in before} == before  # the user's files, as they were
    assert after["mine/d.manifest.json"] == good and after["mine/d-02of02.mcap"] == data
    assert sorted(set(after) - set(before)) == [
        "mine/.cfdata-fetched.json",
        "mine/d-01of02.mcap",
        "mine/d-02of02.mcap",
        "mine/d.manifest.json",
    ]


def test_an_export_removes_only_what_it_made(cf_file, tmp_path):
    """Folders of a user's named as an export's temporary ones (``OUT.partial``,
    ``OUT.replaced``, the Minari datasets path's ``.partial``) survive every export, also
    with --force."""
    from tests import cli

    theirs = ["e.partial", "e.replaced", "m.partial", "m/cf/t-v0.partial", "m/cf/t-v0.replaced"]
    for name in theirs:
        (tmp_path / name).mkdir(parents=True)
        (tmp_path / name / "notes.txt").write_text(f"{name}: mine")
    before = _tree(tmp_path)
    minari = ["--format", "minari", "--dataset-id", "cf/t-v0"]
    for args in (["--out", tmp_path / "e"], ["--out", tmp_path / "m", *minari]):
        for force in ([], ["--force"]):
            r = cli.run_subprocess("cfdata", "export", cf_file, *args, *force)
            assert r.exit_code == 0, r.output
            after = _tree(tmp_path)
            assert {k: after.get(k) for k in before} == before, f"{args} {force}: {r.output}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["e", *theirs[:2], "m", theirs[2]]
    assert sorted(p.name for p in (tmp_path / "m/cf").iterdir()) == [
        "t-v0",
        "t-v0.partial",
        "t-v0.replaced",
    ]


class _Payload:
    """An object whose unpickling would create ``marker``: proof that nothing was unpickled."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def _column_as(table, name: str, width: int, dtype: str):
    """``table`` with column ``name`` of zeros, ``width`` values a row of ``dtype``, and the
    CRC of the new columns in its metadata."""
    import numpy as np
    import pyarrow as pa

    from cfmodels.cache import _crc

    values = pa.array(np.zeros(len(table) * width, dtype))
    column = pa.FixedSizeListArray.from_arrays(values, width)
    changed = table.set_column(table.column_names.index(name), name, column)
    meta = {**table.schema.metadata, b"crc": str(_crc(changed)).encode()}
    return changed.replace_schema_metadata(meta)


def _meta(change):
    return lambda t: t.replace_schema_metadata(change(dict(t.schema.metadata)))


#: Cache entries whose metadata or columns are not what they claim, their columns' CRC matching.
CACHE_DAMAGE = {
    "no horizon": _meta(lambda m: {k: v for k, v in m.items() if k != b"horizon"}),
    "no complete": _meta(lambda m: {k: v for k, v in m.items() if k != b"complete"}),
    "another horizon": _meta(lambda m: {**m, b"horizon": b"7"}),
    "horizon not a number": _meta(lambda m: {**m, b"horizon": b"six"}),
    "layout not JSON": _meta(lambda m: {**m, b"layout": b"{"}),
    "layout a list": _meta(lambda m: {**m, b"layout": b"[]"}),
    "layout of another dimension": _meta(lambda m: {**m, b"layout": b'{"dim": 57}'}),
    "ab of another width": lambda t: _column_as(t, "ab", 6 * 56 - 1, "float32"),
    "c of float64": lambda t: _column_as(t, "c", 56, "float64"),
}


@pytest.mark.parametrize("case", CACHE_DAMAGE)
def test_a_cache_entry_that_is_not_what_it_claims_is_rebuilt(cf_model, fit_file, tmp_path, case):
    """An entry made for this recording (its key and CRC right) whose metadata lacks a field,
    is malformed or gives another shape than its columns, or whose columns are of another
    width or type, is treated as missing and rebuilt: never a traceback."""
    import pyarrow as pa

    from cfmodels import cache
    from tests import cli

    cache.load(fit_file, tmp_path)
    (entry,) = tmp_path.glob("*.arrow")
    with pa.OSFile(str(entry)) as f:
        table = CACHE_DAMAGE[case](pa.ipc.open_file(f).read_all())
    with pa.OSFile(str(entry), "wb") as sink, pa.ipc.new_file(sink, table.schema) as w:
        w.write_table(table)
    r = cli.run_subprocess(
        "cfmodels", "eval", fit_file, "--model", cf_model, "--cache-dir", tmp_path
    )
    assert r.exit_code == 0 and "Traceback" not in r.output, f"{case}: {r.output[-800:]}"
    again = cache.load(fit_file, tmp_path)  # the rebuilt entry checks out
    assert again.cache_hit and again.ab.shape == (12, 6, 56) and again.c.shape == (12, 56), case
    assert again.ab.dtype == again.c.dtype == "float32", case


def _pickled_weights(agent: Path, member: str, marker: Path, protocol: int) -> None:
    """``member`` (a .pth entry) of the SB3 zip ``agent`` replaced by a torch file holding a
    pickled object besides a tensor."""
    import io

    import torch

    buf = io.BytesIO()
    torch.save({"w": torch.zeros(2), "x": _Payload(marker)}, buf, pickle_protocol=protocol)
    with zipfile.ZipFile(agent) as z:
        files = {n: z.read(n) for n in z.namelist()}
    files[member] = buf.getvalue()
    with zipfile.ZipFile(agent, "w") as z:
        for name, content in files.items():
            z.writestr(name, content)


@pytest.mark.parametrize(("member", "protocol"), [("policy.pth", 2), ("pytorch_variables.pth", 4)])
def test_an_agent_whose_weights_hold_pickled_objects_is_refused_in_one_line(
    small_run, tmp_path, member, protocol
):
    """Every command that loads an agent: one line saying what the file holds, no advice to
    unpickle it, nothing unpickled, nothing written (--trust-pickle does not unpickle weights)."""
    import shutil

    from tests import cli

    run, marker = tmp_path / "run", tmp_path / "ran"
    shutil.copytree(small_run, run)
    agent = run / "checkpoints/step-000000040/sac.zip"
    _pickled_weights(agent, member, marker, protocol)
    evaluate = ["cftrain", "eval", run, "--episodes", 1, "--protocols", "P0"]
    resume = ["cftrain", "sac", "--out", run, "--steps", 60, "--checkpoint-every", 20]
    resume += ["--learning-starts", 10, "--batch-size", 8, "--buffer-size", 100]
    resume += ["--save-replay-buffer", "--episode-steps", 20, "--resume"]
    commands = [evaluate, [*evaluate, "--trust-pickle"], resume]
    commands.append(
        [
            "cfdata",
            "record",
            "--actor",
            agent,
            "--count",
            1,
            "--horizon",
            3,
            "--out",
            tmp_path / "r.mcap",
        ]
    )
    before = _tree(tmp_path)
    for tool, *args in commands:
        line = cli.one_line_error(cli.run_subprocess(tool, *args))
        assert "pickled objects" in line and "weights_only" not in line, line
        assert _tree(tmp_path) == before, f"{args}: a refused command changed files"
    assert not marker.exists()


def test_a_report_onto_a_file_or_a_folder_it_cannot_write_is_one_line(tmp_path):
    import os

    from tests import cli

    scores = tmp_path / "e/scores.json"
    r = cli.run_subprocess(
        "cftrain",
        "eval",
        "--actor",
        "pretrained",
        "--episodes",
        1,
        "--protocols",
        "P0",
        "--out",
        scores.parent,
    )
    assert r.exit_code == 0, r.output
    (tmp_path / "taken").write_text("a file")
    outs = [tmp_path / "taken", tmp_path / "taken/sub"]
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    if os.geteuid() != 0:  # a folder's mode binds only users other than root
        outs += [locked, locked / "sub"]
    if Path("/sys/kernel").is_dir():  # a folder no user may write in, root included
        outs.append(Path("/sys/kernel/causalcf-report"))
    before = _tree(tmp_path)
    for out in outs:
        line = cli.one_line_error(cli.run_subprocess("cftrain", "report", scores, "--out", out))
        assert str(out) in line, line
        assert _tree(tmp_path) == before and not Path("/sys/kernel/causalcf-report").exists()
    locked.chmod(0o700)


def _pickled_model(cf_model: Path, folder: Path, marker: Path, protocol: int = 4) -> Path:
    """A copy of ``cf_model`` whose model.pt is a torch file of a pickled object (by default of
    pickle protocol 4, on which torch warns before it refuses)."""
    import shutil

    import torch

    shutil.copytree(cf_model, folder)
    record = {"format": "cfmodels.model", "x": _Payload(marker)}
    torch.save(record, folder / "model.pt", pickle_protocol=protocol)
    return folder


def test_a_pickled_model_file_is_refused_with_one_line_and_nothing_else(
    cf_model, fit_file, tmp_path
):
    from tests import cli

    marker = tmp_path / "ran"
    bad = _pickled_model(cf_model, tmp_path / "bad", marker)
    sac = ["cftrain", "sac", "--variant", "cf-intervene", "--cf-model", bad, "--steps", 5]
    cases = [
        ["cfmodels", "eval", fit_file, "--model", bad],
        ["cfmodels", "viz", fit_file, "--model", bad, "--out", tmp_path / "v.rrd"],
        ["cfmodels", "rep", fit_file, "--model", bad, "--out", tmp_path / "r.npy"],
        ["cfmodels", "fit", fit_file, "--init", bad, "--epochs", 1, "--out", tmp_path / "f"],
        [*sac, "--out", tmp_path / "s"],
    ]
    before = _tree(tmp_path)
    for tool, *args in cases:
        r = cli.run_subprocess(tool, *args)
        line = cli.one_line_error(r)
        assert r.output.count("\n") == 1, r.output  # no warning before it, no blank line
        assert "weights_only" not in line, line
        assert _tree(tmp_path) == before, f"{args}: a refused command changed files"
    assert not marker.exists()


def test_a_refused_command_leaves_no_output_folder_behind(cf_model, fit_file, small_run, tmp_path):
    """The output's folder made by its check or its lock before an input was found bad is
    removed again; what held a file before is never touched."""
    import shutil

    from tests import cli

    marker, text = tmp_path / "ran", tmp_path / "text.mcap"
    text.write_text("not a recording\n")
    bad = _pickled_model(cf_model, tmp_path / "bad", marker, protocol=2)
    shutil.copytree(small_run, tmp_path / "run")
    agent = tmp_path / "run/checkpoints/step-000000040/sac.zip"
    _pickled_weights(agent, "policy.pth", marker, 2)
    evaluate = ["cftrain", "eval", tmp_path / "run", "--episodes", 1, "--protocols", "P0"]
    cases = [
        ["cfmodels", "fit", fit_file, "--init", bad, "--epochs", 1, "--out", "{new}"],
        ["cfmodels", "fit", fit_file, "--init", bad, "--epochs", 1, "--out", "{new}/a/b"],
        ["cfmodels", "rep", text, "--model", cf_model, "--out", "{new}/r.npy"],
        ["cfmodels", "viz", fit_file, "--model", bad, "--out", "{new}/v.rrd"],
        [*evaluate, "--out", "{new}"],
        [*evaluate, "--out", "{new}/a/b"],
        [
            "cfdata",
            "record",
            "--actor",
            agent,
            "--count",
            1,
            "--horizon",
            3,
            "--out",
            "{new}/x.mcap",
        ],
    ]
    before = _tree(tmp_path)
    for k, (tool, *args) in enumerate(cases):
        new = tmp_path / f"new-{k}"
        cli.one_line_error(cli.run_subprocess(tool, *[str(a).format(new=new) for a in args]))
        assert not new.exists(), f"{args}: left {sorted(new.rglob('*'))}"
        assert _tree(tmp_path) == before
    assert not marker.exists()


def test_a_sweep_folder_refuses_another_primary_contrast(tmp_path):
    """The [primary] contrast is kept in sweep.json with the trials: the same folder with
    another primary (or none) is refused in one line and left as it was."""
    from cftrain.sweeps.config import dumps
    from tests import cli

    spec = {
        "out": str(tmp_path / "sweep"),
        "seeds": [0],
        "base": {
            "steps": 4,
            "checkpoint_every": 2,
            "episode_steps": 2,
            "sac": {"learning_starts": 2, "batch_size": 2, "buffer_size": 20},
        },
        "arms": {"none": {"variant": "intervene"}, "goals": {"variant": "no-intervene"}},
        "eval_confounders": {"protocols": ["corner@block_mass=0.3:0.4"], "episodes": 1, "steps": 3},
        "primary": {"arm": "goals", "baseline": "none", "protocol": "corner"},
    }
    (tmp_path / "a.toml").write_text(dumps(spec))
    r = cli.run_subprocess("cftrain", "sweep", tmp_path / "a.toml")
    assert r.exit_code == 0, r.output
    before = _tree(tmp_path / "sweep")
    swapped = {"arm": "none", "baseline": "goals", "protocol": "corner"}
    for name, primary in (("b", {"primary": swapped}), ("c", {})):
        changed = {k: v for k, v in spec.items() if k != "primary"} | primary
        (tmp_path / f"{name}.toml").write_text(dumps(changed))
        line = cli.one_line_error(cli.run_subprocess("cftrain", "sweep", tmp_path / f"{name}.toml"))
        assert "[primary]" in line and "goals minus none on corner" in line, line
        assert _tree(tmp_path / "sweep") == before
    r = cli.run_subprocess("cftrain", "sweep", tmp_path / "a.toml")  # the same declaration goes on
    assert r.exit_code == 0, r.output


def test_the_oracle_is_shown_what_pybullet_holds(tmp_path):
    """On P0-P11 the oracle's mass and friction are pybullet's own, also where CausalWorld's
    stored copy no longer says so (here: changed in pybullet after P1 drew the mass)."""
    import pybullet
    from causal_world.configs.world_constants import WorldConstants

    from cfdata.sim.world import evaluation_module
    from cftrain.common.config import EvalConfig
    from cftrain.common.probing import true_confounders
    from cftrain.evaluation.evaluate import pipeline_kwargs

    cfg = EvalConfig(actor="pretrained", protocols=("P1",), episodes=1)
    env = evaluation_module().EvaluationPipeline(**pipeline_kwargs(cfg, "P1")).evaluation_env
    try:
        env.reset()  # P1 intervenes on the block's mass
        stage = env.unwrapped._stage
        block = stage.get_rigid_objects()["tool_block"]
        pairs = list(zip(block._block_ids, block._pybullet_client_ids, strict=True))
        for body, client in pairs:
            pybullet.changeDynamics(body, -1, mass=0.07, physicsClientId=client)
        for client in stage._rigid_objects_client_instances:
            pybullet.changeDynamics(
                WorldConstants.FLOOR_ID, -1, lateralFriction=0.9, physicsClientId=client
            )
        (body, client), floor = pairs[0], WorldConstants.FLOOR_ID
        held = {
            "block_mass": (pybullet.getDynamicsInfo(body, -1, physicsClientId=client)[0],),
            "floor_friction": (pybullet.getDynamicsInfo(floor, -1, physicsClientId=client)[1],),
        }
        assert held == {"block_mass": (0.07,), "floor_friction": (0.9,)}
        assert block.get_variable_state("mass") != 0.07  # CausalWorld's copy: P1's draw
        assert true_confounders(env, ["block_mass", "floor_friction"]) == held
    finally:
        env.close()


def test_a_users_tmp_or_partial_file_beside_an_output_is_never_touched(
    cf_model, fit_file, tmp_path
):
    """Small files and representations are written under fresh names of their own."""
    from cfdata.base.atomic import write_text
    from tests import cli

    for name in ("r.npy.partial", "r.npy.tmp", "notes.json.tmp"):
        (tmp_path / name).write_text("a user's file")
    write_text(tmp_path / "notes.json", "{}")
    r = cli.run_subprocess(
        "cfmodels", "rep", fit_file, "--model", cf_model, "--out", tmp_path / "r.npy"
    )
    assert r.exit_code == 0, r.output
    assert (tmp_path / "notes.json").read_text() == "{}"
    for name in ("r.npy.partial", "r.npy.tmp", "notes.json.tmp"):
        assert (tmp_path / name).read_text() == "a user's file", name
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["r.npy", "notes.json", "r.npy.partial", "r.npy.tmp", "notes.json.tmp"]
    )
