"""The README as a user reads it: short, and every command, option and path it names exists."""
import argparse
import re
from pathlib import Path

from porosph import cli

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def _parser():
    parser = argparse.ArgumentParser(prog="porosph")
    sub = parser.add_subparsers()
    cli._add_run(sub)
    cli._add_pipeline(sub)
    return sub.choices


def test_the_readme_is_a_short_guide():
    # what, two commands, CLI, API, layout, re-running; results live in the book
    assert len(README.encode()) <= 8192


def test_every_command_line_the_readme_shows_parses():
    commands = _parser()
    shown = re.findall(r"^porosph (\S+)(.*)$", README, re.M)
    assert {name for name, _ in shown} == set(commands)
    for name, rest in shown:
        opts = {o for a in commands[name]._actions for o in a.option_strings}
        named = set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", rest))
        assert named <= opts, (name, named - opts)


def test_every_option_the_readme_names_exists():
    known = {o for p in _parser().values() for a in p._actions for o in a.option_strings}
    named = set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", README))
    assert named - known == set()


def test_every_path_of_the_layout_table_exists():
    rows = re.findall(r"^\| (`[^|]+`) \|", README, re.M)
    assert len(rows) >= 10
    for cell in rows:
        first, *rest = re.findall(r"`([^`]+)`", cell)
        base = first[:first.rfind("/", 0, len(first) - 1) + 1]  # the others sit beside it
        for path in [first, *(base + p for p in rest)]:
            assert (ROOT / path).exists(), path


def test_every_api_name_the_readme_uses_exists():
    import importlib

    import porosph
    from porosph import replication as rp
    for prefix, mod in (("porosph", porosph), ("rp", rp)):
        names = set(re.findall(rf"(?<![\w.]){prefix}\.(\w+)", README))
        assert names, prefix
        assert {n for n in names if not hasattr(mod, n)} == set(), prefix
    for mod, name in re.findall(r"^from (porosph[\w.]*) import (\w+)", README, re.M):
        assert hasattr(importlib.import_module(mod), name), (mod, name)
