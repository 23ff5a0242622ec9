"""numba's on-disk cache, made to notice edits to the compiled functions a kernel calls from
another file.  Kernels import :func:`njit` from here instead of from numba.

numba keys a cached function by its own source file only.  A kernel that calls a compiled
function of another module keeps the callee's old machine code after an edit to that module
alone (numba's documentation, "Cache invalidation"; numba issue 1833, open since 2016).  Here
that would be silent: a ``git pull`` that changes only ``runtime/localization/vector_math.py``
would leave the cached motion kernel computing with the old ``sincos``.

:func:`install` puts :class:`DependencyAwareLocator` ahead of numba's cache locators, for the
files of this repository's packages.  It is numba's own locator (the same cache directory and
file names, ``NUMBA_CACHE_DIR`` respected), with a source stamp that also holds the content
hash of every file of ours the kernel's module imports, and of the files those import in turn
where they are compiled modules themselves (:func:`dependency_files`).  The imports are read
from the source, so constants (which numba freezes into the machine code), intrinsics and
overloads count as well as compiled functions.  A changed dependency makes numba treat the
cache index as stale and compile again, as it does for an edit to the kernel's own file.

The locator list is numba's internal ``CacheImpl._locator_classes`` (``_CacheImpl`` in some
older versions).  If a numba version lacks it, :func:`install` warns once and the cache
behaves as numba's; ``tests/plumbing/test_kernel_cache.py`` fails on such a version.  A user
who sets ``NUMBA_CACHE_LOCATOR_CLASSES`` chooses the locators, and this one is not among them.
"""

from __future__ import annotations

import ast
import hashlib
import importlib.util
import os
import types
import warnings
from functools import cache
from pathlib import Path
from typing import Any

import numba
import numba.core.caching as _caching

# This repository's packages: the files whose kernels get the dependency-aware stamp.
_REPO = Path(__file__).resolve().parent.parent
_PACKAGES = ("codec", "placement", "plumbing", "runtime")
_EXTRA: list[Path] = []  # more import roots, each watched whole (watch())
_SELF = str(Path(__file__).resolve())


def _impl_class() -> Any:  # numba's cache implementation class (internal, untyped)
    return getattr(_caching, "CacheImpl", None) or getattr(_caching, "_CacheImpl", None)


def watched(path: str | os.PathLike) -> bool:
    """True for a source file of this repository's packages or under a :func:`watch`-ed root."""
    try:
        p = Path(path).resolve()
    except OSError:
        return False
    return any(p.is_relative_to(_REPO / pkg) for pkg in _PACKAGES) or any(
        p.is_relative_to(r) for r in _EXTRA
    )


def watch(root: str | os.PathLike) -> None:
    """Also watch the modules under the import root ``root`` (a ``sys.path`` entry; tests)."""
    r = Path(root).resolve()
    if r not in _EXTRA:
        _EXTRA.append(r)


@cache
def _file_hash(path: str, mtime_ns: int, size: int) -> str:
    # keyed by mtime and size as well, so a file edited while the process runs is hashed again
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def _module_file(name: str) -> str | None:
    """The watched source file of the module ``name``, if there is one."""
    parts = name.split(".")
    if not all(parts):
        return None
    for base in (_REPO, *_EXTRA):
        for cand in (
            base.joinpath(*parts[:-1], parts[-1] + ".py"),
            base.joinpath(*parts, "__init__.py"),
        ):
            if cand.is_file() and watched(cand):
                return str(cand.resolve())
    return None


@cache
def _imports(path: str, module: str, mtime_ns: int, size: int) -> tuple[tuple[str, ...], bool]:
    """(the absolute names a source file imports, and the submodules it may import by
    ``from pkg import name``; whether it imports numba or this module: a compiled module)."""
    try:
        tree = ast.parse(Path(path).read_bytes(), filename=path)
    except (OSError, SyntaxError, ValueError):
        return (), False
    package = module if Path(path).name == "__init__.py" else module.rpartition(".")[0]
    names: list[str] = []
    for node in ast.walk(tree):  # every import, wherever it is in the file
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                try:
                    base = importlib.util.resolve_name("." * node.level + base, package)
                except (ImportError, ValueError):
                    continue
            names.append(base)
            names += [f"{base}.{a.name}" for a in node.names if a.name != "*"]
    compiled = any(
        n == "numba" or n.startswith("numba.") or n.startswith("plumbing.kernel_cache")
        for n in names
    )
    return tuple(dict.fromkeys(names)), compiled


def _imports_of(path: str, module: str) -> tuple[tuple[str, ...], bool]:
    try:
        st = os.stat(path)
    except OSError:
        return (), False
    return _imports(path, module, st.st_mtime_ns, st.st_size)


def dependency_files(own_file: str, module: str) -> list[str]:
    """The watched files a kernel of ``module`` (source ``own_file``) may take compiled code
    or constants from: every watched module its file imports, and, for those that are
    compiled modules themselves (they import numba or this module), theirs in turn.

    Read from the source (every import statement, wherever it is), not from the module's
    globals: a constant (``from m import K``, ``m.K``) is frozen into the machine code as
    surely as a function is, and an ``@intrinsic`` or ``@overload`` is no ``Dispatcher``."""
    own = os.path.realpath(own_file)
    found: dict[str, None] = {}
    seen = {own, _SELF}
    todo = [(own, module)]
    while todo:
        path, mod = todo.pop()
        for name in _imports_of(path, mod)[0]:
            f = _module_file(name)
            if f is None or f in seen:
                continue
            seen.add(f)
            found[f] = None
            if _imports_of(f, name)[1]:
                todo.append((f, name))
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
                return cls(inner, dependency_files(py_file, py_func.__module__))
        return None


def install() -> bool:
    """Put :class:`DependencyAwareLocator` first among numba's cache locators (once); False,
    with a warning, on a numba whose cache has no locator list."""
    classes = getattr(_impl_class(), "_locator_classes", None)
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
    return True


install()
njit = numba.njit

__all__ = ["DependencyAwareLocator", "dependency_files", "install", "njit", "watch", "watched"]
