"""``robot-place compare`` as a library call: group runs by placement and write the report
(every scorer's value, waypoints reached, errors, bumps per leg, failures, figs. 5.5/5.6 and
the scorer-outcome correlation; :mod:`runtime.compare.report`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from plumbing.errors import InputError
from runtime.compare.options import CompareOptions

BUNDLED = ("none", "uniform", "cd", "gh")


@dataclass(frozen=True)
class Comparison:
    report: dict  # the report's JSON (with ``files``: where it was written)
    groups: dict[str, list[dict]]  # run rows by placement label
    sites: dict[str, str]  # placement label -> its site's identity (:func:`site_key`)


def site_key(site) -> str:
    """A site's identity: its name, map cells and route (two sites named alike can differ)."""
    import hashlib

    import numpy as np

    h = hashlib.sha1(str(site.name).encode())
    h.update(np.ascontiguousarray(site.map.state).tobytes())
    h.update(np.asarray(site.waypoints, dtype=float).round(3).tobytes())
    return f"{site.name} ({h.hexdigest()[:8]})"


def check_same_site(placements: dict, allow_mixed: bool) -> dict[str, str]:
    """Each placement's site; one line of error when they differ and mixing is not allowed:
    scores and outcomes on different floors do not compare."""
    sites = {lab: site_key(pl.site) for lab, pl in placements.items()}
    if len(set(sites.values())) > 1 and not allow_mixed:
        listing = ", ".join(f"{lab}: {key}" for lab, key in sites.items())
        raise InputError(
            "<arg>",
            f"placements from different sites ({listing}); pass --allow-mixed-sites to compare "
            "them anyway",
            "compare",
        )
    return sites


def compare(opts: CompareOptions, progress: Callable[[str], None]) -> Comparison:
    """Run (or read) the runs of ``opts``, and write the report into ``opts.output``."""
    from runtime.compare.report import compute, write_report
    from runtime.compare.runs import load_placements, recorded_runs, simulated_runs

    opts.check()
    names = opts.placements or ([f"{b}.yaml" for b in BUNDLED[:3]] if opts.simulate else [])
    placements = load_placements(names)
    if opts.simulate is None:
        # label recordings by the bundled placements they match, then by opts.placements
        known = load_placements([f"{b}.yaml" for b in BUNDLED])
        placements = {**known, **placements}
        groups = recorded_runs(opts.recordings, placements, opts.force)
    else:
        check_same_site(placements, opts.allow_mixed_sites)  # before any run is made
        groups = simulated_runs(opts.simulation(), placements, opts.output, progress)
    placements = {lab: placements[lab] for lab in groups}
    sites = check_same_site(placements, opts.allow_mixed_sites)
    rep = compute(
        groups,
        placements,
        opts.sim_runs,
        workers=opts.workers,
        progress=progress,
        route_limit=opts.waypoints,
    )
    return Comparison(write_report(rep, opts.output), groups, sites)


__all__ = ["BUNDLED", "Comparison", "CompareOptions", "check_same_site", "compare", "site_key"]
