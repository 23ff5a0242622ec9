"""numba's on-disk cache, made to notice edits to the compiled functions a kernel calls from
another file.  Kernels import :func:`njit` from here instead of from numba.

numba keys a cached function by its own source file only.  A kernel that calls a compiled
function of another module keeps the callee's old machine code after an edit to that module
alone (numba's documentation, "Cache invalidation"; numba issue 1833, open since 2016).  Here
that would be silent: a ``git pull`` that changes only ``runtime/localization/vector_math.py``
would leave the cached motion kernel computing with the old ``sincos``.

:func:`install` puts :class:`DependencyAwareLocator` ahead of numba's cache locators, for the
files of the directories it watches (this repository's packages).  It is numba's own locator
(the same cache directory and file names, ``NUMBA_CACHE_DIR`` respected), with a source stamp
that also holds the content hash of every watched file whose compiled functions the kernel's
module takes, directly or through those files in turn.  The dependencies are read from the
module's globals when the kernel is decorated: its imports are done by then (they are at the
top of the file), while the functions defined further down its own file are covered by its own
stamp anyway.  A changed dependency makes numba treat the cache index as stale and compile
again, as it does for an edit to the kernel's own file.

The locator list is numba's internal ``CacheImpl._locator_classes`` (``_CacheImpl`` before
numba 0.64).  If a numba version lacks it, :func:`install` warns once and the cache behaves
as numba's; ``tests/test_kernel_cache.py`` fails on such a version.  A user who sets
``NUMBA_CACHE_LOCATOR_CLASSES`` chooses the locators, and this one is not among them.
"""

from __future__ import annotations

import hashlib
import os
import sys
import types
import warnings
from functools import cache
from pathlib import Path
from typing import Any

import numba
import numba.core.caching as _caching
from numba.core.dispatcher import Dispatcher

# This repository's packages: the files whose kernels get the dependency-aware stamp.
_PACKAGES = ("codec", "placement", "plumbing", "runtime")
_ROOTS: list[Path] = [Path(__file__).resolve().parent.parent / p for p in _PACKAGES]


def _impl_class() -> Any:  # numba's cache implementation class (internal, untyped)
    return getattr(_caching, "CacheImpl", None) or getattr(_caching, "_CacheImpl", None)


def watched(path: str | os.PathLike) -> bool:
    """True for a source file under one of the watched directories."""
    try:
        p = Path(path).resolve()
    except OSError:
        return False
    return any(p.is_relative_to(r) for r in _ROOTS)


def watch(root: str | os.PathLike) -> None:
    """Also give the kernels under ``root`` the dependency-aware stamp (tests use it)."""
    r = Path(root).resolve()
    if r not in _ROOTS:
        _ROOTS.append(r)


@cache
def _file_hash(path: str, mtime_ns: int, size: int) -> str:
    # keyed by mtime and size as well, so a file edited while the process runs is hashed again
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def _source_file(obj: object) -> str | None:
    if isinstance(obj, Dispatcher):
        return obj.py_func.__code__.co_filename
    if isinstance(obj, types.ModuleType):
        return getattr(obj, "__file__", None)
    return None


def _module_of(obj: object) -> types.ModuleType | None:
    if isinstance(obj, types.ModuleType):
        return obj
    if isinstance(obj, Dispatcher):
        return sys.modules.get(obj.py_func.__module__)
    return None


def dependency_files(module_globals: dict, own_file: str) -> list[str]:
    """The watched files, other than ``own_file``, whose compiled functions a module with
    these globals uses: those it imported, or whose module it imported, and theirs in turn."""
    own = os.path.realpath(own_file)
    found: dict[str, None] = {}
    seen_modules: set[int] = set()
    todo = [module_globals]
    while todo:
        g = todo.pop()
        for value in list(g.values()):
            path = _source_file(value)
            if path is None or not watched(path):
                continue
            mod = _module_of(value)
            if isinstance(value, types.ModuleType) and not any(
                isinstance(v, Dispatcher) for v in vars(value).values()
            ):
                continue  # a module without compiled functions is not a kernel's dependency
            real = os.path.realpath(path)
            if real != own:
                found[real] = None
            if mod is not None and id(mod) not in seen_modules:
                seen_modules.add(id(mod))
                todo.append(vars(mod))
    return sorted(found)


def _stamp_of(files: list[str]) -> tuple:
    out = []
    for f in files:
        try:
            st = os.stat(f)
            digest = _file_hash(f, st.st_mtime_ns, st.st_size)
        except OSError:
            digest = "missing"
        out.append((os.path.basename(f), digest))
    return tuple(out)


class DependencyAwareLocator:
    """numba's locator for a watched file, whose source stamp also covers the file's compiled
    dependencies (module doc)."""

    def __init__(self, inner: Any, dependencies: list[str]) -> None:
        self._inner = inner
        self.dependencies = dependencies
        # numba's cache reads these two for its warnings
        self._py_file = getattr(inner, "_py_file", "")
        self._lineno = getattr(inner, "_lineno", 0)

    def ensure_cache_path(self) -> None:
        self._inner.ensure_cache_path()

    def get_cache_path(self) -> str:
        return self._inner.get_cache_path()

    def get_source_stamp(self) -> tuple:
        return (self._inner.get_source_stamp(), _stamp_of(self.dependencies))

    def get_disambiguator(self) -> str:
        return self._inner.get_disambiguator()

    @classmethod
    def from_function(
        cls, py_func: types.FunctionType, py_file: str
    ) -> DependencyAwareLocator | None:
        if not watched(py_file):
            return None
        impl = _impl_class()
        for other in getattr(impl, "_locator_classes", ()):
            if other is cls:
                continue
            inner = other.from_function(py_func, py_file)
            if inner is not None:
                return cls(inner, dependency_files(py_func.__globals__, py_file))
        return None


_installed = False


def install() -> bool:
    """Put :class:`DependencyAwareLocator` first among numba's cache locators (once); False,
    with a warning, on a numba whose cache has no locator list."""
    global _installed
    if _installed:
        return True
    impl = _impl_class()
    classes = getattr(impl, "_locator_classes", None)
    if not isinstance(classes, list):
        warnings.warn(
            f"numba {numba.__version__}: no cache locator list; compiled kernels may keep "
            "a stale copy of a function edited in another file (plumbing/kernel_cache.py)",
            RuntimeWarning,
            stacklevel=2,
        )
        return False
    if DependencyAwareLocator not in classes:
        classes.insert(0, DependencyAwareLocator)
    _installed = True
    return True


install()
njit = numba.njit

__all__ = ["DependencyAwareLocator", "dependency_files", "install", "njit", "watch", "watched"]
