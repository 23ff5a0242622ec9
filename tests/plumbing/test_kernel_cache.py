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
from kc_demo import limits


@njit(cache=True)
def g():
    return f() + limits.OFFSET
"""

RUN = """
import sys
import plumbing.kernel_cache as kc
kc.watch(sys.argv[1])
sys.path.insert(0, sys.argv[1])
from kc_demo.caller import g
print(g())
"""


def _run(root: Path, cache: Path) -> int:
    env = dict(
        os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=str(REPO), PYTHONDONTWRITEBYTECODE="1"
    )
    out = subprocess.run(
        [sys.executable, "-c", RUN, str(root)],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    return int(out.stdout.split()[-1])


@pytest.mark.parametrize(
    ("edited", "text", "expected"),
    [
        (
            "callee.py",
            "from numba import njit\n\n\n@njit(cache=True)\ndef f():\n    return 22\n",
            32,
        ),
        # a constant: numba freezes it into the kernel's machine code (a module of no kernels)
        ("limits.py", "OFFSET = 1000\n", 1001),
    ],
)
def test_an_edit_in_another_file_compiles_the_kernel_again(
    tmp_path: Path, edited: str, text: str, expected: int
) -> None:
    """numba's own cache keeps the kernel's first machine code here (11, then 11 again; the
    module's reason to exist); with the watched root it is compiled again."""
    pkg = tmp_path / "src" / "kc_demo"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "caller.py").write_text(textwrap.dedent(CALLER))
    (pkg / "callee.py").write_text(
        "from numba import njit\n\n\n@njit(cache=True)\ndef f():\n    return 1\n"
    )
    (pkg / "limits.py").write_text("OFFSET = 10\n")
    cache = tmp_path / "cache"
    assert _run(tmp_path / "src", cache) == 11
    assert any(cache.rglob("caller.g-*.nbi"))  # the kernel was cached...
    (pkg / edited).write_text(text)  # ...then only another file changes
    assert _run(tmp_path / "src", cache) == expected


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


def test_dependency_files_follow_imports_transitively() -> None:
    from runtime.localization import histogram
    from runtime.sim import gyro_emulator

    names = {Path(f).name for f in dependency_files(histogram.__file__, histogram.__name__)}
    # histogram imports motion's kernels, and motion takes vector_math's
    assert {"motion.py", "vector_math.py"} <= names
    assert "histogram.py" not in names and "kernel_cache.py" not in names
    # the gyro kernel's constants (SEQ_MODULO, T_US_MODULO) come from a module of no kernels
    gyro = dependency_files(gyro_emulator.__file__, gyro_emulator.__name__)
    assert "gyro_line.py" in {Path(f).name for f in gyro}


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
            if re.search(
                r"\bnb\.n?jit\b|\bnumba\.n?jit\b|^from numba import .*\bn?jit\b", text, re.M
            ):
                offenders.append(str(path.relative_to(REPO)) + " (numba's njit)")
    assert offenders == []
