"""Find models by name: the entry-point groups ``rctag_robot.observation_models`` and
``rctag_robot.motion_models`` (``pyproject.toml``), the mechanism the scorers use too.

A plug-in that fails to import is named in one warning line on the ``runtime.localization``
logger and is left out; asking for it by name then gives one :class:`~plumbing.errors.InputError`
line that says why.
"""

from __future__ import annotations

import logging
from functools import cache
from importlib.metadata import entry_points

from plumbing.errors import InputError

OBSERVATION_GROUP = "rctag_robot.observation_models"
MOTION_GROUP = "rctag_robot.motion_models"
log = logging.getLogger("runtime.localization")


@cache
def _load(group: str) -> tuple[dict, dict]:
    found, broken = {}, {}
    for ep in entry_points(group=group):
        try:
            found[ep.name] = ep.load()
        except Exception as err:  # a broken plug-in must not take the others down
            broken[ep.name] = f"{type(err).__name__}: {err}"
            log.warning("localization: model plug-in %r (%s) failed to load: %s", ep.name,
                        ep.value, broken[ep.name])  # fmt: skip
    return found, broken


def available(group: str = OBSERVATION_GROUP) -> list[str]:
    return sorted(_load(group)[0])


def model_class(name: str, group: str = OBSERVATION_GROUP, field: str = "observation_models"):
    found, broken = _load(group)
    if name in found:
        return found[name]
    if name in broken:
        raise InputError("<filter config>", f"model {name!r} failed to load: {broken[name]}", field)
    known = ", ".join(sorted(found)) or "none (is the package installed?)"
    raise InputError("<filter config>", f"unknown model {name!r} (known: {known})", field)


def clear_cache() -> None:
    """Forget what was loaded (tests that register a throw-away plug-in)."""
    _load.cache_clear()
