"""``ekf``: the expected localization uncertainty along the route, EKF-style (metres, lower is
better).

The default runtime filter (``range-bearing``) turns every tag sighting into a bearing and a
range from the camera to the tag centre, and predicts with the odometry law of eq. 3.3.  This
scorer propagates that filter's uncertainty in the linear-Gaussian approximation, the approach
of Beinhofer, Müller and Burgard for landmark placement ("Effective landmark placement for
accurate and reliable mobile robot navigation", 2013): along the nominal route, at every stop
the thesis procedure makes (:mod:`placement.route_stops`: every 1 m and at each waypoint), the
pose covariance ``P`` (x, y, θ) grows by the motion noise of the segment that led there and
shrinks by the Fisher information of the markers in view:

    P ← F P Fᵀ + Q(d)                   turn, then a straight move of d metres (eq. 3.3)
    P ← (P⁻¹ + Σ_j I_sj)⁻¹              I_sj = H_rᵀH_r/σ_r² + H_bᵀH_b/σ_b²  (one sighting of j)

with ``H_r`` and ``H_b`` the Jacobians of range and bearing to marker j at stop s and σ_r, σ_b
the runtime's sighting noise (:mod:`placement.filter_noise`).  With the lens at the robot's
centre (it sits 0.11 m out: ignored) the bearing's heading derivative is −1 whatever the
heading, so ``I_sj`` is a constant per stop and candidate: it is precomputed once, and a
selection's information at a stop is a sum — a one-marker swap is one subtraction and one
addition per stop the marker sees, then one O(S) pass of 3×3 algebra.

Which markers are in view (``visibility=``):

``sector`` (default)
    the thesis's annulus sector of the problem (§3.2, :mod:`placement.visibility`): marker j is
    seen, with weight 1, at a stop whose cell lies in j's visibility grid.  The two-site
    report's ``ekf`` (commit 1194808) used this.
``measured`` (registered as ``ekf-measured``)
    each sighting's information is weighted by the probability that the stop reads the marker,
    from the robot's detection table measured through the renderer and the real detector
    (:mod:`placement.sighting_model`: distance, view angle, the rig's cameras, two snapshots),
    in line of sight.  That detector reads markers 60-70° off their axis at 1-2 m and ±50°
    at 3 m, where the sector says ±30° out to 4.5 m; its reach is about the sector's.  On the
    report's 14
    placements its Spearman ρ with robot-run's mean waypoint error is +0.56 against the
    sector's +0.47 (within ECS +0.32 against +0.04, within ACES +0.68 for both): a better
    sensor model, not yet a scorer that meets the 0.8 goal.  Not the default, so that the
    report's ``ekf`` stays what it was.

The rig covers 360° with the observation turn (five cameras 72° apart, a snapshot before and
after the 36° turn), so the view does not depend on the heading.  The two snapshots of a stop
count as one sighting: a sheet's position error (σ_marker, most of σ_r) is the same in both.

Statistics (``statistic=``):

``mean`` (default)
    the mean of the predicted position σ = sqrt(P_xx + P_yy) over all stops, taken before each
    stop's update: the uncertainty the robot drives each segment with.
``max``
    the largest of those σ: the worst gap of the route.
``waypoints``
    the mean over the waypoints of the σ after the update there: the expected size of the
    error at a waypoint (the procedure declares it reached on that estimate).
``fail``
    the probability that the run breaks somewhere: at every stop the robot touches a wall when
    its error perpendicular to the way it leaves (the next leg at a waypoint: a corner) exceeds
    the clearance (distance to the nearest non-free cell minus the robot's radius), or its error
    exceeds the procedure's 4 m rule; independent across stops.

``waypoints`` on the measured table (registered as ``ekf-measured-waypoints``) is the model
picked on a calibration set that the experiment does not use (28 perturbed and random
placements of both sites, fast-engine runs on seeds 3000..3019,
:mod:`runtime.compare.scorer_calibration`): Spearman ρ +0.94 with the mean waypoint error
there, against +0.92 for ``ekf-measured`` and +0.60 for the sector's ``waypoints``.  The
outcome is the true distance to the waypoint when the robot accepts it, which is what this
statistic predicts, and the measured table says which sightings the robot really makes at a
waypoint (the sector gets them wrong).  Scored afterwards on the experiment's placements
(``docs/experiment/two-sites.md``, "a scorer model chosen on a calibration set"), its ρ with
robot-run's mean waypoint error is +0.93 [+0.74, +0.99] on all 22 (+0.87 on the 18 made
before it), and on each site the better-scored of its cd and gh placements beats uniform on
held-out seeds.

``mean`` is the default because it is smooth in the placement: every marker that shortens any
stretch without a sighting lowers it, so greedy, coordinate descent, hill climbing and annealing
see a slope everywhere.  ``max`` only sees the single worst gap (plateaus: every other change is
a tie), and ``fail`` saturates — near 0 for any reasonable k=20 placement and near 1 for poor
ones — so it ranks neither well.  The mean weighs the legs as much as the waypoints, and the
legs are where the simulated runs failed (``docs/experiment/report.md``).  Registered as
``ekf`` (mean), ``ekf-max``, ``ekf-waypoints``, ``ekf-fail``, ``ekf-measured`` (mean, measured
visibility) and ``ekf-measured-waypoints``; :class:`EkfScorer` takes any statistic, visibility, a
:class:`~placement.filter_noise.FilterNoise` and a detection probability.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage as ndi

from placement.filter_noise import DEFAULT_NOISE, FilterNoise
from placement.problem import PlacementProblem
from placement.route_stops import RouteStops, route_stops
from placement.sighting_model import SightingModel, default_sighting_model
from placement.site import Site
from plumbing.kernel_cache import njit

STATISTICS = ("mean", "max", "waypoints", "fail")
# which markers a stop reads: the robot's measured detection table (placement.sighting_model),
# or the thesis's annulus sector of the problem (placement.visibility)
VISIBILITIES = ("measured", "sector")
_STAT_CODE = {name: i for i, name in enumerate(STATISTICS)}


# --- the 3×3 algebra, on symmetric matrices stored as (xx, xy, xθ, yy, yθ, θθ) ------------------
@njit(cache=True, inline="always")
def _inv_sym(a, out):
    """out = a⁻¹ for a symmetric positive definite 3×3 in packed form; False if singular."""
    c00 = a[3] * a[5] - a[4] * a[4]
    c01 = a[2] * a[4] - a[1] * a[5]
    c02 = a[1] * a[4] - a[2] * a[3]
    det = a[0] * c00 + a[1] * c01 + a[2] * c02
    if not det > 0.0:
        return False
    inv = 1.0 / det
    out[0] = c00 * inv
    out[1] = c01 * inv
    out[2] = c02 * inv
    out[3] = (a[0] * a[5] - a[2] * a[2]) * inv
    out[4] = (a[1] * a[2] - a[0] * a[4]) * inv
    out[5] = (a[0] * a[3] - a[1] * a[1]) * inv
    return True


# Per-stop columns of the ``route`` table and slots of the ``params`` vector: packed so that a
# numba call takes four arguments (its dispatch cost grows with the argument count, and at
# ~50 stops the call is most of an evaluation).
R_TURN_VAR, R_DIST, R_COS, R_SIN, R_NCOS, R_NSIN, R_CLEAR, R_WP = range(8)
P_Q_LIN, P_Q_DRIFT, P_OBS_VAR, P_MAX_DIST, P_STAT = 6, 7, 8, 9, 10


@njit(cache=True)
def _propagate(info, route, params, sig_out):
    """Run the EKF along the stops with the per-stop information ``info`` (S, 6); return the
    statistic.  ``sig_out`` (S, 2) receives the prior and posterior position σ per stop."""
    q_lin = params[P_Q_LIN]
    q_drift = params[P_Q_DRIFT]
    obs_var = params[P_OBS_VAR]
    max_dist = params[P_MAX_DIST]
    stat = int(params[P_STAT])
    p = params[:6].copy()
    tmp = np.empty(6)
    total = 0.0
    best = 0.0
    wp_sum = 0.0
    wp_n = 0
    log_ok = 0.0
    s_count = info.shape[0]
    for s in range(s_count):
        # turn in place: heading noise only (turn, then move: eq. 3.3)
        p[5] += route[s, R_TURN_VAR]
        d = route[s, R_DIST]
        c = route[s, R_COS]
        sn = route[s, R_SIN]
        # P <- F P F^T with F = I + d·(−sin h, cos h) in the θ column
        a = -d * sn
        b = d * c
        xx = p[0] + 2.0 * a * p[2] + a * a * p[5]
        xy = p[1] + a * p[4] + b * p[2] + a * b * p[5]
        xt = p[2] + a * p[5]
        yy = p[3] + 2.0 * b * p[4] + b * b * p[5]
        yt = p[4] + b * p[5]
        # motion noise in the robot frame: along-track, lateral drift, heading drift
        qa = q_lin * d
        ql = q_drift * d * d * d / 3.0
        qlt = q_drift * d * d / 2.0
        qt = q_drift * d
        p[0] = xx + c * c * qa + sn * sn * ql
        p[1] = xy + c * sn * (qa - ql)
        p[2] = xt - sn * qlt
        p[3] = yy + sn * sn * qa + c * c * ql
        p[4] = yt + c * qlt
        p[5] = p[5] + qt
        prior = math.sqrt(max(p[0] + p[3], 0.0))
        if stat == 3:
            # wall contact: error perpendicular to the way the robot leaves, against clearance
            nx = -route[s, R_NSIN]
            ny = route[s, R_NCOS]
            v_perp = nx * nx * p[0] + 2.0 * nx * ny * p[1] + ny * ny * p[3]
            pf = 0.0
            if v_perp > 0.0:
                pf = math.erfc(route[s, R_CLEAR] / math.sqrt(2.0 * v_perp))
            v_axis = 0.5 * (p[0] + p[3])
            if v_axis > 0.0:  # Rayleigh tail beyond the 4 m rule
                pf = pf + math.exp(-max_dist * max_dist / (2.0 * v_axis))
            pf = min(pf, 1.0 - 1e-16)
            log_ok += math.log1p(-pf)
        sig_out[s, 0] = prior
        total += prior
        if prior > best:
            best = prior
        if info[s, 0] + info[s, 3] + info[s, 5] > 0.0 and _inv_sym(p, tmp):
            for k in range(6):
                tmp[k] += info[s, k]
            _inv_sym(tmp, p)  # leaves p (the prior) as it is when singular
        post = math.sqrt(max(p[0] + p[3], 0.0))
        sig_out[s, 1] = post
        if route[s, R_WP] >= 0.0:
            wp_sum += post
            wp_n += 1
        # the observation turn and the turn back
        p[5] += obs_var
    if s_count == 0:
        return 0.0
    if stat == 0:
        return total / s_count
    if stat == 1:
        return best
    if stat == 2:
        return wp_sum / max(wp_n, 1)
    return -math.expm1(log_ok)


@njit(cache=True, inline="always")
def _add_rows(info, j, rows, sign):
    """info += sign · candidate j's rows; ``rows`` = (ptr, stop_of, vals)."""
    ptr, stops, vals = rows
    for e in range(ptr[j], ptr[j + 1]):
        for k in range(6):
            info[stops[e], k] += sign * vals[e, k]


@njit(cache=True)
def _add_many(info, js, rows, route, params, sig_out, out):
    """Score of ``info`` plus each candidate in ``js``: add its rows, propagate, take them off."""
    for t in range(js.shape[0]):
        _add_rows(info, js[t], rows, 1.0)
        out[t] = _propagate(info, route, params, sig_out)
        _add_rows(info, js[t], rows, -1.0)


@njit(cache=True)
def _swap_score(info, old, new, rows, route, params, sig_out):
    """Score with marker ``old`` moved to ``new``; ``info`` is left as it was."""
    _add_rows(info, old, rows, -1.0)
    _add_rows(info, new, rows, 1.0)
    score = _propagate(info, route, params, sig_out)
    _add_rows(info, new, rows, -1.0)
    _add_rows(info, old, rows, 1.0)
    return score


@njit(cache=True)
def _selection_info(n_stops, sel, rows):
    info = np.zeros((n_stops, 6))
    for t in range(sel.shape[0]):
        _add_rows(info, sel[t], rows, 1.0)
    return info


@njit(cache=True)
def _move(info, old, new, rows):
    _add_rows(info, old, rows, -1.0)
    _add_rows(info, new, rows, 1.0)


# --- precomputation ------------------------------------------------------------------------------
def sighting_information(
    dx: np.ndarray, dy: np.ndarray, noise: FilterNoise = DEFAULT_NOISE
) -> np.ndarray:
    """Fisher information (N, 6) of one range-bearing sighting of a marker at offset
    ``(dx, dy)`` (m, marker minus robot), packed (xx, xy, xθ, yy, yθ, θθ)."""
    dx = np.asarray(dx, dtype=np.float64).reshape(-1)
    dy = np.asarray(dy, dtype=np.float64).reshape(-1)
    rho = np.maximum(np.hypot(dx, dy), 1e-6)
    vb = np.array([noise.bearing_var(float(r)) for r in rho])
    vr = np.array([noise.range_var(float(r)) for r in rho])
    hr = np.stack([-dx / rho, -dy / rho, np.zeros_like(rho)], axis=1)  # ∂ρ/∂(x, y, θ)
    hb = np.stack([dy / rho**2, -dx / rho**2, -np.ones_like(rho)], axis=1)  # ∂β/∂(x, y, θ)
    out = np.empty((rho.size, 6))
    for k, (a, b) in enumerate(((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
        out[:, k] = hr[:, a] * hr[:, b] / vr + hb[:, a] * hb[:, b] / vb
    return out


def _stop_cells(problem: PlacementProblem, stops: RouteStops) -> np.ndarray:
    """Compact free-cell index of every stop (-1 off free space); waypoints use the problem's
    snapped waypoint cells so a stop on a waypoint sees what the patch scorers assume."""
    occ = problem.occ
    r, c = occ.world_to_cell(stops.xy[:, 0], stops.xy[:, 1])
    r, c = np.atleast_1d(r), np.atleast_1d(c)
    ok = occ.in_bounds(r, c)
    cells = np.full(stops.n, -1, np.int32)
    cells[ok] = problem.cell_index[r[ok], c[ok]]
    for s in np.flatnonzero(stops.waypoint >= 0):
        w = int(stops.waypoint[s])
        if w < problem.n_waypoints:
            cells[s] = problem.wp_cells[w]
    return cells


@dataclass
class EkfTables:
    """Everything one problem needs, computed once (see the module docstring)."""

    stops: RouteStops
    ptr: np.ndarray  # (N+1,) int64: candidate j's rows are ptr[j]:ptr[j+1]
    stop_of: np.ndarray  # (nnz,) int64 stop index of each row
    info: np.ndarray  # (nnz, 6) float64 information of one sighting
    route: np.ndarray  # (S, 8) per-stop columns R_*: turn variance, segment, headings, ...
    params: np.ndarray  # (11,) start covariance (packed) and the P_* scalars

    @property
    def rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.ptr, self.stop_of, self.info


def _sector_pairs(problem: PlacementProblem, stops: RouteStops):
    """(candidate, stop, weight 1) for every stop in a candidate's sector visibility grid:
    the CSR grids inverted on the stops' cells."""
    cells = _stop_cells(problem, stops)
    n = problem.n_candidates
    stops_at_cell: dict[int, list[int]] = {}
    for s, cell in enumerate(cells.tolist()):
        if cell >= 0:
            stops_at_cell.setdefault(cell, []).append(s)
    owner = np.repeat(np.arange(n, dtype=np.int64), np.diff(problem.vis_indptr))
    keys = np.fromiter(stops_at_cell, dtype=np.int64, count=len(stops_at_cell))
    hit = np.isin(problem.vis_cells, keys)
    pairs_j, pairs_s = [], []
    for j, cell in zip(owner[hit].tolist(), problem.vis_cells[hit].tolist()):
        for s in stops_at_cell[cell]:
            pairs_j.append(j)
            pairs_s.append(s)
    pj = np.asarray(pairs_j, dtype=np.int64)
    ps = np.asarray(pairs_s, dtype=np.int64)
    return pj, ps, np.ones(pj.size)


def build_tables(
    problem: PlacementProblem,
    noise: FilterNoise = DEFAULT_NOISE,
    detect_prob: float = 1.0,
    sighting: SightingModel | None = None,
) -> EkfTables:
    """``sighting``: weigh each sighting by the measured P(read) of
    :class:`~placement.sighting_model.SightingModel`; None: the problem's sector visibility."""
    site: Site | None = problem.site
    start_theta = site.start[2] if site is not None else None
    stops = route_stops(problem.waypoints, start_theta, noise.observe_every_m)
    if sighting is None:
        pj, ps, weight = _sector_pairs(problem, stops)
    else:
        pj, ps, weight = sighting.pairs(problem.occ, problem.candidates, stops.xy)
    n = problem.n_candidates
    order = np.lexsort((ps, pj))
    pj, ps, weight = pj[order], ps[order], weight[order]
    ptr = np.zeros(n + 1, np.int64)
    np.add.at(ptr, pj + 1, 1)
    ptr = np.cumsum(ptr)
    d = problem.candidates[pj, :2] - stops.xy[ps]
    info = sighting_information(d[:, 0], d[:, 1], noise) * (float(detect_prob) * weight)[:, None]
    sx, sy, st = noise.start_sigma
    p0 = np.array([sx * sx, 0.0, 0.0, sy * sy, 0.0, st * st])
    # clearance: distance from the stop's cell to the nearest non-free cell, minus the radius
    dist_m = ndi.distance_transform_edt(problem.occ.state == 0) * problem.occ.resolution
    r, c = problem.occ.world_to_cell(stops.xy[:, 0], stops.xy[:, 1])
    r, c = np.atleast_1d(r), np.atleast_1d(c)
    ok = problem.occ.in_bounds(r, c)
    clear = np.zeros(stops.n)
    clear[ok] = dist_m[r[ok], c[ok]]
    clear = np.maximum(clear - noise.robot_radius_m, 0.01)
    route = np.zeros((stops.n, 8))
    route[:, R_TURN_VAR] = noise.ang_var_per_rad * np.abs(stops.turn)
    route[:, R_DIST] = stops.dist
    route[:, R_COS] = np.cos(stops.heading)
    route[:, R_SIN] = np.sin(stops.heading)
    route[:, R_NCOS] = np.cos(stops.next_heading)
    route[:, R_NSIN] = np.sin(stops.next_heading)
    route[:, R_CLEAR] = clear
    route[:, R_WP] = stops.waypoint
    params = np.zeros(11)
    params[:6] = p0
    params[P_Q_LIN] = noise.lin_var_per_m
    params[P_Q_DRIFT] = noise.drift_var_per_m
    params[P_OBS_VAR] = noise.ang_var_per_rad * 2.0 * math.radians(noise.observe_turn_deg)
    params[P_MAX_DIST] = noise.max_distance_m
    return EkfTables(stops, ptr, ps, np.ascontiguousarray(info), route, params)


# --- the evaluator -----------------------------------------------------------------------------
@dataclass
class EkfBase:
    """A selection's summed information per stop (S, 6)."""

    indices: tuple[int, ...]
    info: np.ndarray


class EkfEvaluator:
    """Full and incremental evaluation of the EKF score on one problem."""

    def __init__(
        self,
        problem: PlacementProblem,
        statistic: str = "mean",
        noise: FilterNoise = DEFAULT_NOISE,
        detect_prob: float = 1.0,
        sighting: SightingModel | None = None,
    ) -> None:
        if statistic not in _STAT_CODE:
            raise ValueError(f"statistic must be one of {', '.join(STATISTICS)}")
        self.p = problem
        self.t = build_tables(problem, noise, detect_prob, sighting)
        self.params = self.t.params.copy()
        self.params[P_STAT] = _STAT_CODE[statistic]
        self.rows = self.t.rows
        self.sigmas = np.zeros((self.t.stops.n, 2))
        self._cur: list[int] = []
        self._cur_info = np.zeros((self.t.stops.n, 6))
        self._pending: tuple[int, int, int] | None = None

    def information(self, indices: Sequence[int]) -> np.ndarray:
        """Summed information per stop (S, 6) of a selection."""
        sel = np.asarray(indices, dtype=np.int64).reshape(-1)
        return _selection_info(self.t.stops.n, sel, self.rows)

    def full(self, indices: Sequence[int]) -> float:
        info = self.information(indices)
        return float(_propagate(info, self.t.route, self.params, self.sigmas))

    def sigma_profile(self, indices: Sequence[int]) -> np.ndarray:
        """Prior and posterior position σ (m) at every stop, (S, 2)."""
        self.full(indices)
        return self.sigmas.copy()

    def make_base(self, indices: Sequence[int]) -> EkfBase:
        return EkfBase(tuple(int(i) for i in indices), self.information(indices))

    def add_many(self, base: EkfBase, js) -> np.ndarray:
        js = np.asarray(js, dtype=np.int64).reshape(-1)
        out = np.empty(js.size)
        _add_many(base.info, js, self.rows, self.t.route, self.params, self.sigmas, out)
        return out

    def add_to(self, base: EkfBase, j: int) -> float:
        return float(self.add_many(base, [int(j)])[0])

    # one-marker swaps (HC, SA): subtract the old marker's rows, add the new one's; one numba
    # call per try, and the current information changes only when a swap is accepted
    def swap_begin(self, indices: Sequence[int]) -> float:
        self._cur = [int(i) for i in indices]
        self._cur_info = self.information(self._cur)
        self._pending = None
        return float(_propagate(self._cur_info, self.t.route, self.params, self.sigmas))

    def swap_try(self, slot: int, j: int) -> float:
        old = self._cur[slot]
        self._pending = (slot, old, int(j))
        return float(
            _swap_score(self._cur_info, old, int(j), self.rows, self.t.route, self.params,
                        self.sigmas)
        )  # fmt: skip

    def swap_commit(self, accept: bool) -> None:
        slot, old, new = self._pending
        self._pending = None
        if accept:
            self._cur[slot] = new
            _move(self._cur_info, old, new, self.rows)


class EkfScorer:
    """The expected localization uncertainty along the route (m); see the module docstring."""

    def __init__(
        self,
        statistic: str = "mean",
        noise: FilterNoise | None = None,
        detect_prob: float = 1.0,
        visibility: str = "sector",
        sighting: SightingModel | None = None,
    ) -> None:
        if statistic not in _STAT_CODE:
            raise ValueError(f"statistic must be one of {', '.join(STATISTICS)}")
        if not (math.isfinite(detect_prob) and 0.0 < detect_prob <= 1.0):
            raise ValueError(f"detect_prob must be in (0, 1], got {detect_prob}")
        if visibility not in VISIBILITIES:
            raise ValueError(f"visibility must be one of {', '.join(VISIBILITIES)}")
        if sighting is not None and visibility != "measured":
            raise ValueError("a sighting model is for visibility='measured'")
        self.statistic = statistic
        self.noise = noise or DEFAULT_NOISE
        self.detect_prob = float(detect_prob)
        self.visibility = visibility
        self._sighting = sighting
        # the registered names: ekf, ekf-max, ..., ekf-measured, ekf-measured-waypoints
        self.name = "ekf" + ("-measured" if visibility == "measured" else "")
        if statistic != "mean":
            self.name += f"-{statistic}"
        self._cache: dict[int, EkfEvaluator] = {}

    def evaluator(self, problem: PlacementProblem) -> EkfEvaluator:
        ev = self._cache.get(id(problem))
        if ev is None or ev.p is not problem:
            sighting = None
            if self.visibility == "measured":
                sighting = self._sighting or default_sighting_model()
            ev = EkfEvaluator(problem, self.statistic, self.noise, self.detect_prob, sighting)
            self._cache = {id(problem): ev}
        return ev

    def score(self, problem: PlacementProblem, indices: Sequence[int]) -> float:
        problem.check_selection(indices)
        return self.evaluator(problem).full(indices)


def factory(**opts) -> EkfScorer:
    """Entry point ``ekf``: the mean statistic unless ``statistic=`` says otherwise."""
    return EkfScorer(**opts)


def measured_factory(**opts) -> EkfScorer:
    """Entry point ``ekf-measured``: the mean statistic on the measured detection table."""
    return EkfScorer(**{"visibility": "measured", **opts})


def measured_waypoints_factory(**opts) -> EkfScorer:
    """Entry point ``ekf-measured-waypoints``: the waypoints statistic on the measured
    detection table; picked on a calibration set (:mod:`runtime.compare.scorer_calibration`)."""
    return EkfScorer(**{"visibility": "measured", "statistic": "waypoints", **opts})


def max_factory(**opts) -> EkfScorer:
    return EkfScorer(**{"statistic": "max", **opts})


def waypoints_factory(**opts) -> EkfScorer:
    return EkfScorer(**{"statistic": "waypoints", **opts})


def fail_factory(**opts) -> EkfScorer:
    return EkfScorer(**{"statistic": "fail", **opts})


__all__ = [
    "STATISTICS",
    "EkfEvaluator",
    "EkfScorer",
    "build_tables",
    "factory",
    "sighting_information",
]
