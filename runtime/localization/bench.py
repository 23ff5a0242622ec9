"""Benchmark: one predict + marker update + resample, numba filter vs plain vectorized numpy.

    python -m runtime.localization.bench            # table
    python -m runtime.localization.bench --json     # machine-readable

Scenario: the real Intel Research Lab map (bundled as placement/data/maps/intel.yaml, 0.05 m
cells); M markers on wall cells within 8 m of a free pose, facing
into the room; the thesis config (uniform visibility, five 57° cameras, 'fov' rule,
low-variance resampling every update) with N particles in a Gaussian cloud (σ 0.3 m, 0.1 rad)
around that pose; each step is predict(±0.1 m, ±0.05 rad) alternating in sign (so the cloud
stays put), an update with the markers seen from the true pose, and a resample.
Both versions run in the same process, one after the other, single-threaded; numba is warmed
up first and its compile/cache-load time is reported separately.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time

import numpy as np

from placement.bundled_maps import bundled_map
from placement.occupancy import OccupancyMap
from placement.placement_file import Marker
from placement.site import MarkerModel, Site, wall_distance

from .config import load_filter_config
from .fov import CameraFov
from .motion import sample_motion_numpy
from .observation import marker_likelihood_numpy
from .particle_filter import ParticleFilter, fov_arrays

_DISK = MarkerModel(math.pi, 0.0, 6.0)
INTEL = bundled_map("intel")


SCENARIOS = ("dense", "spread")


def scenario(m: int, seed: int = 0, kind: str = "dense"):
    """``dense``: all M markers within 6 m of the pose, in its line of sight and facing it (the
    worst case: every particle has every marker in range). ``spread``: M markers on wall cells
    within 15 m, facing into the room (along the wall-distance gradient), as a placement along
    a route would put them."""
    occ = OccupancyMap.load(INTEL)
    rng = np.random.default_rng(seed)
    dist = wall_distance(occ)
    # robot pose: a free cell well away from walls, near the middle of the map
    rr, cc = np.nonzero(dist > 0.8)
    mid = np.array(occ.shape) / 2
    k = np.argmin((rr - mid[0]) ** 2 + (cc - mid[1]) ** 2)
    x0, y0 = occ.cell_to_world(rr[k], cc[k])
    # wall cells (free, touching a wall) within 6 m that the pose can see, facing the pose
    from placement.visibility import visible_mask_for_points

    wr, wc = np.nonzero(occ.free & (dist <= occ.resolution * 1.01))
    wx, wy = occ.cell_to_world(wr, wc)
    if kind == "spread":
        gy, gx = np.gradient(dist)
        near = np.flatnonzero(np.hypot(wx - x0, wy - y0) < 15.0)
        pick = rng.choice(near, size=m, replace=False)
        markers = [
            Marker(
                i, float(wx[p]), float(wy[p]), float(math.atan2(gy[wr[p], wc[p]], gx[wr[p], wc[p]]))
            )
            for i, p in enumerate(pick)
        ]
        return Site("bench", occ, np.array([[x0, y0]]), (float(x0), float(y0), 0.0)), markers
    near = np.flatnonzero(np.hypot(wx - x0, wy - y0) < 6.0)
    free = occ.free
    seen = np.array(
        [
            visible_mask_for_points(
                occ, wx[p], wy[p], 0.0, _DISK, np.array([x0]), np.array([y0]), free
            )[0]
            for p in near
        ],
        dtype=bool,
    )
    cand = near[seen] if seen.sum() >= m else near
    pick = rng.choice(cand, size=m, replace=cand.size < m)
    markers = [
        Marker(i, float(wx[p]), float(wy[p]), float(math.atan2(y0 - wy[p], x0 - wx[p])))
        for i, p in enumerate(pick)
    ]
    site = Site("bench", occ, np.array([[x0, y0]]), (float(x0), float(y0), 0.0))
    return site, markers


def _seen(flt: ParticleFilter, pose, fov) -> list[int]:
    ras = flt.models.markers.rasters
    occ = flt.site.map
    row, col = occ.world_to_cell(pose[0], pose[1])
    yaw, half, rng_ = fov_arrays(fov, flt.site.marker_model.R)
    out = []
    for j in range(ras.m):
        if ras.lookup(j, np.array([row]), np.array([col]))[0] <= 0:
            continue
        b = math.atan2(ras.my[j] - pose[1], ras.mx[j] - pose[0]) - pose[2]
        if any(abs((b - y + math.pi) % (2 * math.pi) - math.pi) <= h for y, h in zip(yaw, half)):
            out.append(int(ras.ids[j]))
    return out


def _numpy_step(parts, w, cfg, rng, sign, ras, z, yaw, half, max_range, table):
    sample_motion_numpy(parts, 0.1 * sign, 0.05 * sign, cfg, rng)
    w = w * marker_likelihood_numpy(parts, ras, z, cfg.undetected_rule, yaw, half, max_range, table)
    w /= w.sum()
    pos = (rng.random() + np.arange(len(w))) / len(w)
    idx = np.minimum(np.searchsorted(np.cumsum(w), pos), len(w) - 1)
    return parts[idx], np.full(len(w), 1.0 / len(w))


def sighting_loglik_numpy(parts: np.ndarray, meas: np.ndarray, use_range: bool) -> np.ndarray:
    """The geometric models' log-likelihood (:mod:`.models.sighting_kernel`) in plain numpy,
    vectorized over particles × sightings: the baseline of the numba kernel."""
    th = parts[:, 2:3] + meas[None, :, 2]
    cc, sc = np.cos(th), np.sin(th)
    dx = meas[None, :, 0] - (parts[:, 0:1] + meas[None, :, 3] * cc)
    dy = meas[None, :, 1] - (parts[:, 1:2] + meas[None, :, 3] * sc)
    d = np.maximum(np.hypot(dx, dy), 1e-6)
    ux = cc * meas[None, :, 4] - sc * meas[None, :, 5]
    uy = sc * meas[None, :, 4] + cc * meas[None, :, 5]
    chord2 = 2.0 * (1.0 - (ux * dx + uy * dy) / d)
    sb, sr = meas[None, :, 7], meas[None, :, 8]
    lg = -0.5 * chord2 / sb**2 - np.log(sb) - 0.5 * math.log(2 * math.pi)
    if use_range:
        lg = lg - 0.5 * (meas[None, :, 6] - d) ** 2 / sr**2 - np.log(sr)
        lg = lg - 0.5 * math.log(2 * math.pi)
    eps, lu = meas[None, :, 9], meas[None, :, 10]
    return np.logaddexp(np.log1p(-eps) + lg, np.log(eps) + lu).sum(axis=1)


def _snapshot_sightings(site, markers, pose, views):
    """The sightings the five cameras would make from ``pose``: every marker within R whose
    projected tag lies inside a camera's image and faces it (noise-free corners)."""
    from .marker_geometry import tag_centres
    from .sighting import Sighting, project_tag_corners

    centres = tag_centres(site.map, markers, tag_size=site.marker_model.tag_size)
    mm = site.marker_model
    out = []
    for k, mk in enumerate(markers):
        if math.hypot(centres[k][0] - pose[0], centres[k][1] - pose[1]) > mm.R:
            continue
        b = math.atan2(pose[1] - centres[k][1], pose[0] - centres[k][0])
        if math.cos(b - mk.theta) < 0.3:
            continue  # the tag does not face the robot
        for v in views:
            q = project_tag_corners(v, pose, centres[k], mk.theta, mm.tag_size, mm.mount_height)
            if q is None or q.min() < 0 or q[:, 0].max() >= v.width or q[:, 1].max() >= v.height:
                continue
            out.append(Sighting(mk.id, v.index, tuple(q.ravel())))
    return out


def run_geometric(ns=(5000,), ms=(25,), reps=40, kinds=SCENARIOS, model="range-bearing") -> list:
    """One step (predict, geometric update, resample) of ``model``: numba vs plain numpy."""
    from runtime.camera_models import thesis_rig

    from .sighting import Observation, camera_views

    views = camera_views(thesis_rig())
    rows = []
    for kind, m in [(k, m) for k in kinds for m in ms]:
        site, markers = scenario(m, kind=kind)
        ss = _snapshot_sightings(site, markers, site.start, views)
        obs = Observation(tuple(ss), tuple(range(len(views))), views)
        for n in ns:
            cfg = load_filter_config(
                {"base": model, "n_particles": n, "start_sigma": [0.3, 0.3, 0.1],
                 "resample_when": "always"}
            )  # fmt: skip
            flt = ParticleFilter(cfg, site, markers, seed=1)
            mdl = flt.models.markers
            flt.update(obs)  # warm
            ours, base = [], []
            meas = mdl.measurement_rows(obs)
            rng = np.random.default_rng(1)
            for r in range(reps):
                s = 1.0 if r % 2 == 0 else -1.0
                c = time.thread_time()
                flt.predict(0.1 * s, 0.05 * s)
                flt.update(obs)
                ours.append((time.thread_time() - c) * 1e3)
                parts, w = flt.parts.copy(), flt.w.copy()
                c = time.thread_time()
                sample_motion_numpy(parts, 0.1 * s, 0.05 * s, cfg, rng)
                ll = sighting_loglik_numpy(parts, meas, mdl.use_range)
                w = w * np.exp(ll - ll.max())
                w /= w.sum()
                pos = (rng.random() + np.arange(len(w))) / len(w)
                idx = np.minimum(np.searchsorted(np.cumsum(w), pos), len(w) - 1)
                parts = parts[idx]
                base.append((time.thread_time() - c) * 1e3)
            o, b = statistics.median(ours), statistics.median(base)
            rows.append({
                "model": model, "scenario": kind, "n": n, "markers": m, "sightings": len(ss),
                "ours_cpu_ms_median": round(o, 4), "numpy_cpu_ms_median": round(b, 4),
                "speedup_cpu": round(b / o, 2),
            })  # fmt: skip
    return rows


def run(ns=(1000, 5000, 20000), ms=(10, 25, 50), reps=40, progress=True, kinds=SCENARIOS) -> dict:
    fov = CameraFov.ring(5, 28.5)
    rows = []
    t0 = time.perf_counter()
    cfg0 = load_filter_config({"base": "thesis", "n_particles": 100})
    site0, mk0 = scenario(10)
    warm = ParticleFilter(cfg0, site0, mk0, seed=0)
    warm.predict(0.1, 0.05)
    warm.update_markers([0], fov=fov)
    warm.estimate()
    compile_s = time.perf_counter() - t0
    for kind, m in [(k, m) for k in kinds for m in ms]:
        site, markers = scenario(m, kind=kind)
        for n in ns:
            if progress:
                print(f"  {kind}: N={n} markers={m} ...", file=sys.stderr, flush=True)
            cfg = load_filter_config(
                {"base": "thesis", "n_particles": n, "start_sigma": [0.3, 0.3, 0.1]}
            )
            flt = ParticleFilter(cfg, site, markers, seed=1)
            det = _seen(flt, site.start, fov)
            cix = flt.models.markers.cells
            row, col = site.map.world_to_cell(flt.parts[:, 0], flt.parts[:, 1])
            ok = site.map.in_bounds(row, col)
            cell = row[ok] * site.map.shape[1] + col[ok]
            in_range = float(np.mean(cix.indptr[cell + 1] - cix.indptr[cell]))
            flt.update_markers(det, fov=fov)  # warm
            ours, ours_cpu = [], []
            for r in range(reps):
                s = 1.0 if r % 2 == 0 else -1.0
                a, c = time.perf_counter(), time.thread_time()
                flt.predict(0.1 * s, 0.05 * s)
                flt.update_markers(det, fov=fov)
                ours_cpu.append((time.thread_time() - c) * 1e3)
                ours.append((time.perf_counter() - a) * 1e3)
            # plain numpy, same scenario and start
            rng = np.random.default_rng(1)
            flt.reset()
            parts, w = flt.parts.copy(), flt.w.copy()
            z = np.zeros(len(markers), np.int8)
            for i in det:
                z[flt.id_index[i]] = 1
            yaw, half, max_range = fov_arrays(fov, site.marker_model.R)
            sector = flt.models.markers
            table = sector.table
            base, base_cpu = [], []
            for r in range(max(5, reps // 4) if n >= 20000 else reps):
                s = 1.0 if r % 2 == 0 else -1.0
                a, c = time.perf_counter(), time.thread_time()
                parts, w = _numpy_step(
                    parts, w, cfg, rng, s, sector.rasters, z, yaw, half, max_range, table
                )
                base_cpu.append((time.thread_time() - c) * 1e3)
                base.append((time.perf_counter() - a) * 1e3)
            mo, mb = statistics.median(ours), statistics.median(base)
            co, cb = statistics.median(ours_cpu), statistics.median(base_cpu)
            rows.append(
                {
                    "scenario": kind,
                    "n": n,
                    "markers": m,
                    "detected": len(det),
                    "markers_in_reach_per_particle": round(in_range, 1),
                    "ours_cpu_ms_median": round(co, 4),
                    "numpy_cpu_ms_median": round(cb, 4),
                    "speedup_cpu": round(cb / co, 2),
                    "ours_wall_ms_median": round(mo, 4),
                    "numpy_wall_ms_median": round(mb, 4),
                    "speedup_wall": round(mb / mo, 2),
                    "ours_reps": len(ours),
                    "numpy_reps": len(base),
                }
            )
    return {
        "map": "intel (bundled)",
        "config": "thesis (uniform visibility, fov rule with 5 cameras, low-variance resampling)",
        "threads": 1,
        "numba_warmup_s": round(compile_s, 3),
        "goal": "N=5000, 25 markers: <= 1 ms median (spread), <= 2 ms (dense)",
        "rows": rows,
        "geometric": run_geometric((5000,), (25,), reps, kinds),
    }


def main(argv=None) -> int:
    from plumbing.cli_parser import OneLineParser

    ap = OneLineParser(
        prog="python -m runtime.localization.bench",
        description=__doc__.split("\n")[0],
        epilog="example: python -m runtime.localization.bench --reps 20 --json\n"
        "         python -m runtime.localization.bench --n 5000 --markers 25 --scenario dense",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    ap.add_argument("--reps", type=int, default=40, help="timed steps per cell (default 40)")
    ap.add_argument(
        "--scenario", choices=(*SCENARIOS, "both"), default="both", help="marker layout"
    )
    ap.add_argument("--n", type=int, nargs="+", default=[1000, 5000, 20000], help="particles")
    ap.add_argument("--markers", type=int, nargs="+", default=[10, 25, 50], help="marker counts")
    args = ap.parse_args(argv)
    if not 3 <= args.reps <= 10_000:
        ap.error("--reps must be in 3..10000")
    kinds = SCENARIOS if args.scenario == "both" else (args.scenario,)
    # Bounded so a typo cannot ask for gigabytes of particles.
    if not (min(args.n) >= 1 and max(args.n) <= 1_000_000):
        ap.error("--n must be in 1..1000000")
    if not (min(args.markers) >= 1 and max(args.markers) <= 200):
        ap.error("--markers must be in 1..200")
    out = run(ns=tuple(args.n), ms=tuple(args.markers), reps=args.reps, kinds=kinds)
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"map: {out['map']}\nconfig: {out['config']}")
    print(f"numba warm-up (compile or cache load): {out['numba_warmup_s']:.2f} s; single thread")
    print(
        "medians in ms; cpu = this thread's CPU time (robust on a shared machine), wall = elapsed"
    )
    print("reach = markers within R of a particle's cell (mean); seen = detected from the pose")
    print(
        f"{'scenario':>8} {'N':>6} {'markers':>7} {'reach':>5} {'seen':>4} | "
        f"{'numba cpu':>9} {'numpy cpu':>9} {'ratio':>6} | "
        f"{'numba wall':>10} {'numpy wall':>10} {'ratio':>6}"
    )
    for r in out["rows"]:
        print(
            f"{r['scenario']:>8} {r['n']:>6} {r['markers']:>7} "
            f"{r['markers_in_reach_per_particle']:>5.1f} {r['detected']:>4} | "
            f"{r['ours_cpu_ms_median']:>9.3f} "
            f"{r['numpy_cpu_ms_median']:>9.3f} {r['speedup_cpu']:>6.1f} | "
            f"{r['ours_wall_ms_median']:>10.3f} {r['numpy_wall_ms_median']:>10.3f} "
            f"{r['speedup_wall']:>6.1f}"
        )
    print("geometric models (predict + range-bearing update + resample), thread CPU ms:")
    for r in out["geometric"]:
        print(
            f"{r['scenario']:>8} {r['n']:>6} {r['markers']:>7} sightings {r['sightings']:>3} | "
            f"numba {r['ours_cpu_ms_median']:>7.3f}  numpy {r['numpy_cpu_ms_median']:>7.3f}  "
            f"ratio {r['speedup_cpu']:>5.1f}"
        )
    print(out["goal"])
    return 0


if __name__ == "__main__":
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    sys.exit(main())
