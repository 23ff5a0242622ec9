"""The type check: mypy on the packages' public API, with the scope and per-module strictness
of ``[tool.mypy]`` in ``pyproject.toml`` (plumbing and the registries strictly; codec and
placement without the modules still listed in ``exclude``).  Its cache is mypy's default
``.mypy_cache`` at the repository root, so a rerun takes about a second; a cold one some 15 s
of CPU.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _mypy(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "mypy", "--config-file", str(ROOT / "pyproject.toml"), *args],
        cwd=ROOT, capture_output=True, text=True, timeout=600,
    )  # fmt: skip


def test_the_public_api_type_checks():
    done = _mypy()
    assert done.returncode == 0, done.stdout + done.stderr
    assert "Success: no issues found" in done.stdout


def test_a_type_error_fails_the_check(tmp_path):
    """The same command and configuration on a module with one wrong call: mypy reports it and
    exits 1 (so the check above can fail)."""
    bad = tmp_path / "wrong_call.py"
    bad.write_text(
        "from plumbing.registry import Registry\n\n"
        "scorers: Registry[int] = Registry('rctag_robot.scorers', 'scorer')\n"
        "scorers.get(3)\n"
    )
    done = _mypy(str(bad))
    assert done.returncode == 1, done.stdout + done.stderr
    assert 'wrong_call.py:4: error: Argument 1 to "get" of "Registry"' in done.stdout
