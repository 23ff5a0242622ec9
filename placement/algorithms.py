"""The optimizers' registry: algorithm names to ``run`` functions (thesis §4.1), light to import.

The thesis's five come first, in its order (the sweep's columns); then the plug-ins of the
entry-point group ``rctag_robot.optimizers`` (:class:`plumbing.registry.Registry`).  Each
member is a ``run(job, **params) -> RunResult``: ``job`` (:class:`placement.optimizers.Job`)
holds the problem, ``k``, the seed, the scorer and the progress callback, and makes the
:class:`placement.optimizers.Run` that counts the evaluations; the keyword parameters are the
algorithm's ``--param`` names.  :func:`placement.optimizers.optimize` runs one by name.

This module imports no optimizer: ``robot-place --help`` and the argument checks stay fast, and
a member's module is imported when the registry is first asked for names.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from plumbing.registry import Registry

ENTRY_POINT_GROUP = "rctag_robot.optimizers"

OPTIMIZERS: Registry[Callable[..., Any]] = Registry(
    ENTRY_POINT_GROUP,
    "algorithm",
    {
        "up": "placement.optimizers.up:run",
        "hc": "placement.optimizers.hc:run",
        "sa": "placement.optimizers.sa:run",
        "cd": "placement.optimizers.cd:run",
        "gh": "placement.optimizers.gh:run",
    },
)
# The thesis's optimizers (§4.1): what a sweep compares and what the help text lists.
ALGORITHMS: tuple[str, ...] = OPTIMIZERS.builtins


def algorithms() -> list[str]:
    """Every optimizer that loaded: the thesis's five, then the plug-ins by name."""
    return OPTIMIZERS.names()


__all__ = ["ALGORITHMS", "ENTRY_POINT_GROUP", "OPTIMIZERS", "algorithms"]
