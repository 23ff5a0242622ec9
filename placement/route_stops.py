"""Where the robot stops to observe along a route: the thesis's waypoint procedure, noise-free.

Thesis §5.4 (and ``runtime/navigation/procedure.py``): at each waypoint the robot turns in place
toward the next one, then drives the leg in segments, stopping to observe after every
``observe_every_m`` (1 m) and at the leg's end; an observation is a snapshot, a 36° turn, a
snapshot and the turn back.  Along the nominal route (the robot exactly where it should be) that
gives a fixed list of stops; the EKF scorer (:mod:`placement.scorers.ekf`) predicts the filter's
uncertainty at each.  Replanning corrections, bumps and back-offs are not modelled: they depend
on the errors the score is there to predict.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from plumbing.errors import InputError

MAX_STOPS = 100_000  # ~100 km of route at 1 m: bounds the arrays a hostile site can ask for


@dataclass(frozen=True)
class RouteStops:
    """The observation stops of a route, in driving order (``S`` of them).

    ``xy`` (S, 2) m; ``heading`` (S,) rad while arriving there; ``turn`` (S,) rad turned in
    place before the segment that ends there; ``dist`` (S,) m of that segment; ``waypoint``
    (S,) the route index a stop ends on (-1 mid-leg); ``next_heading`` (S,) the heading the
    robot leaves the stop with (the next leg's at a waypoint: a corner's lateral direction).
    """

    xy: np.ndarray
    heading: np.ndarray
    turn: np.ndarray
    dist: np.ndarray
    waypoint: np.ndarray
    next_heading: np.ndarray

    @property
    def n(self) -> int:
        return int(self.xy.shape[0])


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def route_stops(
    waypoints: np.ndarray, start_theta: float | None = None, observe_every_m: float = 1.0
) -> RouteStops:
    """The stops of the procedure along ``waypoints`` ((W, 2) m) from waypoint 0.

    ``start_theta``: the robot's heading at the start (default: toward waypoint 1).
    """
    w = np.asarray(waypoints, dtype=np.float64).reshape(-1, 2)
    if not (math.isfinite(observe_every_m) and observe_every_m > 0):
        raise ValueError(f"observe_every_m must be positive, got {observe_every_m}")
    legs = np.diff(w, axis=0)
    lengths = np.hypot(legs[:, 0], legs[:, 1])
    n_est = int(np.sum(np.ceil(lengths / observe_every_m))) if len(lengths) else 0
    if n_est > MAX_STOPS:
        raise InputError("<site>", f"the route needs {n_est} stops (limit {MAX_STOPS})", "route")
    xy, heading, turn, dist, wp = [], [], [], [], []
    cur = float(start_theta) if start_theta is not None else None
    for i, (leg, length) in enumerate(zip(legs, lengths)):
        if length < 1e-9:
            continue  # a repeated waypoint: nothing to drive
        h = math.atan2(leg[1], leg[0])
        first_turn = 0.0 if cur is None else abs(_wrap(h - cur))
        cur = h
        n_seg = max(1, int(math.ceil(length / observe_every_m - 1e-9)))
        for s in range(n_seg):
            end = min(length, (s + 1) * observe_every_m)
            seg = end - s * observe_every_m
            xy.append(w[i] + leg * (end / length))
            heading.append(h)
            turn.append(first_turn if s == 0 else 0.0)
            dist.append(seg)
            wp.append(i + 1 if s == n_seg - 1 else -1)
    heading_a = np.asarray(heading, dtype=np.float64)
    nxt = heading_a.copy()
    # at a waypoint the robot leaves along the next leg: the heading of the stop after it
    for k in range(len(wp) - 1):
        if wp[k] >= 0:
            nxt[k] = heading_a[k + 1]
    return RouteStops(
        xy=np.asarray(xy, dtype=np.float64).reshape(-1, 2),
        heading=heading_a,
        turn=np.asarray(turn, dtype=np.float64),
        dist=np.asarray(dist, dtype=np.float64),
        waypoint=np.asarray(wp, dtype=np.int64),
        next_heading=nxt,
    )


__all__ = ["MAX_STOPS", "RouteStops", "route_stops"]
