"""The numba cache notices an edit to a compiled function that a kernel calls from another file
(plumbing/kernel_cache.py)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from plumbing.kernel_cache import DependencyAwareLocator, dependency_files

REPO = Path(__file__).resolve().parents[2]
PACKAGES = ("codec", "placement", "plumbing", "runtime")

CALLER = """
from numba import njit

from kc_demo.callee import f


@njit(cache=True)
def g():
    return f() + 10
"""

RUN = """
import sys
import plumbing.kernel_cache as kc
if sys.argv[1] == "watched":
    kc.watch(sys.argv[2])
sys.path.insert(0, sys.argv[2])
from kc_demo.caller import g
print(g())
"""


def _callee(value: int) -> str:
    return f"from numba import njit\n\n\n@njit(cache=True)\ndef f():\n    return {value}\n"


def _run(mode: str, root: Path, cache: Path) -> int:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=str(REPO))
    out = subprocess.run(
        [sys.executable, "-c", RUN, mode, str(root)],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    return int(out.stdout.split()[-1])


@pytest.mark.parametrize("mode", ["watched", "plain"])
def test_an_edited_callee_in_another_file_is_compiled_again(tmp_path: Path, mode: str) -> None:
    pkg = tmp_path / "src" / "kc_demo"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "caller.py").write_text(textwrap.dedent(CALLER))
    (pkg / "callee.py").write_text(_callee(1))
    cache = tmp_path / "cache"
    assert _run(mode, tmp_path / "src", cache) == 11
    assert any(cache.rglob("caller.g-*.nbi"))  # the kernel was cached...
    (pkg / "callee.py").write_text(_callee(2))  # ...then only its callee's file changes
    got = _run(mode, tmp_path / "src", cache)
    if mode == "watched":
        assert got == 12
    else:
        # numba's own cache: the stale copy this module exists for (numba issue 1833).  If a
        # numba version fixes it, this says so rather than failing.
        assert got in (11, 12)
        if got == 12:
            pytest.skip("this numba notices edits to a kernel's callees by itself")


def test_the_products_kernels_have_their_dependencies_in_their_stamp() -> None:
    from runtime.localization import motion, observation
    from runtime.simscore import sensor

    cases = [
        (motion._step, "vector_math.py"),
        (observation.marker_likelihood_kernel, "fov_table.py"),
        (sensor._read_probability_per_camera, "visibility.py"),
    ]
    for kernel, dep in cases:
        loc = kernel._cache._impl.locator
        assert isinstance(loc, DependencyAwareLocator)
        assert dep in [Path(d).name for d in loc.dependencies]
        own, deps = loc.get_source_stamp()
        assert dep in [name for name, _ in deps]


def test_dependency_files_follow_imports_transitively(tmp_path: Path) -> None:
    from runtime.localization import histogram

    names = {Path(f).name for f in dependency_files(vars(histogram), histogram.__file__)}
    # histogram imports motion's kernels, and motion takes vector_math's
    assert {"motion.py", "vector_math.py"} <= names
    assert "histogram.py" not in names


def test_every_cached_kernel_takes_njit_from_kernel_cache() -> None:
    """Static: a module that caches a kernel imports ``njit`` from plumbing.kernel_cache, so
    the locator is installed before its first kernel is decorated, whatever the import order."""
    offenders = []
    for pkg in PACKAGES:
        for path in (REPO / pkg).rglob("*.py"):
            text = path.read_text(encoding="utf-8")
            if path.name == "kernel_cache.py" or "cache=True" not in text:
                continue
            if not re.search(r"^from plumbing\.kernel_cache import .*\bnjit\b", text, re.M):
                offenders.append(str(path.relative_to(REPO)))
            if re.search(r"\bnb\.njit\b|\bnumba\.njit\b|^from numba import .*\bnjit\b", text, re.M):
                offenders.append(str(path.relative_to(REPO)) + " (numba's njit)")
    assert offenders == []
