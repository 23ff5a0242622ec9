"""The thesis's waypoint procedure (§5.4) as pure decision logic.

:class:`Navigator` knows nothing about asyncio, devices, clocks or the filter.  It is fed the
filter's pose estimate and the result of the last action, and answers with the next action:

* :class:`Turn` (relative angle, CCW positive) and :class:`Drive` (metres, negative = back up):
  the executor carries them out and reports a :class:`MotionResult` (what odometry measured, and
  whether a bumper was pressed, which stops the motion).
* :class:`Snapshot` (grab frames from every camera and update the filter with the detections).
* :class:`Arrived` (record the error at waypoint ``i``: the true distance in simulation, the
  operator's hand measurement on hardware) and :class:`Finished` (success or failure).

The executor, live (:mod:`runtime.navigation.executor`) or in a fast closed-loop scorer, owns the
filter and must, after every motion, call ``filter.predict`` with the odometry of that motion,
call ``filter.update_bump`` when a result reports a bump, and ``filter.update_markers`` on every
Snapshot; then pass ``filter.estimate().mean`` to :meth:`Navigator.next`.

Procedure (thesis §5.4, with the choices the thesis leaves open, all in :class:`NavParams`):

1. Waypoint 0 is the start (error 0, like row 1 of Tables E.1-E.3).
2. For each next waypoint: plan from the estimate an in-place turn toward it, then a straight
   leg, cut into segments so the robot stops to observe after every ``observe_every_m`` (1 m)
   of travel.  An observation (fig. 5.3) is Snapshot 0, a 36° CCW turn, Snapshot 1, and the
   turn back.
3. On a bump: the motion stops; back off ``backoff_m`` (0.10 m, our choice), observe, replan.
   A run fails at ``max_bumps`` (10) bumps between two waypoints.
4. At the end of each leg the robot observes (``observe_at_leg_end``; the thesis stopped there
   anyway to measure) and replans; the waypoint is reached when the estimate is within
   ``fine_tolerance_m`` (0.02 m) of it.  Once it is within ``reach_tolerance_m`` (0.20 m) the
   robot makes at most ``max_corrections`` (2) more legs toward it, and accepts it after
   those, as after ``max_legs`` segments in all.  A leg shorter than ``reverse_within_m``
   (0.10 m, the bump back-off's length, so no farther than the robot already backs up
   blind: the Create's bumpers are at the front) toward a point behind the robot is driven
   backwards instead of after a half turn.

   The thesis gives no tolerance (it measured where the robot stopped).  The correction legs
   are ours: with 0.20 m and none, the robot stopped 0.03 m from the waypoint by its own
   estimate on the ECS site whatever the markers, as much as the filter's own error there
   (``python -m runtime.compare.error_parts``), so the waypoint error measured the motion
   controller as much as the placement.  With them (0.02 m) the stop is ~0.008 m off and the
   waypoint error falls from 0.038 to 0.021 m (ECS, uniform, seeds 0-9, fast engine; 0.03 m
   gave 0.011 and 0.022 m with 0.2 fewer legs per waypoint).  The cost is borne by a robot
   without markers: its estimate drifts, each correction adds turns, and on ECS it reached
   9.1 waypoints on average instead of 9.7 (seeds 0-19).  The budget of two bounds that, and
   ``max_corrections: 0`` gives the procedure before the corrections.
5. The run fails when the estimated distance to the next waypoint exceeds ``max_distance_m``
   (4 m).  Our reading of the thesis: the check runs at every replan *after* the first motion
   toward that waypoint -- waypoints can be up to 4 m apart, so checking the very first plan
   would fail a correct robot standing on the previous waypoint.
6. A non-finite estimate (a filter that diverged numerically) fails the run at once.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from dataclasses import dataclass, field


@dataclass(frozen=True)
class NavParams:
    observe_every_m: float = 1.0
    observe_turn_deg: float = 36.0
    max_bumps: int = 10
    max_distance_m: float = 4.0
    reach_tolerance_m: float = 0.20
    fine_tolerance_m: float = 0.02  # accepted at once within this; corrected within reach_...
    max_corrections: int = 2  # legs toward a waypoint once within reach_tolerance_m
    reverse_within_m: float = 0.10  # shorter legs to a point behind are driven backwards
    backoff_m: float = 0.10
    max_legs: int = 12  # straight segments toward one waypoint before accepting it as reached
    min_turn_deg: float = 1.0  # smaller heading corrections are skipped
    observe_at_start: bool = False
    observe_at_leg_end: bool = True


@dataclass(frozen=True)
class Turn:
    angle: float  # rad, relative, CCW positive
    purpose: str = "heading"  # "heading" | "observe" | "observe-back"


@dataclass(frozen=True)
class Drive:
    distance: float  # m, negative backs up
    purpose: str = "leg"  # "leg" | "backoff"


@dataclass(frozen=True)
class Snapshot:
    index: int  # 0: before the observation turn, 1: after it


@dataclass(frozen=True)
class Arrived:
    waypoint: int


@dataclass(frozen=True)
class Finished:
    ok: bool
    reason: str = ""
    waypoint: int = -1  # the waypoint being approached when the run failed


Action = Turn | Drive | Snapshot | Arrived | Finished


@dataclass(frozen=True)
class MotionResult:
    """What the executor measured for the last Turn/Drive (odometry), and any bump."""

    amount: float = 0.0  # rad for a turn, m for a drive (signed, as measured)
    bump_left: bool = False
    bump_right: bool = False

    @property
    def bumped(self) -> bool:
        return self.bump_left or self.bump_right


@dataclass
class WaypointStats:
    index: int
    bumps: int = 0
    legs: int = 0
    corrections: int = 0  # legs made once within reach_tolerance_m
    observations: int = 0
    reached: bool = False
    estimate: tuple[float, float, float] | None = None  # estimate when reached


@dataclass
class NavState:
    waypoint: int = 0  # the waypoint being approached
    legs: int = 0  # straight segments in the whole run
    bumps: int = 0  # in the whole run
    observations: int = 0
    stats: list[WaypointStats] = field(default_factory=list)
    finished: Finished | None = None


def wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class Navigator:
    """Drive through ``waypoints`` ((W, 2) metres) from waypoint 0; see the module docstring."""

    def __init__(self, waypoints, params: NavParams | None = None) -> None:
        self.waypoints = [(float(x), float(y)) for x, y in waypoints]
        if not self.waypoints:
            raise ValueError("a route needs at least one waypoint")
        self.params = params or NavParams()
        self.state = NavState(stats=[WaypointStats(i) for i in range(len(self.waypoints))])
        self._est: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._gen = self._procedure()
        self._started = False

    # -- the interface -----------------------------------------------------------------------
    def next(self, estimate, result: MotionResult | None = None) -> Action:
        """The next action, given the filter's current estimate (x, y, theta) and the result of
        the previous action (a MotionResult after Turn/Drive, None otherwise)."""
        self._est = (float(estimate[0]), float(estimate[1]), float(estimate[2]))
        if self.state.finished is not None:
            return self.state.finished
        if not self._started:
            self._started = True
            action = next(self._gen)
        else:
            action = self._gen.send(result)
        if isinstance(action, Finished):
            self.state.finished = action
        return action

    # -- the procedure -----------------------------------------------------------------------
    def _observe(self) -> Generator[Action, MotionResult | None, list[MotionResult]]:
        p = self.params
        st = self.state
        st.observations += 1
        st.stats[st.waypoint].observations += 1
        bumps = []
        yield Snapshot(0)
        turn = math.radians(p.observe_turn_deg)
        r = yield Turn(turn, "observe")
        if r is not None and r.bumped:
            bumps.append(r)
        yield Snapshot(1)
        # Turn back by what was actually turned (odometry), so the heading is restored.
        back = -(r.amount if r is not None else turn)
        r = yield Turn(back, "observe-back")
        if r is not None and r.bumped:
            bumps.append(r)
        return bumps

    def _procedure(self) -> Generator[Action, MotionResult | None, None]:
        p = self.params
        st = self.state
        st.stats[0].reached = True
        st.stats[0].estimate = self._est
        if p.observe_at_start:
            yield from self._observe()
        yield Arrived(0)
        for i in range(1, len(self.waypoints)):
            st.waypoint = i
            ws = st.stats[i]
            wx, wy = self.waypoints[i]
            since_obs = 0.0
            moved = False
            while True:
                x, y, th = self._est
                d = math.hypot(wx - x, wy - y)
                if not (math.isfinite(d) and math.isfinite(th)):
                    # A NaN estimate compares false everywhere below: it would plan a
                    # Drive(nan) and never fail.  Stop the run instead.
                    yield Finished(False, f"the pose estimate is not finite ({x}, {y}, {th})", i)
                    return
                if moved and d > p.max_distance_m:
                    yield Finished(False, f"estimated distance {d:.2f} m > {p.max_distance_m} m", i)
                    return
                if ws.legs >= p.max_legs or d <= min(p.fine_tolerance_m, p.reach_tolerance_m):
                    break
                if d <= p.reach_tolerance_m:
                    if ws.corrections >= p.max_corrections:
                        break
                    ws.corrections += 1
                turn = wrap(math.atan2(wy - y, wx - x) - th)
                sign = 1.0
                if d <= p.reverse_within_m and abs(turn) > 0.5 * math.pi:
                    turn, sign = wrap(turn - math.pi), -1.0
                bumped = None
                if abs(turn) > math.radians(p.min_turn_deg):
                    r = yield Turn(turn, "heading")
                    moved = True
                    if r is not None and r.bumped:
                        bumped = r
                if bumped is None:
                    seg = min(d, p.observe_every_m - since_obs)
                    r = yield Drive(sign * seg, "leg")
                    moved = True
                    ws.legs += 1
                    st.legs += 1
                    since_obs += abs(r.amount) if r is not None else seg
                    if r is not None and r.bumped:
                        bumped = r
                if bumped is not None:
                    # Several bumps can come from one observation turn against a wall.
                    n_bumps = 1
                    if self._count_bump(ws, n_bumps):
                        yield Finished(False, f"{p.max_bumps} bumps before waypoint {i}", i)
                        return
                    yield Drive(-p.backoff_m, "backoff")
                    extra = yield from self._observe()
                    since_obs = 0.0
                    if extra and self._count_bump(ws, len(extra)):
                        yield Finished(False, f"{p.max_bumps} bumps before waypoint {i}", i)
                        return
                    continue
                leg_end = seg >= d - 1e-9
                if since_obs >= p.observe_every_m - 1e-9 or (leg_end and p.observe_at_leg_end):
                    extra = yield from self._observe()
                    since_obs = 0.0
                    if extra:
                        if self._count_bump(ws, len(extra)):
                            yield Finished(False, f"{p.max_bumps} bumps before waypoint {i}", i)
                            return
                        yield Drive(-p.backoff_m, "backoff")
            ws.reached = True
            ws.estimate = self._est
            yield Arrived(i)
        yield Finished(True, "all waypoints reached", len(self.waypoints) - 1)

    def _count_bump(self, ws: WaypointStats, n: int) -> bool:
        ws.bumps += n
        self.state.bumps += n
        return ws.bumps >= self.params.max_bumps
