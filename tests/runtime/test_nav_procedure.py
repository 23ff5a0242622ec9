"""The waypoint procedure's decision logic (runtime.navigation.procedure), without devices.

A tiny kinematic world executes the actions exactly (or with a scripted bump), so these tests
check the procedure of thesis §5.4 itself: the turn-then-leg plan, the 1 m observation rule,
the observation sequence of fig. 5.3, bump handling and the two failure rules.
"""

import math

import pytest

from runtime.navigation.procedure import (
    Arrived,
    Drive,
    Finished,
    MotionResult,
    Navigator,
    NavParams,
    Snapshot,
    Turn,
)


class World:
    """Perfect odometry and a perfect estimate; optional bumps at given drive counts."""

    def __init__(self, pose=(0.0, 0.0, 0.0), bump_on_drives=(), wall_x=None):
        self.x, self.y, self.th = pose
        self.bump_on = set(bump_on_drives)
        self.drives = 0
        self.wall_x = wall_x  # a wall at this x: forward drives stop there with a bump

    def execute(self, a):
        if isinstance(a, Turn):
            self.th += a.angle
            return MotionResult(a.angle)
        if isinstance(a, Drive):
            self.drives += 1
            d = a.distance
            if a.distance > 0 and self.drives in self.bump_on:
                d = a.distance / 2
                self._move(d)
                return MotionResult(d, True, False)
            if self.wall_x is not None and a.distance > 0:
                room = (self.wall_x - self.x) / max(1e-9, math.cos(self.th))
                if room < d:
                    self._move(max(0.0, room))
                    return MotionResult(max(0.0, room), True, True)
            self._move(d)
            return MotionResult(d)
        return None

    def _move(self, d):
        self.x += d * math.cos(self.th)
        self.y += d * math.sin(self.th)

    @property
    def pose(self):
        return (self.x, self.y, self.th)


def run(nav, world, limit=10_000):
    actions = []
    result = None
    for _ in range(limit):
        a = nav.next(world.pose, result)
        actions.append(a)
        if isinstance(a, Finished):
            return actions
        result = world.execute(a)
    raise AssertionError("the navigator never finished")


def test_reaches_every_waypoint_with_an_observation_each_metre():
    wps = [(0.0, 0.0), (2.5, 0.0), (2.5, 3.0)]
    nav = Navigator(wps)
    w = World()
    acts = run(nav, w)
    assert acts[-1] == Finished(True, "all waypoints reached", 2)
    assert [a.waypoint for a in acts if isinstance(a, Arrived)] == [0, 1, 2]
    legs = [a.distance for a in acts if isinstance(a, Drive) and a.purpose == "leg"]
    # 2.5 m -> 1 + 1 + 0.5; 3 m -> 1 + 1 + 1: never more than 1 m between observations
    assert legs == pytest.approx([1.0, 1.0, 0.5, 1.0, 1.0, 1.0])
    assert math.hypot(w.x - 2.5, w.y - 3.0) < 1e-9
    # one observation after every segment (end of leg included)
    assert nav.state.observations == 6


def test_observation_is_snapshot_turn_36_ccw_snapshot_turn_back():
    nav = Navigator([(0.0, 0.0), (1.0, 0.0)])
    acts = run(nav, World())
    i = next(k for k, a in enumerate(acts) if isinstance(a, Snapshot))
    seq = acts[i : i + 4]
    assert seq[0] == Snapshot(0)
    assert isinstance(seq[1], Turn) and seq[1].angle == pytest.approx(math.radians(36.0))
    assert seq[1].purpose == "observe"
    assert seq[2] == Snapshot(1)
    assert isinstance(seq[3], Turn) and seq[3].angle == pytest.approx(-math.radians(36.0))


def test_plans_the_turn_from_the_estimate():
    nav = Navigator([(0.0, 0.0), (0.0, 2.0)])
    a = [x for x in run(nav, World(pose=(0.0, 0.0, 0.0))) if isinstance(x, Turn)][0]
    assert a.purpose == "heading" and a.angle == pytest.approx(math.pi / 2)


def test_bump_backs_off_observes_and_replans():
    nav = Navigator([(0.0, 0.0), (3.0, 0.0)], NavParams(backoff_m=0.1))
    acts = run(nav, World(bump_on_drives={1}))
    i = next(k for k, a in enumerate(acts) if isinstance(a, Drive) and a.purpose == "leg")
    assert acts[i + 1] == Drive(-0.1, "backoff")
    assert acts[i + 2] == Snapshot(0)
    assert nav.state.stats[1].bumps == 1
    assert acts[-1].ok


def test_ten_bumps_between_two_waypoints_fail_the_run():
    nav = Navigator([(0.0, 0.0), (3.0, 0.0)])
    acts = run(nav, World(wall_x=1.5))
    assert acts[-1].ok is False and "10 bumps" in acts[-1].reason
    assert nav.state.stats[1].bumps == 10


def test_estimate_farther_than_4m_from_the_next_waypoint_fails():
    nav = Navigator([(0.0, 0.0), (3.0, 0.0)])
    result = None
    est = (0.0, 0.0, 0.0)
    a = nav.next(est, result)  # Arrived(0)
    a = nav.next(est, None)  # the first plan may be ~4 m: no failure yet
    assert isinstance(a, Drive)
    # the filter now believes the robot went the wrong way
    a = nav.next((-1.5, 0.0, math.pi), MotionResult(1.0))
    while not isinstance(a, Finished):
        a = nav.next((-1.5, 0.0, math.pi), MotionResult(0.0) if isinstance(a, Turn) else None)
    assert a.ok is False and "4" in a.reason and a.waypoint == 1


def test_first_plan_of_a_4m_leg_does_not_fail():
    nav = Navigator([(0.0, 0.0), (4.2, 0.0)])
    acts = run(nav, World())
    assert acts[-1].ok


def test_a_non_finite_estimate_fails_the_run_instead_of_driving_nan_metres():
    for bad in ((math.nan, 0.0, 0.0), (0.0, 0.0, math.inf)):
        nav = Navigator([(0.0, 0.0), (3.0, 0.0)])
        assert isinstance(nav.next((0.0, 0.0, 0.0)), Arrived)
        out = nav.next(bad)
        assert isinstance(out, Finished) and not out.ok and "not finite" in out.reason
        assert out.waypoint == 1


class MissWorld(World):
    """Drives of a leg end ``miss`` metres past (positive) or short of the commanded distance
    (only the first leg's with ``once``); drives shorter than ``deadband`` do not move."""

    def __init__(self, miss=0.0, deadband=0.0, once=False, **kw):
        super().__init__(**kw)
        self.miss, self.deadband, self.once = miss, deadband, once

    def execute(self, a):
        if isinstance(a, Drive) and a.purpose == "leg":
            self.drives += 1
            if abs(a.distance) < self.deadband:
                return MotionResult(0.0)
            d = a.distance + math.copysign(1.0, a.distance) * self.miss
            if self.once:
                self.miss = 0.0
            self._move(d)
            return MotionResult(d)
        return super().execute(a)


def legs_to(acts, waypoint):
    out, current = [], 0
    for a in acts:
        if isinstance(a, Arrived):
            current = a.waypoint + 1
        elif isinstance(a, Drive) and a.purpose == "leg" and current == waypoint:
            out.append(a)
    return out


def test_a_short_leg_gets_a_correction_that_ends_within_the_fine_tolerance():
    w = MissWorld(miss=-0.05, once=True)  # the leg stops 5 cm short
    nav = Navigator([(0.0, 0.0), (0.5, 0.0)], NavParams(fine_tolerance_m=0.02))
    acts = run(nav, w)
    assert acts[-1].ok
    legs = legs_to(acts, 1)
    assert [round(a.distance, 3) for a in legs] == [0.5, 0.05]  # the leg, then the correction
    assert nav.state.stats[1].corrections == 1
    assert math.hypot(w.x - 0.5, w.y) < 1e-9
    # the correction leg ends with an observation like every leg
    i = acts.index(legs[1])
    assert isinstance(acts[i + 1], Snapshot)
    # with the procedure before the corrections, the 5 cm is accepted
    w0 = MissWorld(miss=-0.05)
    acts0 = run(Navigator([(0.0, 0.0), (0.5, 0.0)], NavParams(max_corrections=0)), w0)
    assert [round(a.distance, 3) for a in legs_to(acts0, 1)] == [0.5]
    assert math.hypot(w0.x - 0.5, w0.y) == pytest.approx(0.05)


def test_an_overshoot_is_corrected_backwards_without_a_half_turn():
    w = MissWorld(miss=0.04, once=True)  # the leg ends 4 cm past
    acts = run(Navigator([(0.0, 0.0), (0.5, 0.0)], NavParams(fine_tolerance_m=0.02)), w)
    legs = legs_to(acts, 1)
    assert [round(a.distance, 3) for a in legs] == [0.5, -0.04]
    heading_turns = [a for a in acts if isinstance(a, Turn) and a.purpose == "heading"]
    assert heading_turns == []  # straight ahead, then straight back: no turn at all
    assert math.hypot(w.x - 0.5, w.y) < 1e-9
    # past reverse_within_m the robot turns round instead
    w2 = MissWorld(miss=0.04, once=True)
    acts2 = run(Navigator([(0.0, 0.0), (0.5, 0.0)], NavParams(reverse_within_m=0.0)), w2)
    assert all(a.distance > 0 for a in legs_to(acts2, 1))
    assert any(isinstance(a, Turn) and a.purpose == "heading" for a in acts2)


def test_corrections_stop_after_their_budget():
    # a robot that cannot make short moves: the correction never gets closer
    w = MissWorld(miss=-0.06, deadband=0.1)
    acts = run(Navigator([(0.0, 0.0), (1.0, 0.0)], NavParams(max_corrections=2)), w)
    assert acts[-1].ok
    assert [round(a.distance, 3) for a in legs_to(acts, 1)] == [1.0, 0.06, 0.06]
    w3 = MissWorld(miss=-0.06, deadband=0.1)
    acts3 = run(Navigator([(0.0, 0.0), (1.0, 0.0)], NavParams(max_corrections=3)), w3)
    assert len(legs_to(acts3, 1)) == 4
