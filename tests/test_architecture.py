"""ARCHITECTURE.md stays true to the tree: every path it names exists, every entry-point group it
names is one the code reads, and the README links to it."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "ARCHITECTURE.md"
SUFFIXES = (".py", ".md", ".toml", ".yaml", ".yml", ".json")


def _named_paths(text: str) -> set[str]:
    """Backticked tokens that are paths (a slash, or a file suffix), and the slashed words of
    the fenced diagrams; CAPITALISED parts are placeholders (``recordings/NAME/``)."""
    found = set()
    for token in re.findall(r"`([^`\s]+)`", text):
        if re.fullmatch(r"[\w./-]+", token) and ("/" in token or token.endswith(SUFFIXES)):
            found.add(token)
    for block in re.findall(r"```\n(.*?)```", text, flags=re.S):
        found.update(re.findall(r"(?<![\w/.-])(?:[a-z_]+/)+[\w.-]*", block))
    return {p for p in found if not re.search(r"/[A-Z]+(/|$)", p)}


def test_every_path_architecture_names_exists():
    paths = _named_paths(DOC.read_text())
    assert len(paths) > 30  # the doc names the files of each seam, not just folders
    missing = sorted(p for p in paths if not (ROOT / p).exists())
    assert not missing, missing


def test_every_entry_point_group_it_names_is_read_by_the_code():
    groups = set(re.findall(r"rctag_robot\.\w+", DOC.read_text()))
    assert len(groups) >= 7
    files = [f for pkg in ("codec", "placement", "runtime") for f in (ROOT / pkg).rglob("*.py")]
    code = "\n".join(f.read_text() for f in files)
    unread = sorted(g for g in groups if f'"{g}"' not in code)
    assert not unread, unread


def test_the_readme_links_it():
    assert "(ARCHITECTURE.md)" in (ROOT / "README.md").read_text()
