"""World physics: walls stop the disk robot, bumpers report the side, same seed same world."""

import math

import numpy as np
import pytest

from placement.occupancy import OCCUPIED, OccupancyMap
from placement.site import MarkerModel, Site
from runtime.sim.config import SimConfig
from runtime.sim.default_world import corridor_site
from runtime.sim.robot import SimRobot
from runtime.sim.sync_client import Lockstep
from runtime.sim.world import World


def box_site(size_m: float = 4.0, res: float = 0.05) -> Site:
    n = int(size_m / res)
    free = np.zeros((n, n), dtype=bool)
    free[2:-2, 2:-2] = True
    occ = OccupancyMap.from_free_mask(free, res)
    c = size_m / 2
    return Site("box", occ, np.array([[c, c]]), (c, c, 0.0), MarkerModel())


def world_at(site, pose, **cfg):
    config = SimConfig()
    config.start_heading_sigma_deg = 0.0
    for k, v in cfg.items():
        setattr(config.wheels, k, v)
    return World(site.map, pose, config, np.random.default_rng(0))


def test_never_passes_through_walls_at_any_heading():
    site = box_site()
    for heading_deg in (0, 30, 75, 135, 200, 260, 315):
        w = world_at(site, (2.0, 2.0, math.radians(heading_deg)))
        w.set_wheel_command(0.5, 0.5)
        for _ in range(int(6.0 / 0.005)):
            w.step(0.005)
            assert w.nearest_solid(w.x, w.y).distance >= w.radius - 1e-9
        # it got to the wall and is pressed against it
        assert w.nearest_solid(w.x, w.y).distance < w.radius + 0.004
        assert w.blocked


@pytest.mark.parametrize(
    "heading_deg, speed, expect",
    [
        (0.0, 0.3, (True, True)),  # wall straight ahead: both switches
        (40.0, 0.3, (False, True)),  # wall ahead-right of the robot: right bumper
        (-40.0, 0.3, (True, False)),  # wall ahead-left: left bumper
        (180.0, -0.3, (False, False)),  # backing into it: the Create has no rear bumper
    ],
)
def test_bumper_side(heading_deg, speed, expect):
    site = box_site()
    # the wall is the east side of the box (x = 3.9 m)
    w = world_at(site, (3.3, 2.0, math.radians(heading_deg)))
    w.set_wheel_command(speed, speed)
    for _ in range(int(3.0 / 0.005)):
        w.step(0.005)
    assert w.blocked
    assert w.x == pytest.approx(3.9 - 0.17, abs=0.01)
    assert (w.bump_left, w.bump_right) == expect


def test_bump_clears_when_backing_off():
    site = box_site()
    w = world_at(site, (3.5, 2.0, 0.0))
    w.set_wheel_command(0.2, 0.2)
    for _ in range(400):
        w.step(0.005)
    assert w.bump_left and w.bump_right and w.bump_count == 1
    w.set_wheel_command(-0.2, -0.2)
    for _ in range(100):
        w.step(0.005)
    assert not (w.bump_left or w.bump_right)


def test_lifted_robot_does_not_move_but_wheels_turn():
    w = world_at(box_site(), (2.0, 2.0, 0.0))
    w.set_wheel_drop(left=True)
    w.set_wheel_command(0.3, 0.3)
    for _ in range(200):
        w.step(0.005)
    assert (w.x, w.y) == (2.0, 2.0) and w.enc_left > 0


def test_wheel_bias_makes_straight_drive_curve_and_encoders_disagree_with_truth():
    site = corridor_site(length_m=30.0, width_m=6.0)
    cfg = SimConfig()
    cfg.start_heading_sigma_deg = 0.0
    cfg.wheels.radius_diff_sigma = 0.01
    w = World(site.map, (1.0, 3.05, 0.0), cfg, np.random.default_rng(5))
    w.set_wheel_command(0.3, 0.3)
    enc = 0.0
    for _ in range(int(20 / 0.005)):
        w.step(0.005)
        enc += 0.5 * (w.enc_left + w.enc_right)
    assert enc == pytest.approx(6.0 - 0.03, rel=5e-4)  # commanded travel (less the 0.2 s ramp)
    assert abs(w.odometer - enc) > 0.01  # the ground travel differs (radius error, slip)
    assert abs(w.y - 3.05) > 0.01  # and a radius mismatch curves the path


def _byte_log(seed: int) -> tuple[bytes, bytes]:
    cfg = SimConfig()
    with SimRobot(corridor_site(), config=cfg, seed=seed) as robot:
        ls = Lockstep(robot)
        c = ls.open("create")
        g = ls.open("gyro")
        c.write(bytes([128, 131, 148, 3, 7, 19, 20, 137, 0, 200, 0x80, 0x00]))
        ls.step(2.5, chunk=0.015)
        c.write(bytes([137, 0, 150, 0, 1]))
        ls.step(1.0, chunk=0.015)
        c.write(bytes([142, 6]))
        ls.step(0.1, chunk=0.015)
        out = c.take(), g.take()
        ls.close()
    return out


def test_same_seed_same_bytes_different_seed_different_bytes():
    a = _byte_log(7)
    b = _byte_log(7)
    c = _byte_log(8)
    assert len(a[0]) > 1000 and len(a[1]) > 2000
    assert a == b
    assert a[1] != c[1]


def test_bytes_do_not_depend_on_the_step_size():
    logs = []
    for chunk in (0.005, 0.1):
        with SimRobot(corridor_site(), config=SimConfig(), seed=11) as robot:
            ls = Lockstep(robot)
            c = ls.open("create")
            g = ls.open("gyro")
            c.write(bytes([128, 132, 148, 1, 6, 145, 0, 150, 0, 100]))  # stream group 6
            ls.step(2.4, chunk=chunk)
            logs.append((c.take(), g.take(), robot.truth_pose(), robot.truth_velocity()))
            ls.close()
    assert logs[0] == logs[1]
    assert len(logs[0][0]) == 160 * 56 and logs[0][3][1] > 0  # 15 ms frames; turning left


def test_the_clearance_table_is_built_once_per_map_content():
    """Worlds of one map share its clearance table; a map with other walls gets its own,
    and the cache keeps the last two maps only."""
    from scipy.ndimage import distance_transform_edt

    from runtime.sim import world as world_mod

    world_mod._CLEARANCE_CACHE.clear()
    site = box_site()
    a = world_at(site, (2.0, 2.0, 0.0))
    b = world_at(box_site(), (1.0, 1.0, 0.0))  # another map object, the same content
    assert a._clear is b._clear
    p = world_mod.PAD_CELLS
    free = np.zeros((site.map.shape[0] + 2 * p, site.map.shape[1] + 2 * p), dtype=bool)
    free[p:-p, p:-p] = site.map.state == world_mod.FREE
    assert a._clear == (distance_transform_edt(free) * site.map.resolution).tolist()
    assert a.clearance_grid.tolist() == a._clear and not a.clearance_grid.flags.writeable

    walled = box_site()
    walled.map.state[40, 10:30] = OCCUPIED  # a wall inside the box
    c = world_at(walled, (2.0, 2.0, 0.0))
    assert c._clear is not a._clear and c._clear != a._clear
    assert c.clearance_lower_bound(1.0, 2.0) < a.clearance_lower_bound(1.0, 2.0)
    world_at(box_site(size_m=3.0), (1.5, 1.5, 0.0))
    assert len(world_mod._CLEARANCE_CACHE) == 2
    assert world_at(site, (2.0, 2.0, 0.0))._clear is not a._clear  # evicted, built again
