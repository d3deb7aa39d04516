"""The docs' own check: every command line in a code block of the README and the docs pages
names a real command of its tool and only options that command has, and every link to a page of
the repository leads to a file. (What the commands do is what the rest of the suite tests.)"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
TOOLS = ("cfdata", "cfmodels", "cftrain")


def _command_lines():
    for page in PAGES:
        block, fenced = False, False  # inside a code block; one other than ```text
        for number, line in enumerate(page.read_text().splitlines(), 1):
            if line.lstrip().startswith("```"):
                block = not block
                fenced = block and line.strip() != "```text"
                continue
            words = line.split("#", 1)[0].split()
            words = [w.removeprefix(".venv/bin/") for w in words]
            while words and (words[0] == "$" or re.fullmatch(r"[A-Z_]+=\S*", words[0])):
                words = words[1:]
            if fenced and words and words[0] in TOOLS:
                yield pytest.param(words, id=f"{page.name}:{number}")


def _group(tool: str):
    import importlib

    import typer

    return typer.main.get_command(importlib.import_module(f"{tool}.cli").app)


@pytest.mark.parametrize("words", list(_command_lines()))
def test_a_documented_command_has_every_option_it_shows(words):
    group = _group(words[0])
    assert len(words) > 1, words
    name = words[1]
    if name.startswith("--"):  # a tool-level option (--version, --help)
        assert name in {o for p in group.params for o in p.opts} | {"--help"}, words
        return
    assert name in group.commands, f"{words[0]} has no command {name!r}"
    command = group.commands[name]
    known = {o for p in command.params for o in (*p.opts, *p.secondary_opts)} | {"--help"}
    for word in words[2:]:
        for flag in re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", word):
            assert flag in known, f"`{' '.join(words)}`: {name} has no option {flag}"


def test_there_are_documented_commands_to_check():
    assert len(list(_command_lines())) >= 30


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_link_to_a_file_of_the_repository_leads_to_one(page):
    missing = []
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text()):
        if "://" in target or target.startswith("mailto:"):
            continue
        if not (page.parent / target).exists():
            missing.append(target)
    assert not missing, missing


@pytest.mark.parametrize("path", sorted((ROOT / "docs" / "sweeps").glob("*.toml")), ids=str)
def test_every_documented_sweep_loads(path):
    from cftrain.sweeps.config import load

    config = load(path)
    assert config.trials and all(t.config.steps > 0 for t in config.trials)
