"""What a filter needs from a recording to be replayed: the live run's filter calls, in order.

The live executor (:mod:`runtime.navigation.executor`) publishes a :class:`NavEvent` for every
filter call it makes, with the exact arguments, in the order it makes them:

* ``predict`` (``d_lin``, ``d_ang``, ``source``) → ``filter.predict``;
* ``bump`` (``left``, ``right``) → ``filter.update_bump``;
* ``observe`` (``ids``, ``cameras``) → ``filter.update_markers(ids, fov)`` with the field of view
  of the cameras that delivered a frame (none delivered: no update, as live);
* and a :class:`FilterEstimate` wherever it published the estimate.

JSON keeps floats exactly (``repr`` round-trips), so the replayed calls are bit-identical to the
live ones; with the same config and seed the replayed estimates equal the recorded ones.  The
bus order of these messages is the order of the calls (the recorder keeps it), so replay walks
``Recording.messages`` as stored, never sorted by time.

Everything here is untrusted input: event fields are type-checked and bounded, a bad one is an
:class:`InputError` naming the recording and the event.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from plumbing.errors import InputError
from runtime.messages import FilterEstimate, GroundTruth, NavEvent, TagDetections

MAX_IDS_PER_OBSERVATION = 4096
MAX_STEPS = 5_000_000
MAX_RUN_S = 1e7  # run-time seconds (about 116 days): any real run is far shorter


@dataclass(frozen=True)
class Predict:
    t: float
    d_lin: float
    d_ang: float
    source: str


@dataclass(frozen=True)
class Bump:
    t: float
    left: bool
    right: bool


@dataclass(frozen=True)
class Observe:
    t: float
    ids: tuple[int, ...]
    cameras: tuple[int, ...]
    snapshot: int
    waypoint: int
    sightings: tuple = ()  # runtime.localization.sighting.Sighting: ID, camera, pixel corners


@dataclass(frozen=True)
class EstimatePoint:
    t: float
    live: np.ndarray  # the live filter's mean at this point (x, y, theta)


@dataclass(frozen=True)
class WaypointEvent:
    t: float
    index: int
    target: tuple[float, float]
    error_m: float | None  # what the live run recorded: true (sim) or measured (hardware)
    live_estimate: tuple[float, float, float] | None


Step = Predict | Bump | Observe | EstimatePoint


@dataclass
class ReplayInputs:
    path: Path
    site: object
    placement: object
    robot: object  # RobotConfig
    rig: object  # CameraRig
    filter_config: dict
    filter_name: str
    seed: int
    mode: str  # "sim" | "hardware"
    steps: list = field(default_factory=list)
    waypoints: list[WaypointEvent] = field(default_factory=list)
    truth: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))  # t, x, y, theta
    detections: list[TagDetections] = field(default_factory=list)
    outcome: dict = field(default_factory=dict)  # ok / reason / failed_at from the nav events
    duration_s: float = 0.0
    truncated: bool = False
    tmpdir: tempfile.TemporaryDirectory | None = None
    recording: object = None

    @property
    def start_pose(self) -> tuple[float, float, float]:
        return tuple(float(v) for v in self.site.start)

    def observation_poses(self) -> list[tuple[Observe, np.ndarray | None]]:
        """Each observation with the true pose at its time (sim; None without ground truth)."""
        out = []
        for s in self.steps:
            if isinstance(s, Observe):
                out.append((s, truth_at(self.truth, s.t)))
        return out


def truth_at(truth: np.ndarray, t: float, max_dt: float = 0.06) -> np.ndarray | None:
    """The ground-truth pose nearest in time to ``t`` (within ``max_dt``), or None."""
    if len(truth) == 0:
        return None
    j = int(np.searchsorted(truth[:, 0], t))
    best = None
    for k in (j - 1, j, j + 1):
        if 0 <= k < len(truth) and (best is None or abs(truth[k, 0] - t) < abs(truth[best, 0] - t)):
            best = k
    if best is None or abs(truth[best, 0] - t) > max_dt:
        return None
    return truth[best, 1:4].copy()


def _num(v, src: str, what: str, lo: float = -1e6, hi: float = 1e6) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(float(v)):
        raise InputError(src, f"expected a finite number, got {v!r}", what)
    v = float(v)
    if not lo <= v <= hi:
        raise InputError(src, f"{v} is outside [{lo}, {hi}]", what)
    return v


MAX_SIGHTINGS_PER_OBSERVATION = 1024


def _sightings(v, src: str, what: str) -> tuple:
    """The recorded sightings ``[[id, camera, x0, y0, .., x3, y3], ...]``, each checked."""
    from runtime.localization.sighting import Sighting

    if v is None:
        return ()
    if not isinstance(v, list) or len(v) > MAX_SIGHTINGS_PER_OBSERVATION:
        raise InputError(src, f"expected a list of at most {MAX_SIGHTINGS_PER_OBSERVATION}", what)
    out = []
    for k, row in enumerate(v):
        w = f"{what}[{k}]"
        if not isinstance(row, list) or len(row) != 10:
            raise InputError(src, "expected [id, camera, 8 corner coordinates]", w)
        tag, cam = _int_list(row[:2], src, w, 2)
        corners = tuple(_num(c, src, w, -1e5, 1e5) for c in row[2:])
        out.append(Sighting(tag, cam, corners))
    return tuple(out)


def _waypoint(v, src: str, what: str, n: int | None, lo: int = 0) -> int:
    """A recorded waypoint index, within the site's route."""
    from runtime.recording.recorded_values import recorded_int

    return recorded_int(v, src, what + ".waypoint", lo, (n if n is not None else 2**31) - 1)


def _int_list(v, src: str, what: str, limit: int) -> tuple[int, ...]:
    if not isinstance(v, list) or len(v) > limit:
        raise InputError(src, f"expected a list of at most {limit} integers", what)
    out = []
    for x in v:
        if isinstance(x, bool) or not isinstance(x, int) or not 0 <= x < 2**31:
            raise InputError(src, f"expected non-negative integers, got {x!r}", what)
        out.append(int(x))
    return tuple(out)


def _bool(v, src: str, what: str) -> bool:
    if v is None:
        return False
    if not isinstance(v, bool):
        raise InputError(src, f"expected true or false, got {str(v)[:40]!r}", what)
    return v


def extract_steps(
    recording, filter_name: str | None = None, n_waypoints: int | None = None
) -> tuple[list, list, dict]:
    """(steps, waypoint events, outcome) from a recording's messages, in bus order."""
    src = str(recording.path)
    live_name = filter_name or recording.metadata.get("filter", "")
    steps: list = []
    wps: list[WaypointEvent] = []
    outcome: dict = {"ok": False, "reason": "recording ends before the run finished"}
    outcome["failed_at"] = -1
    for m in recording.messages:
        if isinstance(m, NavEvent):
            d = m.detail
            what = f"nav_events[{m.kind} at t={m.t:.3f}]"
            _num(m.t, src, what + ".t", -MAX_RUN_S, MAX_RUN_S)  # estimates are looked up by t
            if m.kind == "predict":
                src_name = d.get("source", "gyro")
                if src_name not in ("gyro", "create"):
                    raise InputError(src, f"unknown angle source {src_name!r}", what)
                steps.append(
                    Predict(
                        m.t,
                        _num(d.get("d_lin"), src, what + ".d_lin"),
                        _num(d.get("d_ang"), src, what + ".d_ang"),
                        src_name,
                    )
                )
            elif m.kind == "bump":
                steps.append(
                    Bump(
                        m.t,
                        _bool(d.get("left"), src, what + ".left"),
                        _bool(d.get("right"), src, what + ".right"),
                    )
                )
            elif m.kind == "observe":
                steps.append(
                    Observe(
                        m.t,
                        _int_list(d.get("ids", []), src, what + ".ids", MAX_IDS_PER_OBSERVATION),
                        _int_list(d.get("cameras", []), src, what + ".cameras", 64),
                        int(_num(d.get("snapshot", 0), src, what + ".snapshot", -1, 1e9)),
                        int(m.waypoint),
                        _sightings(d.get("sightings"), src, what + ".sightings"),
                    )
                )
            elif m.kind == "waypoint":
                tgt = d.get("target")
                if not (isinstance(tgt, list) and len(tgt) == 2):
                    raise InputError(src, "expected target [x, y]", what + ".target")
                err = d.get("error_m")
                est = d.get("estimate")
                wps.append(
                    WaypointEvent(
                        m.t,
                        _waypoint(m.waypoint, src, what, n_waypoints),
                        (_num(tgt[0], src, what), _num(tgt[1], src, what)),
                        None if err is None else _num(err, src, what + ".error_m", 0.0),
                        tuple(_num(v, src, what) for v in est)
                        if isinstance(est, list) and len(est) == 3
                        else None,
                    )
                )
            elif m.kind in ("done", "failure"):
                outcome = {
                    "ok": m.kind == "done",
                    "reason": str(d.get("reason", ""))[:500],
                    "failed_at": -1
                    if m.kind == "done"
                    else _waypoint(m.waypoint, src, what, n_waypoints, -1),
                }
        elif isinstance(m, FilterEstimate) and (not live_name or m.filter == live_name):
            _num(m.t, src, f"filter_state[t={m.t:.3f}].t", -MAX_RUN_S, MAX_RUN_S)
            steps.append(EstimatePoint(m.t, np.asarray(m.mean, dtype=float)))
        if len(steps) > MAX_STEPS:
            raise InputError(src, f"more than {MAX_STEPS} filter steps")
    return steps, wps, outcome


def load_inputs(
    path: str | Path, include_images: bool = False, force: bool = False
) -> ReplayInputs:
    """Read a recording and everything a replay needs; InputError for anything wrong.
    ``force`` uses the placement and configs of damaged attachments (their CRC fails)."""
    from runtime.recording import load_run_context, read_recording
    from runtime.robot_config import RobotConfig, default_robot_config

    rec = read_recording(path, include_images=include_images)
    src = str(rec.path)
    tmp = tempfile.TemporaryDirectory(prefix="rctag-replay-")
    site, placement, robot_cfg, filter_cfg = load_run_context(rec, tmp.name, force=force)
    if robot_cfg:
        from placement.validation import validate

        robot = validate(RobotConfig, robot_cfg, f"{src}: attachments.robot.yaml")
    else:
        robot = default_robot_config()
    mode = rec.metadata.get("mode", "sim")
    if mode not in ("sim", "hardware"):
        raise InputError(src, f"unknown run mode {mode[:40]!r}", "metadata.rctag.mode")
    steps, wps, outcome = extract_steps(rec, n_waypoints=len(site.waypoints))
    if not any(isinstance(s, EstimatePoint) for s in steps):
        raise InputError(src, "the recording holds no filter estimates of its run", "nav_events")
    gts = [m for m in rec.messages if isinstance(m, GroundTruth)]
    truth = (
        np.array([(g.t, g.x, g.y, g.theta) for g in gts], dtype=float) if gts else np.zeros((0, 4))
    )
    if len(truth):
        bad = ~np.isfinite(truth).all(axis=1)
        if bad.any():
            # NaN truth once made every waypoint error NaN, which no threshold rejects
            t_bad = truth[int(np.argmax(bad)), 0]
            raise InputError(
                src, f"ground truth is not a finite pose (at t={t_bad:.3f})", "ground_truth"
            )
        truth = truth[np.argsort(truth[:, 0], kind="stable")]
    seed = rec.seed if rec.seed is not None else 0
    return ReplayInputs(
        path=rec.path,
        site=site,
        placement=placement,
        robot=robot,
        rig=robot.rig(),
        filter_config=filter_cfg or {"base": rec.metadata.get("filter", "thesis")},
        filter_name=rec.metadata.get("filter", "live"),
        seed=seed,
        mode=mode,
        steps=steps,
        waypoints=wps,
        truth=truth,
        detections=[m for m in rec.messages if isinstance(m, TagDetections)],
        outcome=outcome,
        duration_s=float(rec.end_t),
        truncated=bool(rec.truncated),
        tmpdir=tmp,
        recording=rec,
    )
