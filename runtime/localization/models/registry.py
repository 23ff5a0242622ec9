"""Find models by name: the entry-point groups ``rctag_robot.observation_models`` and
``rctag_robot.motion_models`` (``pyproject.toml``), through :class:`plumbing.registry.Registry`,
the mechanism of every extension point (scorers, optimizers, detector families, cameras).

A plug-in that fails to import is named in one warning line and is left out; asking for it by
name then gives one :class:`~plumbing.errors.InputError` line that says why.
"""

from __future__ import annotations

from plumbing.registry import Registry

OBSERVATION_GROUP = "rctag_robot.observation_models"
MOTION_GROUP = "rctag_robot.motion_models"
REGISTRIES: dict[str, Registry[type]] = {
    OBSERVATION_GROUP: Registry(OBSERVATION_GROUP, "model"),
    MOTION_GROUP: Registry(MOTION_GROUP, "model"),
}


def available(group: str = OBSERVATION_GROUP) -> list[str]:
    return sorted(REGISTRIES[group].names())


def model_class(name: str, group: str = OBSERVATION_GROUP, field: str = "observation_models"):
    return REGISTRIES[group].get(name, "<filter config>", field)


def clear_cache() -> None:
    """Forget what was loaded (tests that register a throw-away plug-in)."""
    for registry in REGISTRIES.values():
        registry.clear()
