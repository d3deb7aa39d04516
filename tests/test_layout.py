"""Where the code is, kept true: docs/layout.md lists every module of the three packages under
its own folder's heading, and every dotted name a docstring or a ``#:`` comment gives
(``cfdata.format.reader``, :func:`~cftrain.analysis.voi.knob_voi`) names something that exists
where it says."""

from __future__ import annotations

import ast
import dataclasses
import importlib
import io
import re
import tokenize
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("cfdata", "cfmodels", "cftrain")
LAYOUT = ROOT / "docs" / "layout.md"

#: ``### cfdata/format``: a folder's heading; any other heading ends its section.
FOLDER_HEADING = re.compile(r"### ((?:cfdata|cfmodels|cftrain)(?:/\w+)*)\s*")
#: A table row's first cell, and the backticked module names in it.
FIRST_CELL = re.compile(r"\|([^|]*)\|")
MODULE_CELL = re.compile(r"`(\w+\.py)`")
#: A dotted name of the packages, not part of a longer name or of a file path.
DOTTED = re.compile(r"(?<![\w./\\-])((?:cfdata|cfmodels|cftrain)(?:\.\w+)+)")
#: The endings that make a dotted name a file's name (``cfdata.proto``), not a Python name.
FILE_SUFFIXES = {"py", "proto", "cpp", "json", "md", "toml", "mcap", "npy", "npz", "pt", "txt"}


def _package_modules() -> set[str]:
    """Every ``.py`` file of the packages but ``__init__.py`` and ``__main__.py``, as
    ``folder/name.py`` relative to the repository root."""
    found = set()
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            if path.name not in {"__init__.py", "__main__.py"}:
                found.add(path.relative_to(ROOT).as_posix())
    return found


def _listed_modules() -> dict[str, str]:
    """``folder/name.py`` -> the line of docs/layout.md that lists it under ``### folder``."""
    listed: dict[str, str] = {}
    folder = None
    for number, line in enumerate(LAYOUT.read_text().splitlines(), 1):
        if line.startswith("#"):
            heading = FOLDER_HEADING.fullmatch(line)
            folder = heading.group(1) if heading else None
            continue
        cell = FIRST_CELL.match(line.strip())
        if folder is None or cell is None:
            continue
        for name in MODULE_CELL.findall(cell.group(1)):
            listed[f"{folder}/{name}"] = f"layout.md:{number}"
    return listed


def test_layout_lists_every_module():
    listed = _listed_modules()
    present = _package_modules()
    missing = sorted(present - listed.keys())
    stale = sorted(f"{path} ({listed[path]})" for path in listed.keys() - present)
    assert not missing and not stale, (
        f"docs/layout.md lacks a row for {missing}; it lists modules that are not there: {stale}"
    )


def _module_files():
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            yield ".".join(p for p in parts if p != "__init__"), path


def _docstrings(source: str):
    """The docstrings of a module, its classes and functions, and its ``#:`` comments (the
    docstrings of attributes)."""
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            doc = ast.get_docstring(node, clean=False)
            if doc:
                yield doc
    for token in tokenize.generate_tokens(io.StringIO(source).readline):
        if token.type == tokenize.COMMENT and token.string.startswith("#:"):
            yield token.string


def _longest_module(name: str):
    """The module of the longest prefix of ``name`` that is one, and the rest of ``name``."""
    parts = name.split(".")
    for end in range(len(parts), 0, -1):
        prefix = ".".join(parts[:end])
        try:
            return importlib.import_module(prefix), parts[end:]
        except ModuleNotFoundError as exc:
            if not exc.name or not (prefix == exc.name or prefix.startswith(exc.name + ".")):
                raise
    raise ModuleNotFoundError(name)


def _has(obj, attr: str) -> bool:
    """``obj.attr`` exists, or ``obj`` is a class that declares ``attr`` (a dataclass field or an
    annotated attribute with no class-level default)."""
    if hasattr(obj, attr):
        return True
    if isinstance(obj, type):
        if dataclasses.is_dataclass(obj) and attr in {f.name for f in dataclasses.fields(obj)}:
            return True
        return any(attr in vars(c).get("__annotations__", {}) for c in obj.__mro__)
    return False


def _resolves(name: str) -> bool:
    """``name`` is a module, or a module and attributes; a class or function named through a
    module that is not a package is defined in that module, not only imported there (a package
    re-exports its public names)."""
    try:
        obj, rest = _longest_module(name)
    except ImportError:
        return False
    module = obj
    for attr in rest:
        if not _has(obj, attr):
            return False
        obj = getattr(obj, attr, None)
    if rest and not hasattr(module, "__path__"):  # a plain module: its own name, not an import
        named = getattr(module, rest[0], None)
        return not callable(named) or getattr(named, "__module__", None) == module.__name__
    return True


def _dotted_names(doc: str):
    """The dotted names of the packages in ``doc``, but file names and the names of a
    recording's metadata records (``cfdata.summary``)."""
    from cfdata.format import schema

    records = {v for k, v in vars(schema).items() if k.endswith("_METADATA")}
    for name in DOTTED.findall(doc):
        if name.rsplit(".", 1)[-1] not in FILE_SUFFIXES and name not in records:
            yield name


def test_every_dotted_name_in_a_docstring_resolves():
    bad = set()
    for module, path in _module_files():
        for doc in _docstrings(path.read_text()):
            bad |= {f"{module}: {name}" for name in _dotted_names(doc) if not _resolves(name)}
    assert not bad, "docstrings name what does not exist:\n" + "\n".join(sorted(bad))


#: What a ``cli.py`` says once of the imports inside its commands.
CLI_NOTE = "Each command imports the code that does its work when it runs"


def _local_imports_without_a_reason() -> list[str]:
    """``file:line`` of each import inside a function that says nothing of why it is there: a
    comment on its line, on the line above, or above the imports it follows directly. A command
    line module says it once for all its commands (:data:`CLI_NOTE`)."""
    missing = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            text = path.read_text()
            if path.name == "cli.py" and CLI_NOTE in " ".join(text.split()):
                continue
            lines = text.splitlines()
            tree = ast.parse("\n".join(lines))
            ends: dict[int, ast.stmt] = {}
            local = []
            for fn in ast.walk(tree):
                if isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef):
                    for node in ast.walk(fn):
                        if isinstance(node, ast.Import | ast.ImportFrom):
                            local.append(node)
                            ends[node.end_lineno] = node
            for node in local:
                first = node
                while first.lineno - 1 in ends:  # the block of imports it belongs to
                    first = ends[first.lineno - 1]
                said = "#" in lines[node.lineno - 1] or "#" in lines[first.lineno - 1]
                above = lines[first.lineno - 2].strip() if first.lineno > 1 else ""
                if not (said or above.startswith("#")):
                    missing.append(f"{path.relative_to(ROOT).as_posix()}:{node.lineno}")
    return missing


def test_every_import_inside_a_function_says_why():
    """An import belongs at the top of its module unless start-up time (or a package that can
    only be imported later) keeps it in the function; then a comment says which."""
    missing = _local_imports_without_a_reason()
    assert not missing, f"function-local imports without a reason: {missing}"


#: A local import's reason that names the packages it keeps off start-up.
KEPT_OFF = re.compile(r"#\s*(.+?): imported where used, not at start-up")


def test_a_package_kept_off_start_up_is_not_imported_at_the_top_anyway():
    """A reason that names a package the module imports at its top already is not a reason."""
    wrong = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            text = path.read_text()
            top = set()
            for node in ast.parse(text).body:
                if isinstance(node, ast.Import):
                    top |= {a.name.split(".")[0] for a in node.names}
                elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                    top.add(node.module.split(".")[0])
            for n, line in enumerate(text.splitlines(), 1):
                m = KEPT_OFF.search(line)
                named = {p.strip().split(" ")[0] for p in m.group(1).split(",")} if m else set()
                if named & top:
                    wrong.append(f"{path.relative_to(ROOT)}:{n} {sorted(named & top)}")
    assert not wrong, f"reasons naming what the module imports at its top: {wrong}"
