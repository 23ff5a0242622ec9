"""FilterEstimate, under the filter's prefix (``""`` or ``/filters/<name>``):
``.../estimate`` (geometry_msgs/PoseWithCovarianceStamped), ``.../particles``
(geometry_msgs/PoseArray, subsampled, at most every ``particles_period_s``) with
``.../particles/points`` (sensor_msgs/PointCloud2 with the weights, which Rerun's MCAP importer
draws), ``.../filter_state`` (rctag_msgs/FilterState: the exact mean and covariance, ESS,
spread, timings, the particles' weights) and the growing ``.../trajectory`` (nav_msgs/Path,
also as points); map→odom on ``/tf`` for the untemplated prefix.  Read back from
``filter_state`` with the particles of the same stamp.  Rerun: the estimate's arrow, its 2σ
ellipse, the particles coloured by weight, the trajectory and the spread/ESS/error plots."""

from __future__ import annotations

import json
import math

import numpy as np

from runtime.messages import FilterEstimate
from runtime.recording.geometry import compose, inverse, quat_to_yaw, subsample_indices, yaw_to_quat
from runtime.recording.kinds.base import Later, MessageKind, Topic
from runtime.recording.kinds.ground_truth import TRUTH
from runtime.recording.kinds.odometry import LAST as LAST_ODOM
from runtime.recording.kinds.ros import (
    MAP_FRAME,
    ODOM_FRAME,
    cov6,
    header,
    jsonable,
    loads_dict,
    point_cloud,
    pose2d,
    transform,
)

ESTIMATE = Topic("{prefix}/estimate", "geometry_msgs/msg/PoseWithCovarianceStamped")
PARTICLES = Topic("{prefix}/particles", "geometry_msgs/msg/PoseArray")
PARTICLES_POINTS = Topic("{prefix}/particles/points", "sensor_msgs/msg/PointCloud2")
FILTER_STATE = Topic("{prefix}/filter_state", "rctag_msgs/msg/FilterState")
TRAJECTORY = Topic("{prefix}/trajectory", "nav_msgs/msg/Path")
TRAJECTORY_POINTS = Topic("{prefix}/trajectory/points", "sensor_msgs/msg/PointCloud2")
PARTICLES_SENT = "filter.particles_t"  # memo key: prefix (or entity) -> run time of the last ones
PARTICLES_READ = "filter.particles"  # reader memo: (prefix, log time) -> (N, 3) particles


def estimate(m: FilterEstimate, ns: int) -> dict:
    x, y, th = (float(v) for v in np.asarray(m.mean, dtype=float)[:3])
    return {
        "header": header(ns, MAP_FRAME),
        "pose": {"pose": pose2d(x, y, th), "covariance": cov6(m.cov)},
    }


def particles(m: FilterEstimate, ns: int, max_particles: int) -> tuple[dict, np.ndarray]:
    """PoseArray of at most ``max_particles`` particles and the indices it kept."""
    p = np.asarray(m.particles, dtype=float)
    keep = subsample_indices(len(p), max_particles)
    poses = [pose2d(a, b, c) for a, b, c in p[keep, :3]]
    return {"header": header(ns, MAP_FRAME), "poses": poses}, keep


def filter_state(m: FilterEstimate, ns: int, weights: np.ndarray | None) -> dict:
    n = 0 if m.particles is None else len(m.particles)
    return {
        "header": header(ns, MAP_FRAME),
        "t": float(m.t),
        "filter": str(m.filter),
        "mean": np.asarray(m.mean, dtype=float).reshape(-1)[:3].tolist(),
        "cov": np.asarray(m.cov, dtype=float).reshape(-1)[:9].tolist(),
        "ess": float(m.ess),
        "spread": float(m.spread),
        "timing_ms_json": json.dumps(jsonable(m.timing_ms), sort_keys=True),
        "n_particles": n,
        "weights": [] if weights is None else np.asarray(weights, dtype=np.float32),
    }


def to_ros(out, m: FilterEstimate, ns: int) -> None:
    t = float(m.t)
    prefix = out.prefix_for(m.filter)
    out.write(ESTIMATE, estimate(m, ns), ns, None, ESTIMATE.name(prefix=prefix))
    weights = None
    sent = out.memo.setdefault(PARTICLES_SENT, {})
    last = sent.get(prefix)
    if (
        m.particles is not None
        and len(m.particles)
        and (last is None or t - last >= out.particles_period_s)
    ):
        arr, keep = particles(m, ns, out.particles_max)
        out.write(PARTICLES, arr, ns, None, PARTICLES.name(prefix=prefix))
        w = np.ones(len(m.particles)) if m.weights is None else np.asarray(m.weights, float)
        weights = w[keep]
        sent[prefix] = t
        pts = np.asarray(m.particles, dtype=float)[keep, :3].copy()
        pts[:, 2] = 0.0  # theta is no height
        cloud = point_cloud(ns, pts, weights)
        out.write(PARTICLES_POINTS, cloud, ns, None, PARTICLES_POINTS.name(prefix=prefix))
    state = filter_state(m, ns, weights)
    out.write(FILTER_STATE, state, ns, None, FILTER_STATE.name(prefix=prefix))
    x, y, th = (float(v) for v in np.asarray(m.mean, dtype=float)[:3])
    out.append_traj(TRAJECTORY, TRAJECTORY_POINTS, prefix, ns, x, y, th)
    if out.drives_tf:  # one tree, one map→odom: the run's own filter
        o = out.memo.get(LAST_ODOM)
        odom = (0.0, 0.0, 0.0) if o is None else (o.x, o.y, o.theta)
        mx, my, mth = compose((x, y, th), inverse(odom))
        out.write_tf(transform(ns, MAP_FRAME, ODOM_FRAME, mx, my, 0.0, yaw_to_quat(mth)), ns)


def from_ros(ctx, topic, params, record, s):
    prefix = params["prefix"]
    if topic is PARTICLES:
        p = [(p.position.x, p.position.y, quat_to_yaw(p.orientation)) for p in s.poses]
        key = (prefix, record.log_time)
        ctx.memo.setdefault(PARTICLES_READ, {})[key] = np.asarray(p, dtype=float).reshape(-1, 3)
        return None

    def make() -> FilterEstimate:
        p = ctx.memo.get(PARTICLES_READ, {}).get((prefix, record.log_time))
        w = (
            np.asarray(s.weights, dtype=float)
            if p is not None and len(s.weights) == len(p)
            else None
        )
        mean = np.asarray(s.mean, dtype=float)
        if mean.shape != (3,):
            raise ValueError("a filter mean that is not (x, y, theta)")
        return FilterEstimate(
            t=float(s.t),
            filter=str(s.filter),
            mean=mean,
            cov=np.asarray(s.cov, dtype=float).reshape(3, 3),
            ess=float(s.ess),
            spread=float(s.spread),
            particles=p,
            weights=w,
            timing_ms=loads_dict(s.timing_ms_json),
        )

    return Later(make)


def _ellipse(x: float, y: float, cov: np.ndarray, n_sigma: float = 2.0) -> np.ndarray:
    from runtime.recording.rerun_draw import FLOOR_Z, xyz

    vals, vecs = np.linalg.eigh(0.5 * (cov + cov.T))
    vals = np.sqrt(np.clip(vals, 0.0, None)) * n_sigma
    a = np.linspace(0, 2 * math.pi, 25)
    pts = (vecs @ (vals[:, None] * np.stack([np.cos(a), np.sin(a)]))).T
    return xyz(x + pts[:, 0], y + pts[:, 1], FLOOR_Z)


def rerun(lg, m: FilterEstimate, t: float) -> None:
    import rerun as rr

    from runtime.recording.rerun_draw import (
        FLOOR_Z,
        MAP,
        PLOTS,
        entity_name,
        heading,
        weight_colors,
        xyz,
        yaw_quat,
    )

    name = entity_name(m.filter)
    color = lg.filter_color(name)
    base = f"{MAP}/filters/{name}"
    x, y, th = (float(v) for v in np.asarray(m.mean, dtype=float)[:3])
    lg.append_traj(f"{base}/trajectory", x, y)
    if not lg.due(base, t, force=m.particles is not None):
        return
    arrow = rr.Arrows3D(
        vectors=heading(th), origins=xyz([x], [y], FLOOR_Z), colors=[color], labels=[m.filter]
    )
    lg.log(f"{base}/estimate", arrow)
    # the robot (and its cameras) where the first filter drawn puts it
    if lg.memo.setdefault("filter.base", name) == name:
        lg.log(f"{MAP}/base_link", rr.Transform3D(translation=[x, y, 0.0], quaternion=yaw_quat(th)))
    cov = np.asarray(m.cov, dtype=float).reshape(3, 3)[:2, :2]
    lg.log(
        f"{base}/covariance",
        rr.LineStrips3D([_ellipse(x, y, cov)], colors=[color], radii=0.01),
    )
    sent = lg.memo.setdefault(PARTICLES_SENT, {})
    last = sent.get(name)
    if (
        m.particles is not None
        and len(m.particles)
        and (last is None or t - last >= lg.particles_period_s)
    ):
        P = np.asarray(m.particles, dtype=float)
        keep = subsample_indices(len(P), lg.particles_max)
        w = np.ones(len(P)) if m.weights is None else np.asarray(m.weights, dtype=float)
        lg.log(
            f"{base}/particles",
            rr.Points3D(
                xyz(P[keep, 0], P[keep, 1], FLOOR_Z), radii=0.02, colors=weight_colors(w[keep])
            ),
        )
        sent[name] = t
    lg.scalar(f"{PLOTS}/spread/{name}", t, float(m.spread))
    lg.scalar(f"{PLOTS}/ess/{name}", t, float(m.ess))
    truth = lg.memo.get(TRUTH)
    if truth is not None:
        lg.scalar(f"{PLOTS}/error/{name}", t, math.hypot(x - truth.x, y - truth.y))


KIND = MessageKind(
    FilterEstimate,
    (ESTIMATE, PARTICLES, PARTICLES_POINTS, FILTER_STATE, TRAJECTORY, TRAJECTORY_POINTS),
    to_ros,
    (FILTER_STATE, PARTICLES),
    from_ros,
    rerun,
)
