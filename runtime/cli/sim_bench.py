"""``robot-sim bench``: camera-frame render time and physics/emulator speed (issue §7 goals)."""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time

EPILOG = """examples:
  robot-sim bench
  robot-sim bench --json --frames 200

Render: one 640x480 frame of the bundled ECS placement (cd.yaml, or the built-in corridor when
it is missing), every camera of the rig, at poses along the route (goal: <= 5 ms median).  The
figure includes the MJPG encode and decode.  Printed beside it, as baselines on the same frames:
the JPEG round trip alone (the floor any renderer pays), the RCTag detector, and the optional
colour frames.  Wall-clock medians; on a shared machine the CPU-time median is printed too.
Physics: runtime.sim.bench.physics_speed() (world + Create + gyro on ptys, goal >= 100x).
"""

GOAL_RENDER_MS = 5.0
GOAL_PHYSICS_RATIO = 100.0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "bench",
        help="benchmark: render time per camera frame and physics speed",
        description="Measure the camera renderer (ms per 640x480 frame) and the physics + "
        "emulators (simulated seconds per wall second).",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--frames", type=int, default=100, help="frames to render (default 100)")
    p.add_argument("--physics-seconds", type=float, default=10.0, help="sim seconds to step")
    p.add_argument("--no-physics", action="store_true", help="skip the physics benchmark")
    p.set_defaults(func=run)


def _scene():
    from runtime.sim.camera_render import scene_from_placement

    try:
        from placement.placement_file import load_placement

        pl = load_placement("cd.yaml")
        return scene_from_placement(pl), pl.site.waypoints, "cd.yaml"
    except Exception:  # noqa: BLE001 -- any problem with the bundled file: use the corridor
        import numpy as np

        from placement.placement_file import Marker
        from runtime.sim.camera_render import build_scene
        from runtime.sim.default_world import corridor_site

        site = corridor_site()
        ms = [Marker(int(i), 2.0 + 2.0 * k, 0.12, math.pi / 2) for k, i in enumerate((5, 6, 7))]
        sc = build_scene(site.map, ms)
        return sc, np.asarray(site.waypoints), "corridor"


def render_bench(frames: int = 100) -> dict:
    import cv2
    import numpy as np

    import codec
    from runtime.camera_models import thesis_rig
    from runtime.sim.camera_render import CameraRenderer

    scene, wps, name = _scene()
    rig = thesis_rig()
    rens = [CameraRenderer(scene, m.model, seed=m.index) for m in rig]
    rens_color = [CameraRenderer(scene, m.model, seed=m.index, color=True) for m in rig]
    # poses along the route (interpolated), headings along it
    pts = []
    for a, b in zip(wps[:-1], wps[1:]):
        for s in np.linspace(0, 1, 6, endpoint=False):
            p = a + s * (b - a)
            pts.append((p[0], p[1], math.atan2(b[1] - a[1], b[0] - a[0])))
    if not pts:
        pts = [(wps[0][0], wps[0][1], 0.0)]
    # warm-up (numba compile / cache load)
    x, y, _, yaw = rig.camera_pose(pts[0], 0)
    rens[0].render(x, y, yaw)
    rens_color[0].render(x, y, yaw)
    render_ms, cpu_ms, color_ms, jpeg_ms, detect_ms = [], [], [], [], []
    dets = {n: codec.Detector("rctag", profile=n) for n in ("MLC3000", "LC310")}
    for k in range(frames):
        pose = pts[k % len(pts)]
        i = k % len(rig)
        x, y, _, yaw = rig.camera_pose(pose, i)
        c0, t0 = time.process_time(), time.perf_counter()
        f = rens[i].render(x, y, yaw, velocity=(0.3, 0.0), mount_yaw=rig[i].yaw)
        render_ms.append(1e3 * (time.perf_counter() - t0))
        cpu_ms.append(1e3 * (time.process_time() - c0))
        if k % 5 == 0:  # baselines on every fifth frame (the detector is slow)
            t0 = time.perf_counter()
            rens_color[i].render(x, y, yaw, velocity=(0.3, 0.0), mount_yaw=rig[i].yaw)
            color_ms.append(1e3 * (time.perf_counter() - t0))
            # the same MJPG path the renderer takes for its grey frames
            luma = np.ascontiguousarray(f[..., 0])
            t0 = time.perf_counter()
            q = [cv2.IMWRITE_JPEG_QUALITY, rig[i].model.jpeg_quality]
            ok, buf = cv2.imencode(".jpg", luma, q)
            cv2.cvtColor(cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE), cv2.COLOR_GRAY2BGR)
            jpeg_ms.append(1e3 * (time.perf_counter() - t0))
            t0 = time.perf_counter()
            dets[rig[i].model.name].detect(f)
            detect_ms.append(1e3 * (time.perf_counter() - t0))
    med = statistics.median(render_ms)
    cmed = statistics.median(color_ms)
    jmed = statistics.median(jpeg_ms)
    dmed = statistics.median(detect_ms)
    return {
        "scene": name,
        "frames": frames,
        "width": rig[0].model.width,
        "height": rig[0].model.height,
        "render_ms_median": round(med, 3),
        "render_ms_p90": round(float(np.percentile(render_ms, 90)), 3),
        "render_ms_min": round(min(render_ms), 3),
        "render_cpu_ms_median": round(statistics.median(cpu_ms), 3),
        "render_color_ms_median": round(cmed, 3),
        "jpeg_roundtrip_ms_median": round(jmed, 3),
        "detector_ms_median": round(dmed, 3),
        "render_over_jpeg_ratio": round(med / jmed, 2),
        "color_over_grey_ratio": round(cmed / med, 2),
        "render_over_detector_ratio": round(med / dmed, 3),
        "goal_ms": GOAL_RENDER_MS,
        "load_average_1min": round(os.getloadavg()[0], 2),
        "cpu_count": os.cpu_count(),
        "meets_goal": med <= GOAL_RENDER_MS,
    }


def run(args) -> int:
    from plumbing.errors import InputError

    if not 1 <= args.frames <= 100_000:
        raise InputError("<arg>", f"must be 1..100000, got {args.frames}", "frames")
    if not (math.isfinite(args.physics_seconds) and 0.1 <= args.physics_seconds <= 3600):
        raise InputError("<arg>", "must be 0.1..3600 s", "physics-seconds")
    print("bench: rendering ...", file=sys.stderr)
    out = {"render": render_bench(args.frames)}
    if args.no_physics:
        out["physics"] = None
    else:
        print("bench: stepping physics + emulators ...", file=sys.stderr)
        try:
            from runtime.sim.bench import physics_speed
        except ImportError as err:
            out["physics"] = {"error": f"runtime.sim.bench.physics_speed not available: {err}"}
        else:
            out["physics"] = physics_speed(seconds=args.physics_seconds)
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    r = out["render"]
    print(
        f"render ({r['scene']}, {r['width']}x{r['height']}, {r['frames']} frames): median "
        f"{r['render_ms_median']:.2f} ms (p90 {r['render_ms_p90']:.2f}, min "
        f"{r['render_ms_min']:.2f}; CPU time {r['render_cpu_ms_median']:.2f}); goal <= "
        f"{GOAL_RENDER_MS:.0f} ms: {'met' if r['meets_goal'] else 'NOT met'}"
    )
    print(
        f"  machine: {r['cpu_count']} CPUs, load average {r['load_average_1min']:.1f} "
        "(figures from a busy machine are inflated; the CPU-time median is less so)"
    )
    print(
        f"  colour frames (optional): median {r['render_color_ms_median']:.2f} ms "
        f"({r['color_over_grey_ratio']:.2f}x the grey default)"
    )
    print(
        f"  baselines on the same frames: JPEG encode+decode alone "
        f"{r['jpeg_roundtrip_ms_median']:.2f} ms "
        f"(render/JPEG = {r['render_over_jpeg_ratio']:.2f}x),"
        f" RCTag detector {r['detector_ms_median']:.2f} ms "
        f"(render/detector = {r['render_over_detector_ratio']:.2f}x)"
    )
    ph = out["physics"]
    if ph is None:
        print("physics: skipped")
    elif "error" in ph:
        print(f"physics: {ph['error']}")
    else:
        ratio = ph.get("realtime_ratio_median", float("nan"))
        print(
            f"physics + emulators: {ratio:.0f}x real time (median of {ph.get('repeats', '?')}; "
            f"physics alone {ph.get('physics_only_ratio_median', float('nan')):.0f}x); goal >= "
            f"{GOAL_PHYSICS_RATIO:.0f}x: {'met' if ratio >= GOAL_PHYSICS_RATIO else 'NOT met'}"
        )
    return 0
