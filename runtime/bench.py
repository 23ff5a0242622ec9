"""Pipeline benchmark: ``python -m runtime.bench [--json]`` (or ``robot-run --bench``).

Two measurements, each printed as medians with the baseline side by side:

1. **Simulated run speed.**  A simulated ``robot-run`` on the ECS site with ``cd.yaml`` (the
   first ``--waypoints`` waypoints; ``--waypoints 14`` is the whole 45 m route), with the MCAP
   recorder and the Rerun ``.rrd`` writer on.  Reports the real-time factor (simulated seconds
   per wall second of the run loop; the goal is >= 30x), the per-stage wall time (simulator
   stepping, serial reads, runtime work incl. detection, start-up), the detector's median time
   and any dropped bus/sink messages; and where the time went (``where_time_goes``): render,
   JPEG (the webcam's MJPG round trip, any encode for the recorder), detection, filter,
   recorder (CPU of each sink in the sinks' process, and of the thread that feeds it) and the
   pump (its phases, and the CPU of the event loop's thread), wall and CPU seconds.
   Baseline: the same run with the pump stepping one 5 ms tick at a time (``max_batch=1``)
   instead of up to the next wake-up.

2. **Frame -> detection latency** with five cameras streaming 640x480 at 30 fps (150 frames/s,
   frames rendered by the simulator beforehand so rendering does not count): each frame goes
   to the detection worker pool, newest frame wins per camera, and every frame is JPEG-encoded
   and published for the MCAP recorder.  Reports latency median/p95 (goal < 100 ms), detected
   frames per second, frames superseded before detection and recorder drops (goal 0).
   Baseline: detection inline on the event loop, as a naive pipeline would do it.

3. **CDR codec in the run** (``--codec``): the simulated run of 1. with the recorder encoding
   through our compiled codec (:mod:`runtime.recording.cdr`) and through ``mcap_ros2``'s
   dynamic encoder (the same bytes), with the sinks in their own process (the default) and on
   a thread of the run's process (where encoding competes with the event loop for the GIL).
   Reports the real-time factor of each and the ratios fast / mcap_ros2.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from plumbing.cli_parser import OneLineParser

EPILOG = """examples:
  python -m runtime.bench               # both benchmarks, a table
  python -m runtime.bench --json        # machine-readable
  python -m runtime.bench --waypoints 14 --skip-latency   # the whole 45 m route
  python -m runtime.bench --codec --skip-speed --skip-latency   # our CDR codec vs mcap_ros2's
"""


def _pct(xs, q) -> float | None:
    return round(float(np.percentile(xs, q)) * 1000.0, 2) if len(xs) else None


# --- 1. simulated run speed -------------------------------------------------------------------
def run_speed(
    waypoints: int,
    seed: int,
    max_batch: int | None,
    record: bool,
    codec: str = "fast",
    sink_mode: str = "process",
) -> dict:
    import os

    from placement.placement_file import load_placement
    from runtime.localization.config import DEFAULT_FILTER
    from runtime.lockstep import LockstepPump
    from runtime.pipeline.session import RunOptions, run_session
    from runtime.recording.mcap_writer import CODEC_ENV
    from runtime.robot_config import default_robot_config

    old_codec = os.environ.get(CODEC_ENV)
    os.environ[CODEC_ENV] = codec  # read by the recorder, also in its spawned process
    original = LockstepPump.__init__
    if max_batch is not None:

        def patched(self, *a, **kw):
            kw["max_batch"] = max_batch
            original(self, *a, **kw)

        LockstepPump.__init__ = patched
    try:
        with tempfile.TemporaryDirectory() as tmp:
            opts = RunOptions(
                placement=load_placement("cd.yaml"),
                robot=default_robot_config(),
                # robot-run's default filter: the run the real-time goal is about
                filter_config=DEFAULT_FILTER,
                filter_name=DEFAULT_FILTER,
                seed=seed,
                rerun="file" if record else "off",
                mcap_path=Path(tmp) / "bench.mcap" if record else None,
                rrd_path=Path(tmp) / "bench.rrd" if record else None,
                route_limit=waypoints,
                handle_signals=False,
                max_sim_s=7200.0,
                sink_mode=sink_mode,
            )
            import resource

            kids0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            rep = asyncio.run(run_session(opts))
            kids1 = resource.getrusage(resource.RUSAGE_CHILDREN)  # the sinks' process, joined
            sizes = {p.suffix: p.stat().st_size for p in Path(tmp).iterdir()}
    finally:
        LockstepPump.__init__ = original
        if old_codec is None:
            os.environ.pop(CODEC_ENV, None)
        else:
            os.environ[CODEC_ENV] = old_codec
    t = rep.timings
    run_wall = t["run_wall_s"]
    return {
        "ok": rep.outcome.ok,
        "reason": rep.outcome.reason,
        "waypoints": waypoints,
        "sim_s": round(rep.sim_s, 2),
        "run_wall_s": round(run_wall, 2),
        "startup_s": t["startup_s"],
        "realtime_factor": round(rep.sim_s / run_wall, 2),
        "run_cpu_s": t["run_cpu_s"],
        "children_cpu_s": round(
            kids1.ru_utime + kids1.ru_stime - kids0.ru_utime - kids0.ru_stime, 3
        )
        if record
        else None,
        "sim_s_per_cpu_s": round(rep.sim_s / max(1e-9, t["run_cpu_s"]), 2),
        "stages_s": {
            "simulator_step": t.get("pump_step_s"),
            "serial_read": t.get("pump_drain_s"),
            "runtime_and_detection": t.get("pump_settle_s"),
        },
        "where_time_goes": where_time_goes(t.get("stages", {})),
        "pump_ticks": t.get("pump_ticks"),
        "pump_steps": t.get("pump_steps"),
        "detect_ms_median": t.get("detect_ms_median"),
        "filter_ms_median": {
            k[len("filter_") : -len("_ms_median")]: v
            for k, v in t.items()
            if k.startswith("filter_") and k.endswith("_ms_median")
        },
        "snapshots": rep.counters["snapshots"],
        "dropped": rep.drops,
        "file_bytes": sizes,
    }


def where_time_goes(st: dict) -> dict:
    """The run summary's per-stage figures (:meth:`runtime.platform.run_stats.RunStats.stages`)
    as the benchmark reports them: per stage its wall seconds and, where it runs on a thread
    or process of its own, CPU seconds, summed over the run."""
    if not st:
        return {}
    pump = st.get("pump_wall_s", {})
    sinks = st.get("sinks_cpu_s", {})
    filt = st.get("filter_s", {})
    return {
        "render": {
            "wall_s": st.get("render_wall_s"),
            "cpu_s": st.get("render_cpu_s"),
            "ms_median": st.get("render_ms_median"),
        },
        "jpeg": {
            "camera_round_trip_wall_s": st.get("jpeg_wall_s"),
            "recorder_encode_wall_s": st.get("encode_wall_s"),
            "recorder_encoded_frames": st.get("encoded_frames"),
        },
        "detection": {
            "wall_s": st.get("detect_wall_s"),
            "cpu_s": st.get("detect_and_encode_cpu_s"),
        },
        "snapshots": {"wall_s": st.get("snapshots_wall_s")},
        "filter": {
            "wall_s": round(sum(filt.values()), 3),
            "by_step_s": filt,
            "calls": st.get("filter_calls"),
        },
        "recorder": {
            "cpu_s": round(sum(v for v in sinks.values() if v is not None), 3),
            "by_sink_cpu_s": sinks,
            "sender_thread_cpu_s": st.get("sinks_sender_cpu_s"),
        },
        "pump": {
            "wall_s": round(sum(pump.values()), 3),
            "by_phase_wall_s": pump,
            "counts": st.get("pump_counts"),
            "event_loop_thread_cpu_s": st.get("event_loop_cpu_s"),
        },
    }


def _stage_lines(w: dict) -> list[str]:
    if not w:
        return []
    keys = ("render", "jpeg", "detection", "filter", "recorder", "pump")
    r, j, d, f, rc, p = (w[k] for k in keys)
    ph = p["by_phase_wall_s"]
    return [
        f"    render     {r['wall_s']} s wall, {r['cpu_s']} s CPU ({r['ms_median']} ms/frame)",
        f"    JPEG       camera MJPG round trip {j['camera_round_trip_wall_s']} s wall; recorder "
        f"encode {j['recorder_encode_wall_s']} s ({j['recorder_encoded_frames']} frames)",
        f"    detection  {d['wall_s']} s wall, {d['cpu_s']} s CPU (with any encode); the run "
        f"waited {w['snapshots']['wall_s']} s for its snapshots (render + detection)",
        f"    filter     {f['wall_s']} s {f['by_step_s']}; calls {f['calls']}",
        f"    recorder   {rc['cpu_s']} s CPU in the sinks {rc['by_sink_cpu_s']}; sender thread "
        f"{rc['sender_thread_cpu_s']} s CPU",
        f"    pump       {p['wall_s']} s wall (sim step {ph.get('simulator_step')}, serial read "
        f"{ph.get('serial_read')}, settle {ph.get('settle')}); event loop thread "
        f"{p['event_loop_thread_cpu_s']} s CPU; {p['counts']}",
    ]


# --- 2. frame -> detection latency ----------------------------------------------------------
def _frames(n_per_camera: int) -> list[list[np.ndarray]]:
    """Frames of the five cameras along the first ECS leg, with markers in view."""
    from placement.placement_file import load_placement
    from runtime.camera_models import thesis_rig
    from runtime.sim.camera_device import SimCamera
    from runtime.sim.robot import SimRobot

    pl = load_placement("cd.yaml")
    rig = thesis_rig()
    sim = SimRobot(pl.site, pl, seed=0)
    try:
        cams = [SimCamera(sim, rig, i, seed=0) for i in range(len(rig))]
        x0, y0, th0 = pl.site.start
        out: list[list[np.ndarray]] = [[] for _ in cams]
        for k in range(n_per_camera):
            sim.world.set_pose(x0 + 3.0 * k / max(1, n_per_camera - 1), y0, th0)
            for i, c in enumerate(cams):
                ok, f = c.read()
                out[i].append(f)
        return out
    finally:
        sim.close()


async def _stream(frames, seconds: float, fps: float, inline: bool, workers: int) -> dict:
    import cv2

    from codec import Detector
    from runtime.bus import Bus
    from runtime.camera_models import RIG_MODEL_ORDER, thesis_rig
    from runtime.messages import CameraFrame, TagDetections
    from runtime.pipeline.jobs import JobPool
    from runtime.pipeline.sinks import RecordingSinks, make_mcap

    rig = thesis_rig()
    from placement.placement_file import load_placement

    pl = load_placement("cd.yaml")
    bus = Bus()
    dets = [Detector("rctag", name) for name in RIG_MODEL_ORDER]
    jobs = JobPool(workers)
    lat: list[float] = []
    io_gaps: list[float] = []
    superseded = [0]
    detected = [0]
    n_cams = len(frames)
    pending: dict[int, tuple] = {}
    busy = [False] * n_cams
    with tempfile.TemporaryDirectory() as tmp:
        spec = (make_mcap, (Path(tmp) / "lat.mcap", pl.site, pl, rig, {}, {}))
        sink = RecordingSinks({"mcap": spec}, "thread")
        bus.taps.append(sink.tap)

        def work(i, frame):
            d = dets[i].detect(frame)
            ok, buf = cv2.imencode(".jpg", frame, [cv2.IMWRITE_JPEG_QUALITY, 80])
            return d, buf.tobytes()

        sem = asyncio.Semaphore(1 if inline else workers)
        ready = [asyncio.Event() for _ in range(n_cams)]

        async def detect_loop(i):
            while True:
                await ready[i].wait()
                # Take the frame only when a worker is free, so it is the newest one then
                # (frames queued inside the pool would age there instead).
                async with sem:
                    ready[i].clear()
                    t_cap, seq, frame = pending.pop(i)
                    busy[i] = True
                    if inline:
                        d, jpeg = work(i, frame)
                    else:
                        d, jpeg = await jobs.run(work, i, frame)
                    busy[i] = False
                lat.append(time.perf_counter() - t_cap)
                detected[0] += 1
                h, w = frame.shape[:2]
                bus.publish(CameraFrame(t_cap, i, seq, jpeg, w, h))
                bus.publish(TagDetections(t_cap, i, seq, tuple(), latency_s=lat[-1]))

        async def camera(i):
            period = 1.0 / fps
            t0 = time.perf_counter() + i * period / n_cams
            seq = 0
            while True:
                now = time.perf_counter()
                if now - t_start > seconds:
                    return
                if now >= t0 + seq * period:
                    if i in pending:
                        superseded[0] += 1  # newest frame wins: the older one is dropped
                    pending[i] = (now, seq, frames[i][seq % len(frames[i])])
                    ready[i].set()
                    seq += 1
                await asyncio.sleep(max(0.0, t0 + seq * period - time.perf_counter()))

        async def io_probe():
            # Stands for the serial reader: how late does a 5 ms timer fire?
            while True:
                t = time.perf_counter()
                await asyncio.sleep(0.005)
                io_gaps.append(time.perf_counter() - t - 0.005)

        t_start = time.perf_counter()
        loops = [asyncio.ensure_future(detect_loop(i)) for i in range(n_cams)]
        probe = asyncio.ensure_future(io_probe())
        await asyncio.gather(*(camera(i) for i in range(n_cams)))
        while any(busy) or pending:
            await asyncio.sleep(0.005)
        for t in loops:
            t.cancel()
        probe.cancel()
        jobs.shutdown()
        stats = sink.close()["mcap"]
    produced = detected[0] + superseded[0]
    return {
        "mode": "inline on the event loop" if inline else f"worker pool ({workers} threads)",
        "frames_produced": produced,
        "frames_detected": detected[0],
        "frames_superseded": superseded[0],
        "detected_fps": round(detected[0] / seconds, 1),
        "latency_ms_median": _pct(lat, 50),
        "latency_ms_p95": _pct(lat, 95),
        "event_loop_lag_ms_p95": _pct(io_gaps, 95),
        "event_loop_lag_ms_max": _pct(io_gaps, 100),
        "recorder_messages": stats.get("messages"),
        "recorder_dropped": sink.dropped,
    }


def latency(seconds: float, fps: float, workers: int) -> dict:
    frames = _frames(8)
    ours = asyncio.run(_stream(frames, seconds, fps, inline=False, workers=workers))
    base = asyncio.run(_stream(frames, seconds, fps, inline=True, workers=workers))
    ratio = None
    if ours["latency_ms_median"] and base["latency_ms_median"]:
        ratio = round(base["latency_ms_median"] / ours["latency_ms_median"], 2)
    return {
        "cameras": len(frames),
        "fps_per_camera": fps,
        "resolution": list(frames[0][0].shape[1::-1]),
        "seconds": seconds,
        "ours": ours,
        "baseline": base,
        "latency_ratio_baseline_over_ours": ratio,
    }


def _positive(kind):
    """An argparse type: a finite number > 0 (a bad one is a one-line usage error)."""

    def conv(text: str):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a {kind.__name__}, got {text!r}") from None
        if not (v > 0 and math.isfinite(v)):
            raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
        return v

    return conv


def codec_compare(waypoints: int, seed: int, repeat: int) -> dict:
    """Real-time factor with each CDR codec and sink mode, alternated so load hits all alike."""
    runs: dict[str, list[float]] = {}
    cpu: dict[str, list[float]] = {}
    drops: dict[str, list] = {}
    for k in range(repeat):
        for mode in ("process", "thread"):
            for codec in ("mcap_ros2", "fast"):
                key = f"{codec}/{mode}"
                print(f"codec: simulated run {k + 1}/{repeat} ({key}) ...", file=sys.stderr)
                r = run_speed(waypoints, seed, None, True, codec=codec, sink_mode=mode)
                runs.setdefault(key, []).append(r["realtime_factor"])
                # the recorder's CPU: in the sinks' process, or in the run's own (thread mode)
                cpu.setdefault(key, []).append(
                    r["children_cpu_s"] if mode == "process" else r["run_cpu_s"]
                )
                drops.setdefault(key, []).append(r["dropped"])
    med = {key: round(float(np.median(v)), 2) for key, v in runs.items()}
    return {
        "runs": {
            key: {
                "realtime_factor": med[key],
                "runs": v,
                "cpu_s": cpu[key],
                "cpu_s_median": round(float(np.median(cpu[key])), 3),
                "dropped": drops[key],
            }
            for key, v in runs.items()
        },
        "ratio_fast_over_mcap_ros2": {
            mode: round(med[f"fast/{mode}"] / med[f"mcap_ros2/{mode}"], 3)
            for mode in ("process", "thread")
        },
    }


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(
        prog="python -m runtime.bench",
        description="Benchmark the robot pipeline: simulated run speed and detection latency.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument(
        "--waypoints", type=_positive(int), default=2, help="route prefix of the speed run"
    )
    p.add_argument("--repeat", type=_positive(int), default=2, help="speed runs of each kind")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--latency-seconds", type=_positive(float), default=8.0)
    p.add_argument("--fps", type=_positive(float), default=30.0)
    p.add_argument("--workers", type=_positive(int), default=2)
    p.add_argument("--skip-speed", action="store_true")
    p.add_argument("--skip-latency", action="store_true")
    p.add_argument("--skip-baseline", action="store_true", help="speed: skip the 1-tick baseline")
    p.add_argument(
        "--codec", action="store_true", help="also: the run with our CDR codec vs mcap_ros2's"
    )
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.waypoints < 2:
        parser.error("argument --waypoints: a route needs at least 2 waypoints")
    out: dict = {}
    if not args.skip_speed:
        # Alternate the two so warm-up (JIT, caches) and machine load hit both alike.
        runs: dict[str, list[dict]] = {"ours": [], "baseline_one_tick": []}
        for k in range(args.repeat):
            for name, batch in (("baseline_one_tick", 1), ("ours", None)):
                if name == "baseline_one_tick" and args.skip_baseline:
                    continue
                print(f"speed: simulated run {k + 1}/{args.repeat} ({name}) ...", file=sys.stderr)
                runs[name].append(run_speed(args.waypoints, args.seed, batch, record=True))
        out["speed"] = {}
        for name, rs in runs.items():
            if not rs:
                continue
            best = sorted(rs, key=lambda r: r["realtime_factor"])[len(rs) // 2]
            best = dict(best)
            best["realtime_factor_runs"] = [r["realtime_factor"] for r in rs]
            best["realtime_factor"] = round(float(np.median([r["realtime_factor"] for r in rs])), 2)
            out["speed"][name] = best
        if "baseline_one_tick" in out["speed"]:
            out["speed"]["ratio_ours_over_baseline"] = round(
                out["speed"]["ours"]["realtime_factor"]
                / out["speed"]["baseline_one_tick"]["realtime_factor"],
                2,
            )
        out["speed"]["goal_realtime_factor"] = 30.0
    if args.codec:
        out["codec"] = codec_compare(args.waypoints, args.seed, args.repeat)
    if not args.skip_latency:
        print("latency: 5 cameras streaming ...", file=sys.stderr)
        out["latency"] = latency(args.latency_seconds, args.fps, args.workers)
        out["latency"]["goal_ms"] = 100.0
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    if "speed" in out:
        s = out["speed"]
        print(f"simulated run (ECS, cd.yaml, first {args.waypoints} waypoints), median of runs")
        rows = [("ours", s["ours"])]
        if "baseline_one_tick" in s:
            rows.append(("baseline 1 tick/step", s["baseline_one_tick"]))
        for name, r in rows:
            st = r["stages_s"]
            print(
                f"  {name:<21} real-time factor {r['realtime_factor']:6.2f}x "
                f"{r['realtime_factor_runs']} "
                f"(sim {r['sim_s']:.1f} s in {r['run_wall_s']:.1f} s wall, {r['run_cpu_s']} s CPU "
                f"= {r['sim_s_per_cpu_s']}x per CPU s; start-up {r['startup_s']} s)"
                f"  sim step {st['simulator_step']} s, serial {st['serial_read']} s, "
                f"runtime+detection {st['runtime_and_detection']} s; detect median "
                f"{r['detect_ms_median']} ms; filter {r['filter_ms_median']} ms; "
                f"dropped {r['dropped'] or 0}"
            )
            print(f"    where the time went (sinks' process CPU {r['children_cpu_s']} s):")
            for line in _stage_lines(r.get("where_time_goes", {})):
                print(line)
        if "ratio_ours_over_baseline" in s:
            print(
                f"  ratio ours/baseline: {s['ratio_ours_over_baseline']}x  (goal: >= 30x real time)"
            )
    if "codec" in out:
        c = out["codec"]
        print(f"CDR codec in the simulated run (first {args.waypoints} waypoints), median of runs")
        for key, r in c["runs"].items():
            print(
                f"  {key:<22} real-time factor {r['realtime_factor']:6.2f}x {r['runs']}; "
                f"CPU of the process that records {r['cpu_s_median']} s {r['cpu_s']}"
            )
        for mode, ratio in c["ratio_fast_over_mcap_ros2"].items():
            print(f"  ratio fast/mcap_ros2, sinks in {mode}: {ratio}x")
    if "latency" in out:
        lt = out["latency"]
        print(
            f"frame -> detection, {lt['cameras']} cameras at {lt['fps_per_camera']:.0f} fps "
            f"{lt['resolution'][0]}x{lt['resolution'][1]}, {lt['seconds']} s"
        )
        for name in ("ours", "baseline"):
            r = lt[name]
            print(
                f"  {r['mode']:<28} latency median {r['latency_ms_median']} ms, p95 "
                f"{r['latency_ms_p95']} ms; detected {r['detected_fps']} fps, superseded "
                f"{r['frames_superseded']}/{r['frames_produced']}; loop lag p95 "
                f"{r['event_loop_lag_ms_p95']} ms; recorder drops {r['recorder_dropped']}"
            )
        print(
            f"  latency ratio baseline/ours: {lt['latency_ratio_baseline_over_ours']}  "
            "(goal: < 100 ms, no recorder drops)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
