"""The simulated world: a differential-drive disk robot in a site's occupancy grid.

Physics (one call of :meth:`World.step` per base tick, 5 ms by default):

* The Create emulator sets the commanded wheel speeds; each wheel's hub speed follows its
  command with an acceleration limit.
* The encoders count hub rotation times the *nominal* wheel radius.  The ground travel of a
  wheel is ``encoder * (1 + e_wheel)`` plus white slip noise (see :mod:`runtime.sim.config`);
  the true heading changes by ``(right - left) / true_wheel_base``.  (``e_wheel`` = the per-run
  radius error plus a slowly wandering slip term.)  The Create's odometry (and
  so dead reckoning) sees the encoder side only; the gyro sees the true rotation.
* The robot is a disk of radius 0.17 m.  Every cell that is not FREE (UNKNOWN included) and
  everything off the map is solid.  A translation that would make the disk overlap a solid cell
  is cut short where the disk touches (bisection), so the robot can never pass through a wall;
  rotation is always allowed (a disk turning in place sweeps nothing new).
* Bumpers: the Create has two switches behind one front bumper.  The body is "in contact" when
  the nearest solid point is within ``bumper.contact_m`` of the disk.  The contact bearing
  (relative to the heading, CCW positive) picks the switch: within +-``center_deg`` both,
  left of that the left switch, right of it the right one, and nothing behind ``extent_deg``
  (the Create has no rear bumper).
* Wheel drops come from scripted events (config ``events``) or :meth:`World.set_wheel_drop`;
  a lifted robot does not move even though its wheels (and encoders) turn.

Time only advances through :meth:`step`; nothing here looks at the wall clock.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import distance_transform_edt

from placement.occupancy import FREE, OccupancyMap
from plumbing.kernel_cache import njit
from runtime.sim.config import SimConfig

PAD_CELLS = 8  # solid border around the map so the disk can never leave it
_CLEARANCE_CACHE: dict[tuple, tuple[list[list[float]], np.ndarray]] = {}
_CLEARANCE_CACHE_MAPS = 2  # the last maps' tables are kept (a batch of runs shares its site)


def clearance_table(free: np.ndarray, resolution: float) -> tuple[list[list[float]], np.ndarray]:
    """Distance from each cell centre of the padded ``free`` mask to the nearest solid cell
    centre, m: as nested lists (a scalar read from a list is 4x faster than from an array, in
    Python) and as a read-only array (for compiled code), the same doubles.

    Cached by the mask's content: a worker making many runs on one site builds it once.  On
    the ECS map the transform and the lists take 11 ms, about 2 % of a fast run.  Both are
    shared by the worlds of one map and only ever read."""
    digest = hashlib.blake2b(np.packbits(free).tobytes(), digest_size=16).digest()
    key = (digest, free.shape, float(resolution))
    table = _CLEARANCE_CACHE.get(key)
    if table is None:
        grid = distance_transform_edt(free) * resolution
        grid.flags.writeable = False
        table = (grid.tolist(), grid)
        while len(_CLEARANCE_CACHE) >= _CLEARANCE_CACHE_MAPS:
            _CLEARANCE_CACHE.pop(next(iter(_CLEARANCE_CACHE)))
        _CLEARANCE_CACHE[key] = table
    return table


@njit(cache=True)
def _nearest_in_window(solid, r0, r1, c0, c1, x, y, ox, oy, res):
    """Squared distance and nearest point of the solid cell squares in a window (-1: none)."""
    best = -1.0
    bx = x
    by = y
    for r in range(r0, r1):
        ymin = oy + r * res
        qy = min(max(y, ymin), ymin + res)
        dy2 = (qy - y) * (qy - y)
        if best >= 0.0 and dy2 >= best:
            continue
        for c in range(c0, c1):
            if not solid[r, c]:
                continue
            xmin = ox + c * res
            qx = min(max(x, xmin), xmin + res)
            d2 = (qx - x) * (qx - x) + dy2
            if best < 0.0 or d2 < best:
                best = d2
                bx = qx
                by = qy
    return best, bx, by


class NormalStream:
    """Standard normals drawn from a Generator in blocks (fast scalar access, same sequence
    for the same seed)."""

    def __init__(self, rng: np.random.Generator, block: int = 4096):
        self.rng = rng
        self.block = block
        self.arr = rng.standard_normal(block)  # the block as an array (the fast engine's kernel)
        self.buf = self.arr.tolist()
        self.i = 0

    def __call__(self) -> float:
        if self.i >= self.block:
            self.arr = self.rng.standard_normal(self.block)
            self.buf = self.arr.tolist()
            self.i = 0
        v = self.buf[self.i]
        self.i += 1
        return v


@dataclass(frozen=True)
class Contact:
    distance: float  # from the robot centre to the nearest solid point, m
    x: float  # that point
    y: float
    bearing: float  # relative to the robot heading, rad, CCW positive, in (-pi, pi]


@dataclass(frozen=True)
class WheelBias:
    """The per-run systematic errors (drawn once from the seed)."""

    left_scale: float  # ground metres per encoder metre
    right_scale: float
    wheel_base_true: float  # m


class World:
    def __init__(
        self,
        occupancy: OccupancyMap,
        start_pose: tuple[float, float, float],
        config: SimConfig,
        rng: np.random.Generator,
        markers: list | None = None,
    ):
        self.map = occupancy
        self.config = config
        self.markers = list(markers or [])
        self.radius = config.robot_radius_m
        w = config.wheels
        e_c = rng.normal(0.0, w.radius_scale_sigma) if w.radius_scale_sigma else 0.0
        e_d = rng.normal(0.0, w.radius_diff_sigma) if w.radius_diff_sigma else 0.0
        e_b = rng.normal(0.0, w.wheel_base_sigma) if w.wheel_base_sigma else 0.0
        self.bias = WheelBias(
            1.0 + e_c - e_d / 2.0, 1.0 + e_c + e_d / 2.0, config.wheel_base_m * (1.0 + e_b)
        )
        self._noise = NormalStream(rng)
        self._slip_l = 0.0  # current slip of each wheel (fraction of encoder travel)
        self._slip_r = 0.0
        # The robot is put down by hand: the true start differs from the nominal one.
        sx, sy, sth = (float(v) for v in start_pose)
        if config.start_heading_sigma_deg:
            sth += math.radians(rng.normal(0.0, config.start_heading_sigma_deg))
        if config.start_position_sigma_m:
            sx += rng.normal(0.0, config.start_position_sigma_m)
            sy += rng.normal(0.0, config.start_position_sigma_m)
        self.nominal_start = (float(start_pose[0]), float(start_pose[1]), float(start_pose[2]))
        self.x, self.y, self.theta = sx, sy, sth
        self.cmd_left = 0.0  # m/s, commanded
        self.cmd_right = 0.0
        self.v_left = 0.0  # m/s, hub speed
        self.v_right = 0.0
        self.wheel_drop = {"left": False, "right": False, "caster": False}
        self._lifted = False
        self.bump_left = False
        self.bump_right = False
        self.blocked = False
        self.enc_left = 0.0  # encoder travel during the last step, m
        self.enc_right = 0.0
        self.yaw_rate = 0.0  # true yaw rate over the last step, rad/s
        self.speed = 0.0  # true forward speed over the last step, m/s
        self.odometer = 0.0  # true path length, m
        self.bump_count = 0  # rising edges of "any bumper pressed"
        self._build_collision_grid()
        self._update_bumpers()

    # --- collision geometry ----------------------------------------------------------------
    def _build_collision_grid(self) -> None:
        occ = self.map
        p = PAD_CELLS
        free = np.zeros((occ.shape[0] + 2 * p, occ.shape[1] + 2 * p), dtype=bool)
        free[p:-p, p:-p] = occ.state == FREE
        self._solid = ~free
        self._res = occ.resolution
        self._ox = occ.origin[0] - p * occ.resolution
        self._oy = occ.origin[1] - p * occ.resolution
        self._clear, self.clearance_grid = clearance_table(free, occ.resolution)
        self._rows, self._cols = free.shape
        self._win = int(math.ceil((self.radius + self.config.bumper.contact_m) / self._res)) + 2
        # Lower bound slack: centre-to-centre distance minus this bounds point-to-square.
        self._slack = 1.5 * self._res
        self._touch = self.radius + self.config.bumper.contact_m
        self._nearest_key: tuple[float, float] | None = None
        self._nearest_val = (0.0, 0.0, 0.0)

    def _cell(self, x: float, y: float) -> tuple[int, int]:
        return int((y - self._oy) // self._res), int((x - self._ox) // self._res)

    def clearance_lower_bound(self, x: float, y: float) -> float:
        r, c = self._cell(x, y)
        if not (0 <= r < self._rows and 0 <= c < self._cols):
            return -1.0
        return self._clear[r][c] - self._slack

    def nearest_solid(self, x: float, y: float) -> Contact:
        """Exact distance from (x, y) to the nearest solid cell square, and the point on it.

        Only the window of cells that can touch the disk (plus bumper travel) is searched;
        beyond it the distance is reported as infinite.
        """
        if (x, y) == self._nearest_key:  # pressed against a wall, the robot stays put
            d2, px, py = self._nearest_val
        else:
            r, c = self._cell(x, y)
            k = self._win
            r0, r1 = max(0, r - k), min(self._rows, r + k + 1)
            c0, c1 = max(0, c - k), min(self._cols, c + k + 1)
            if r0 >= r1 or c0 >= c1:
                return Contact(0.0, x, y, 0.0)
            d2, px, py = _nearest_in_window(
                self._solid, r0, r1, c0, c1, x, y, self._ox, self._oy, self._res
            )
            self._nearest_key = (x, y)
            self._nearest_val = (d2, px, py)
        if d2 < 0.0:
            return Contact(math.inf, x, y, 0.0)
        bearing = math.atan2(py - y, px - x) - self.theta
        bearing = math.atan2(math.sin(bearing), math.cos(bearing))
        return Contact(math.sqrt(d2), px, py, bearing)

    def collides(self, x: float, y: float) -> bool:
        if self.clearance_lower_bound(x, y) > self.radius:
            return False
        return self.nearest_solid(x, y).distance < self.radius

    # --- control ----------------------------------------------------------------------------
    def set_wheel_command(self, left_m_s: float, right_m_s: float) -> None:
        vmax = self.config.max_speed_m_s
        self.cmd_left = max(-vmax, min(vmax, float(left_m_s)))
        self.cmd_right = max(-vmax, min(vmax, float(right_m_s)))

    def set_wheel_drop(self, left: bool = False, right: bool = False, caster: bool = False) -> None:
        self.wheel_drop = {"left": bool(left), "right": bool(right), "caster": bool(caster)}
        self._lifted = any(self.wheel_drop.values())

    @property
    def lifted(self) -> bool:
        return self._lifted

    def truth_pose(self) -> tuple[float, float, float]:
        return (self.x, self.y, math.atan2(math.sin(self.theta), math.cos(self.theta)))

    def set_pose(self, x: float, y: float, theta: float) -> None:
        """Teleport (tests, the camera calibration).  Bumpers are re-evaluated."""
        self.x, self.y, self.theta = float(x), float(y), float(theta)
        self._update_bumpers()

    # --- physics ----------------------------------------------------------------------------
    def step(self, dt: float) -> None:
        cfg = self.config.wheels
        a = cfg.accel_limit * dt
        self.v_left += max(-a, min(a, self.cmd_left - self.v_left))
        self.v_right += max(-a, min(a, self.cmd_right - self.v_right))
        hub_l = self.v_left * dt
        hub_r = self.v_right * dt
        if hub_l == 0.0 and hub_r == 0.0:
            self.enc_left = self.enc_right = 0.0
            self.yaw_rate = 0.0
            self.speed = 0.0
            self._update_bumpers()
            return
        b = self.bias
        if cfg.slip_sigma:
            # Slip: each wheel's ground/encoder ratio wanders as an Ornstein-Uhlenbeck process
            # over distance (correlation length slip_corr_m) -- carpet changes slowly, so the
            # heading noise it causes is smooth, not a white 200 Hz jitter.
            s, L = cfg.slip_sigma, cfg.slip_corr_m
            al = abs(hub_l) / L
            ar = abs(hub_r) / L
            self._slip_l += -al * self._slip_l + s * math.sqrt(2.0 * al) * self._noise()
            self._slip_r += -ar * self._slip_r + s * math.sqrt(2.0 * ar) * self._noise()
        gl = hub_l * (b.left_scale + self._slip_l)
        gr = hub_r * (b.right_scale + self._slip_r)
        frac = 1.0
        if self._lifted:
            gl = gr = 0.0
        ds = 0.5 * (gl + gr)
        dth = (gr - gl) / b.wheel_base_true
        far = False
        if ds != 0.0:
            mid = self.theta + 0.5 * dth
            nx = self.x + ds * math.cos(mid)
            ny = self.y + ds * math.sin(mid)
            lb = self.clearance_lower_bound(nx, ny)
            far = lb > self._touch  # the common case: open floor, no bumper, no collision
            if not far and lb <= self.radius and self.collides(nx, ny):
                frac = self._free_fraction(nx, ny)
                nx = self.x + frac * (nx - self.x)
                ny = self.y + frac * (ny - self.y)
            self.odometer += abs(ds) * frac
            self.speed = ds * frac / dt
            self.x, self.y = nx, ny
        else:
            self.speed = 0.0
        self.theta += dth
        self.blocked = frac < 1.0
        spin = frac + (1.0 - frac) * cfg.wall_spin_fraction
        self.enc_left = hub_l * spin
        self.enc_right = hub_r * spin
        self.yaw_rate = dth / dt
        if far:
            self.bump_left = self.bump_right = False
        else:
            self._update_bumpers()

    def _free_fraction(self, nx: float, ny: float) -> float:
        """Largest fraction of the move (x, y) -> (nx, ny) that keeps the disk out of walls."""
        x0, y0 = self.x, self.y
        c0 = self.nearest_solid(x0, y0)
        d0 = c0.distance
        if d0 < self.radius:
            # Already overlapping (a bad start pose): allow only moves that get out.
            return 1.0 if self.nearest_solid(nx, ny).distance > d0 else 0.0
        if d0 - self.radius < 1e-4 and (nx - x0) * (c0.x - x0) + (ny - y0) * (c0.y - y0) > 0:
            return 0.0  # already touching and pushing on: the common "pressed" case, cheaply
        lo, hi = 0.0, 1.0
        for _ in range(10):  # 2.5 mm / 2**10: sub-0.01 mm contact
            mid = 0.5 * (lo + hi)
            if (
                self.nearest_solid(x0 + mid * (nx - x0), y0 + mid * (ny - y0)).distance
                < self.radius
            ):
                hi = mid
            else:
                lo = mid
        return lo

    def _update_bumpers(self) -> None:
        bc = self.config.bumper
        was = self.bump_left or self.bump_right
        self.bump_left = self.bump_right = False
        if self.clearance_lower_bound(self.x, self.y) > self.radius + bc.contact_m:
            return
        c = self.nearest_solid(self.x, self.y)
        if c.distance > self.radius + bc.contact_m:
            return
        deg = math.degrees(c.bearing)
        if abs(deg) > bc.extent_deg:
            return
        if abs(deg) <= bc.center_deg:
            self.bump_left = self.bump_right = True
        elif deg > 0:
            self.bump_left = True
        else:
            self.bump_right = True
        if not was:
            self.bump_count += 1

    def wall_sensor_range(self, bearing_deg: float = -75.0, max_range: float = 0.15) -> float:
        """Distance from the body edge to a wall along the Create's right-side wall sensor
        (an IR beam at ``bearing_deg`` from the heading), or ``inf`` beyond ``max_range``."""
        if self.clearance_lower_bound(self.x, self.y) > self.radius + max_range:
            return math.inf
        a = self.theta + math.radians(bearing_deg)
        ca, sa = math.cos(a), math.sin(a)
        step = 0.005
        d = 0.0
        while d <= max_range:
            r = self.radius + d
            row, col = self._cell(self.x + r * ca, self.y + r * sa)
            if not (0 <= row < self._rows and 0 <= col < self._cols) or self._solid[row, col]:
                return d
            d += step
        return math.inf

    def contact(self) -> Contact | None:
        """The current wall contact, if the body is within bumper travel of a wall."""
        c = self.nearest_solid(self.x, self.y)
        return c if c.distance <= self.radius + self.config.bumper.contact_m else None


__all__ = ["Contact", "NormalStream", "WheelBias", "World"]
