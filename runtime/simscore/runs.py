"""Batches of closed-loop runs for one placement, the unit of work sent to an executor.

:func:`run_batch` is a top-level function of plain, picklable arguments (the site and marker
tuples), so local worker processes and Dask workers run it alike.  Each worker keeps the last
placement's filter and sensor (building the filter's marker rasters costs ~0.4 s): the runs of
a batch, and the next batch of the same placement, reuse them, re-seeding the filter's
generator and resetting it for every run — the same as building it anew with that seed.
"""

from __future__ import annotations

import numpy as np

_CACHE: dict = {}


def _setup(site, markers: tuple, filter_config, rig_key):
    from placement.placement_file import Marker
    from runtime.localization import make_filter
    from runtime.robot_config import default_robot_config
    from runtime.simscore.sensor import FastSensor

    key = (id(site), markers, repr(filter_config), rig_key)
    hit = _CACHE.get("entry")
    if hit is not None and hit[0] == key:
        return hit[1]
    ms = [Marker(int(i), float(x), float(y), float(t)) for i, x, y, t in markers]
    rig = default_robot_config().rig()
    filt = make_filter(filter_config, site, ms, seed=0)
    sensor = FastSensor(site, ms, rig)
    _CACHE["entry"] = (key, (filt, sensor, rig))
    return filt, sensor, rig


def run_batch(
    site,
    markers: tuple,
    seeds: list[int],
    filter_config=None,
    options: dict | None = None,
    poses: bool = False,
) -> list[dict]:
    """Closed-loop runs of the waypoint procedure, one per seed; their results as dicts
    (``poses``: with each waypoint's estimate and truth, :meth:`SimRunResult.to_dict`)."""
    from runtime.localization.config import DEFAULT_FILTER
    from runtime.simscore.closed_loop import simulate_run

    opts = dict(options or {})
    if filter_config is None:  # robot-run's default filter
        filter_config = DEFAULT_FILTER
    filt, sensor, rig = _setup(site, tuple(markers), filter_config, "thesis")
    out = []
    for s in seeds:
        if hasattr(filt, "rng"):
            # what make_filter(..., seed=s) would draw from (ParticleFilter seeds SFC64)
            filt.rng = np.random.Generator(np.random.SFC64(int(s)))
        filt.reset(site.start)
        r = simulate_run(site, filt, sensor, rig, int(s), **opts)
        d = r.to_dict(poses)
        d["seed"] = int(s)
        out.append(d)
    return out


def markers_tuple(markers) -> tuple:
    return tuple((int(m.id), float(m.x), float(m.y), float(m.theta)) for m in markers)
