"""The declared design of a multi-site placement experiment (``robot-place experiment
--design``): sites (a bundled site, or a map plus a route made into one by
:func:`placement.site_builder.build_site`), each with its fixed ``k``; the placements to build
on every site; the filters, engines and paired seeds of the runs; the held-out test; the
scorers to correlate with the outcomes.  ``two_sites.yaml`` beside this module is the default.

Read with the project's bounded YAML reader and validated with pydantic: an unknown site kind,
placement, scorer, filter or engine is one :class:`InputError` naming the file and the field.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from plumbing.errors import InputError

DEFAULT_DESIGN = Path(__file__).with_name("two_sites.yaml")
ENGINES = ("robot-run", "fast")
SPECIAL_PLACEMENTS = ("none", "uniform", "hc-sim")
MAX_SEEDS = 1000


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class SiteDecl(_Strict):
    site: str | None = None  # a bundled site name ("ecs") or a site YAML path
    map: str | None = None  # a bundled map name or a map YAML path ...
    route: str | None = None  # ... with a bundled route name or a route CSV path
    k: int = Field(ge=1, le=500)


class HeldOut(_Strict):
    seeds: int = Field(30, ge=2, le=MAX_SEEDS)
    seed0: int = Field(5000, ge=0, le=10**9)
    filters: list[str] = ["range-bearing"]


class SimDecl(_Strict):
    filter: str = "range-bearing"
    runs: int = Field(10, ge=1, le=200)
    seed0: int = Field(1000, ge=0, le=10**9)


class HcSimDecl(_Strict):
    start: str = "uniform"
    evaluations: int = Field(40, ge=0, le=10_000)
    runs: int = Field(8, ge=1, le=200)
    seed0: int = Field(2000, ge=0, le=10**9)


class Design(_Strict):
    sites: dict[str, SiteDecl] = Field(min_length=1, max_length=20)
    placements: list[str] = Field(min_length=1, max_length=50)
    sample: float = Field(0.05, gt=0.0, le=1.0)
    optimizer_runs: int = Field(10, ge=1, le=100)
    filters: list[str] = Field(["range-bearing"], min_length=1, max_length=10)
    engines: list[Literal["robot-run", "fast"]] = Field(["robot-run"], min_length=1)
    seeds: int = Field(20, ge=1, le=MAX_SEEDS)
    held_out: HeldOut = HeldOut()
    scorers: list[str] = ["set", "thesis-count", "adjacent", "max-patch", "ekf", "sim"]
    # the scorer the goal "|ρ| with the mean waypoint error ≥ 0.8" is about (one of scorers;
    # unset: ekf, the first round's new scorer)
    goal_scorer: str | None = None
    sim: SimDecl = SimDecl()
    hc_sim: HcSimDecl = HcSimDecl()
    estimate_s: dict[str, dict[str, float]] = {}


def split_placement(name: str) -> tuple[str, str]:
    """``(algorithm, scorer)`` of a placement name (``none``/``uniform``/``hc-sim`` special)."""
    if name == "none":
        return "none", ""
    if name == "uniform":
        return "up", "set"
    if name == "hc-sim":
        return "hc-sim", "sim"
    alg, _, scorer = name.partition("-")
    return alg, scorer


def load_design(name_or_path: str | Path | None = None) -> tuple[Design, Path]:
    """The design from a YAML file (``None`` or ``two-sites``: the bundled default), checked
    (:func:`check_design`); returns it and its path."""
    from placement.validation import validate
    from plumbing.yaml_input import read_yaml

    path = DEFAULT_DESIGN if name_or_path in (None, "two-sites") else Path(name_or_path)
    design = validate(Design, read_yaml(path, "experiment design"), path)
    check_design(design, path)
    return design, path


def check_design(d: Design, src: Path) -> None:
    """Names that pydantic cannot check: sites, placements, scorers, filters."""
    from placement.algorithms import OPTIMIZERS
    from placement.bundled_maps import NAMES as MAP_NAMES
    from placement.scoring import available_scorers
    from runtime.localization.config import NAMED_CONFIGS

    for name, s in d.sites.items():
        if not name.replace("-", "").replace("_", "").isalnum() or len(name) > 40:
            raise InputError(src, "a site name is letters, digits, - and _", f"sites.{name}")
        if (s.site is None) == (s.map is None):
            raise InputError(src, "give either site or map (with route)", f"sites.{name}")
        if s.map is not None:
            if s.route is None:
                raise InputError(src, "a map needs a route", f"sites.{name}.route")
            if s.map not in MAP_NAMES and not Path(s.map).is_file():
                raise InputError(
                    src,
                    f"no bundled map {s.map!r} ({', '.join(MAP_NAMES)}) nor a file",
                    f"sites.{name}.map",
                )
        elif s.site != "ecs" and not Path(s.site).is_file():
            raise InputError(
                src, f"no bundled site {s.site!r} (ecs) nor a file", f"sites.{name}.site"
            )
    scorers = set(available_scorers())
    for i, p in enumerate(d.placements):
        if p in SPECIAL_PLACEMENTS:
            continue
        alg, scorer = split_placement(p)
        if alg not in OPTIMIZERS.names() or not scorer:
            raise InputError(
                src,
                f"unknown placement {p!r} (none, uniform, hc-sim, or ALG-SCORER with ALG one of "
                f"{', '.join(OPTIMIZERS.names())})",
                f"placements.{i}",
            )
        if scorer not in scorers or scorer == "sim":
            raise InputError(
                src, f"unknown cheap scorer {scorer!r} in placement {p!r}", f"placements.{i}"
            )
    if len(set(d.placements)) != len(d.placements):
        raise InputError(src, "a placement is listed twice", "placements")
    if "uniform" not in d.placements:
        raise InputError(src, "the held-out test needs the uniform placement", "placements")
    if "hc-sim" in d.placements and d.hc_sim.start not in d.placements:
        raise InputError(
            src, f"hc_sim.start {d.hc_sim.start!r} is not a listed placement", "hc_sim.start"
        )
    for i, s in enumerate(d.scorers):
        if s not in scorers:
            raise InputError(
                src,
                f"unknown scorer {s!r} (choose from {', '.join(sorted(scorers))})",
                f"scorers.{i}",
            )
    if d.goal_scorer is not None and d.goal_scorer not in d.scorers:
        raise InputError(
            src, f"{d.goal_scorer!r} is not one of the design's scorers", "goal_scorer"
        )
    for field, names in (
        ("filters", d.filters),
        ("held_out.filters", d.held_out.filters),
        ("sim.filter", [d.sim.filter]),
    ):
        for i, f in enumerate(names):
            if f not in NAMED_CONFIGS:
                raise InputError(
                    src,
                    f"unknown filter {f!r} (choose from {', '.join(NAMED_CONFIGS)})",
                    f"{field}.{i}" if field != "sim.filter" else field,
                )
    for i, f in enumerate(d.held_out.filters):
        if f not in d.filters:
            raise InputError(
                src, f"{f!r} is not one of the design's filters", f"held_out.filters.{i}"
            )


__all__ = ["DEFAULT_DESIGN", "Design", "ENGINES", "SiteDecl", "load_design", "split_placement"]
