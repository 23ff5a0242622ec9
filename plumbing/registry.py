"""Named extension points: one mechanism for scorers, optimizers, detector families, camera
drivers and filter models.

A :class:`Registry` is one entry-point group (``rctag_robot.scorers``, ...).  Its members come
from two lists of the same kind, :class:`importlib.metadata.EntryPoint` objects:

* the built-ins, declared by the package that owns the extension point as ``name ->
  "module:attr"`` (they work without reinstalling the package, and keep their order, e.g. the
  thesis's UP, HC, SA, CD, GH);
* the plug-ins, declared by any installed distribution under ``[project.entry-points."GROUP"]``
  in its ``pyproject.toml`` (``importlib.metadata`` reads them from its ``entry_points.txt``).

Everything is loaded on first use and kept.  A member that fails to load (its module does not
import, its attribute is missing) is named in ONE warning line on the ``rctag_robot.plugins``
logger: the group, the entry point's name, its ``module:attr`` and the exception's one-line
message.  The others go on working; asking for the broken one by name raises one
:class:`InputError` line that says why.  Nothing is swallowed silently.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Mapping
from importlib.metadata import EntryPoint, entry_points
from typing import Any, Generic, TypeVar

from plumbing.errors import InputError, one_line

log = logging.getLogger("rctag_robot.plugins")
T = TypeVar("T")


def reason(err: BaseException) -> str:
    """``Type: first line of the message``, control characters escaped: one line."""
    lines = [s for s in str(err).splitlines() if s.strip()]
    text = f"{type(err).__name__}: {lines[0]}" if lines else type(err).__name__
    return one_line(text)


class Registry(Generic[T]):
    """The members of entry-point group ``group``; ``kind`` names one in messages ("scorer").

    ``builtins`` maps name to ``"module:attr"`` in display order; installed plug-ins follow,
    sorted by name.  A plug-in with a built-in's name does not replace it (one warning line).
    """

    def __init__(self, group: str, kind: str, builtins: Mapping[str, str] | None = None) -> None:
        self.group = group
        self.kind = kind
        self.builtins: tuple[str, ...] = tuple(builtins or {})
        self._builtin_points = [EntryPoint(n, v, group) for n, v in (builtins or {}).items()]
        self._found: dict[str, T] | None = None
        self._broken: dict[str, str] = {}
        self._added: dict[str, T] = {}
        self._lock = threading.RLock()  # detector threads may ask at once: one load, one warning

    # --- loading ------------------------------------------------------------------------------
    def _points(self) -> list[EntryPoint]:
        installed = sorted(entry_points(group=self.group), key=lambda ep: ep.name)
        return [*self._builtin_points, *installed]

    def _load(self) -> dict[str, T]:
        if self._found is not None:
            return self._found
        with self._lock:
            if self._found is None:
                self._found, self._broken = self._load_all()
            return self._found

    def _load_all(self) -> tuple[dict[str, T], dict[str, str]]:
        found: dict[str, T] = {}
        broken: dict[str, str] = {}
        values: dict[str, str] = {}
        for ep in self._points():
            if ep.name in values:
                if ep.value != values[ep.name]:  # the same one listed twice is no conflict
                    taken = f"the name is taken by {values[ep.name]}"
                    self._warn(ep, "ignored", taken)
                continue
            values[ep.name] = ep.value
            try:
                found[ep.name] = ep.load()
            except Exception as err:  # a broken plug-in must not take the others down
                broken[ep.name] = reason(err)
                self._warn(ep, "failed to load", broken[ep.name])
        found.update(self._added)
        return found, broken

    def _warn(self, ep: EntryPoint, what: str, why: str) -> None:
        """The one warning line: group, kind, name, ``module:attr``, what happened and why."""
        log.warning("%s: %s plug-in %r (%s) %s: %s", self.group, self.kind, ep.name, ep.value,
                    what, why)  # fmt: skip

    def register(self, name: str, member: T) -> None:
        """Add (or replace) ``member`` under ``name`` in this process (scripts and tests; a
        distribution declares an entry point instead)."""
        self._added[name] = member
        if self._found is not None:
            self._found[name] = member
            self._broken.pop(name, None)

    def clear(self) -> None:
        """Forget what was loaded (the next use reads the entry points again)."""
        self._found, self._broken = None, {}

    # --- lookup -------------------------------------------------------------------------------
    def declared(self) -> list[str]:
        """Built-ins and installed plug-ins by name, without loading any (help texts)."""
        names = dict.fromkeys(ep.name for ep in self._points())
        return list(names) + [n for n in self._added if n not in names]

    def names(self) -> list[str]:
        """Loaded members: built-ins in their order, then plug-ins by name."""
        return list(self._load())

    def broken(self) -> dict[str, str]:
        """Members that failed to load, with the one-line reason."""
        self._load()
        return dict(self._broken)

    def __contains__(self, name: object) -> bool:
        return name in self._load()

    def problem(self, name: str) -> str | None:
        """Why ``name`` cannot be used (unknown, naming the known ones; or failed to load), or
        None when it can: the text of :meth:`get`'s error (for a config validator)."""
        found = self._load()
        if name in found:
            return None
        if name in self._broken:
            return f"{self.kind} {name!r} failed to load: {self._broken[name]}"
        known = ", ".join(found) or "none (is the package installed?)"
        return f"unknown {self.kind} {name!r} (known: {known})"

    def get(self, name: str, source: object = "<arg>", field: str | None = None) -> T:
        """The member ``name``; an :class:`InputError` saying :meth:`problem` otherwise.
        ``source`` and ``field`` say where the name came from (``field`` defaults to the kind).
        """
        problem = self.problem(name)
        if problem is not None:
            raise InputError(source, problem, field or self.kind)
        return self._load()[name]

    def items(self) -> list[tuple[str, Any]]:
        return list(self._load().items())


__all__ = ["Registry", "log", "reason"]
