"""``robot-run``: the thesis's waypoint experiment (§5.4), on the simulated robot or on hardware.

Without ``--robot`` the run uses the simulated thesis robot on the placement's site; with
``--robot robot.yaml`` the same code drives the real Create, gyro and webcams named in the file.
Every run writes the rosbag2 bag ``<out>/<name>/`` (``metadata.yaml`` + ``<name>_0.mcap``, ROS 2
messages) and, by default, ``<out>/<name>.rrd`` and ``<out>/<name>.summary.json`` beside it.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import os
import signal
import sys
import time
from pathlib import Path

from codec.image_input import quiet_opencv
from plumbing.atomic import atomic_write_text
from plumbing.cli_parser import OneLineParser
from plumbing.errors import InputError
from plumbing.json_default import json_default
from plumbing.progress import ProgressLine
from runtime.localization.config import DEFAULT_FILTER

EPILOG = """examples:
  robot-run --placement cd.yaml                      # simulated run on the bundled ECS site
  robot-run --placement uniform.yaml --seed 3 --filter binary --out /tmp/runs
  robot-run --placement cd.yaml --waypoints 3 --rerun off --summary-json s.json
  robot-run --placement my.yaml --robot robot.yaml --measure   # real robot, hand measurements
  robot-run --placement cd.yaml --realtime --foxglove   # live in Foxglove: ws://127.0.0.1:8765

exit status: 0 the run finished (reaching every waypoint or failing as the thesis defines it),
1 a runtime error, 2 bad input (nothing moved, nothing written), 130/143 interrupted.
"""


MAX_SEED = 2**31 - 1  # numpy seeds must be >= 0; numba kernels mix the seed into int64 hashes


def _seed(text: str) -> int:
    """argparse type of --seed: a non-negative integer (numpy refuses negative seeds, which
    used to fail mid-run with a recording already started)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if not 0 <= v <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"must be in 0..{MAX_SEED}, got {v}")
    return v


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (v > 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return v


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(
        prog="robot-run",
        description="Run the thesis's waypoint procedure with the particle filter, recording "
        "MCAP and Rerun.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--placement", default="cd.yaml", help="placement YAML or bundled name")
    p.add_argument("--robot", help="robot YAML: run on this hardware (see robot.example.yaml)")
    p.add_argument("--sim", action="store_true", help="with --robot: simulate that robot")
    p.add_argument(
        "--filter",
        default=DEFAULT_FILTER,
        help=f"localization config name or YAML file (default {DEFAULT_FILTER}; 'thesis' is the "
        "thesis's filter, 'oracle' reports the simulator's true pose)",
    )
    p.add_argument("--seed", type=_seed, default=0, help="seed of the simulated world and filter")
    p.add_argument("--out", default="recordings", help="output folder (default: recordings/)")
    p.add_argument("--name", help="run name (default: <placement>-<filter>-s<seed>-<time>)")
    p.add_argument("--realtime", action="store_true", help="pace the simulator to wall time")
    p.add_argument(
        "--rerun",
        nargs="+",
        metavar="SINK",
        default=None,
        help="spawn | connect [URL] | off (default: save <name>.rrd beside the .mcap)",
    )
    p.add_argument(
        "--foxglove",
        nargs="?",
        const="8765",
        metavar="PORT",
        help="also serve the run live to Foxglove (WebSocket, default port 8765)",
    )
    p.add_argument(
        "--foxglove-host", default="127.0.0.1", help="address the Foxglove server listens on"
    )
    p.add_argument(
        "--summary-json",
        help="write the run summary as JSON to this file (default: <out>/<name>.summary.json)",
    )
    p.add_argument("--measure", action="store_true", help="hardware: ask for hand measurements")
    p.add_argument("--waypoints", type=int, help="use only the first N waypoints of the route")
    p.add_argument("--sim-config", help="simulator YAML (physics, error model, fault injection)")
    p.add_argument(
        "--unplug-camera",
        action="append",
        default=[],
        metavar="I:T[:T2]",
        help="simulation: unplug camera I at sim time T (re-plug at T2)",
    )
    p.add_argument("--max-sim-s", type=float, default=3600.0, help="bound on simulated time")
    p.add_argument("--no-frames", action="store_true", help="do not record camera images")
    p.add_argument("--quiet", action="store_true", help="no status line")
    p.add_argument(
        "--status-every",
        type=_positive_float,
        default=5.0,
        metavar="S",
        help="when stderr is not a terminal: a plain status line every S wall seconds (and at "
        "each waypoint; default 5)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    p.add_argument("--bench", action="store_true", help="run the pipeline benchmark instead")
    return p


def _parse_unplug(items: list[str], n_cameras: int) -> dict:
    out = {}
    for s in items:
        parts = s.split(":")
        try:
            if len(parts) not in (2, 3):
                raise ValueError
            i = int(parts[0])
            t = float(parts[1])
            t2 = float(parts[2]) if len(parts) == 3 else None
        except ValueError:
            raise InputError("<arg>", f"expected I:T[:T2], got {s!r}", "--unplug-camera") from None
        if not 0 <= i < n_cameras:
            raise InputError(
                "<arg>", f"no camera {i} in {s!r} (cameras 0..{n_cameras - 1})", "--unplug-camera"
            )
        # NaN slips through ``t < 0`` and would unplug the camera for the whole run.
        if not (math.isfinite(t) and t >= 0) or (t2 is not None and not math.isfinite(t2)):
            raise InputError("<arg>", f"times must be finite and >= 0 in {s!r}", "--unplug-camera")
        if t2 is not None and t2 <= t:
            raise InputError(
                "<arg>", f"re-plug time must follow the unplug in {s!r}", "--unplug-camera"
            )
        out[i] = (t, t2)
    return out


def _writable_dir(d: Path) -> bool:
    return d.is_dir() and os.access(d, os.W_OK | os.X_OK)


def _check_out_dir(out: Path, field: str) -> None:
    """The output folder exists and is writable, or can be created (nothing is created here)."""
    if out.exists():
        if not out.is_dir():
            raise InputError(out, "not a directory", field)
        if not _writable_dir(out):
            raise InputError(out, "folder is not writable", field)
        return
    parent = out.absolute().parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not _writable_dir(parent):
        raise InputError(
            out, f"cannot create the folder ({parent} is not a writable folder)", field
        )


def _check_output_file(path: Path, field: str) -> None:
    """A file the run will write at the end: checked now, so a long run is not wasted."""
    if path.is_dir():
        raise InputError(path, "is a directory, not a file", field)
    if path.exists() and not path.is_file():
        raise InputError(path, "is not a regular file", field)
    parent = path.absolute().parent
    if not parent.is_dir():
        raise InputError(path, f"folder {parent} does not exist", field)
    if not _writable_dir(parent):
        raise InputError(path, f"folder {parent} is not writable", field)


def _rerun_choice(args, default_rrd: Path):
    if args.rerun is None:
        return "file", default_rrd, None
    kind = args.rerun[0]
    if kind == "off" and len(args.rerun) == 1:
        return "off", None, None
    if kind == "spawn" and len(args.rerun) == 1:
        from runtime.recording.rerun_logger import spawn_problem

        problem = spawn_problem()
        if problem is not None:  # one line, up front; the run goes on and keeps its .rrd
            print(f"robot-run: --rerun spawn: {problem}; saving {default_rrd}", file=sys.stderr)
            return "file", default_rrd, None
        return "spawn", default_rrd, None
    if kind == "connect" and len(args.rerun) <= 2:
        return "connect", default_rrd, args.rerun[1] if len(args.rerun) == 2 else None
    raise InputError("<arg>", f"expected spawn, connect [URL] or off, got {args.rerun}", "--rerun")


def _filter_name(spec: str) -> str:
    from runtime.localization import NAMED_CONFIGS

    return spec if spec in NAMED_CONFIGS else Path(spec).stem


def _yaml_bytes(obj) -> bytes:
    import yaml

    return yaml.safe_dump(obj, sort_keys=False).encode()


def prepare(args):
    """Load and check every input; raises InputError before anything moves or is written."""
    from placement.placement_file import load_placement
    from runtime.localization import load_filter_config
    from runtime.pipeline.session import RunOptions
    from runtime.robot_config import (
        check_hardware_ports,
        default_robot_config,
        load_robot_config,
    )

    placement = load_placement(args.placement)
    robot = load_robot_config(args.robot) if args.robot else default_robot_config()
    sim = args.robot is None or args.sim
    from runtime.localization.model_set import with_resolved_params

    fcfg = with_resolved_params(load_filter_config(args.filter))
    if fcfg.kind == "oracle" and not sim:
        raise InputError(
            str(args.filter), "the oracle reports the simulator's true pose: simulation only",
            "--filter",
        )  # fmt: skip
    if not sim:
        check_hardware_ports(robot, args.robot)
    sim_cfg = None
    if args.sim_config:
        if not sim:
            raise InputError("<arg>", "--sim-config needs the simulator (no --robot, or --sim)")
        from runtime.sim.config import load_sim_config

        sim_cfg = load_sim_config(args.sim_config)
    if args.waypoints is not None and args.waypoints < 2:
        raise InputError("<arg>", "must be at least 2", "--waypoints")
    if args.measure and sim:
        raise InputError("<arg>", "--measure is for hardware runs (the simulator knows the truth)")
    if not (args.max_sim_s > 0 and math.isfinite(args.max_sim_s)):
        raise InputError("<arg>", "must be a positive number", "--max-sim-s")
    unplug = _parse_unplug(args.unplug_camera, len(robot.cameras))
    if unplug and not sim:
        raise InputError("<arg>", "--unplug-camera is a simulator fault", "--unplug-camera")
    fname = _filter_name(args.filter)
    stem = Path(str(placement.path)).stem if placement.path else "placement"
    name = args.name or f"{stem}-{fname}-s{args.seed}-{time.strftime('%Y%m%dT%H%M%S')}"
    if (
        not name
        or len(name) > 200
        or "/" in name
        or "\\" in name
        or name.startswith(".")
        or not name.isprintable()
    ):
        raise InputError("<arg>", f"bad run name {name!r}", "--name")
    out = Path(args.out)
    _check_out_dir(out, "--out")
    if args.summary_json:
        _check_output_file(Path(args.summary_json), "--summary-json")
    else:  # beside the bag and the .rrd (the folder may not exist yet: created before the run)
        args.summary_json = str(out / f"{name}.summary.json")
        if Path(args.summary_json).is_dir():
            raise InputError(args.summary_json, "is a directory, not a file", "--summary-json")
    from runtime.recording.rosbag2 import bag_paths

    bag, mcap = bag_paths(out, name)
    if bag.exists() and not bag.is_dir():
        raise InputError(bag, "exists and is not a folder (the run's bag goes there)", "--name")
    rerun, rrd, url = _rerun_choice(args, out / f"{name}.rrd")
    live = None
    if args.foxglove is not None:
        from runtime.recording.foxglove_live import check_live_address

        live = check_live_address(args.foxglove_host, args.foxglove)
    attachments = {
        "robot.yaml": _yaml_bytes(robot.model_dump(mode="json")),
        "filter.yaml": _yaml_bytes(fcfg.model_dump(mode="json")),
    }
    from runtime.recording.context import build_attachments

    attachments.update(build_attachments(placement.site, placement))
    if sim_cfg is not None:
        attachments["sim.yaml"] = _yaml_bytes(sim_cfg.model_dump(mode="json"))
    opts = RunOptions(
        placement=placement,
        robot=robot,
        filter_config=fcfg,
        filter_name=fname,
        seed=args.seed,
        sim=sim,
        sim_config=sim_cfg,
        camera_unplug=unplug,
        realtime=args.realtime,
        mcap_path=mcap,
        rrd_path=rrd,
        rerun=rerun,
        rerun_url=url,
        attachments=attachments,
        measure=args.measure,
        max_sim_s=args.max_sim_s,
        route_limit=args.waypoints,
        record_frames=not args.no_frames,
        foxglove=live,
    )
    return opts, name


def status_text(s: dict) -> str:
    """robot-run's live status line (on a terminal redrawn in place, see
    :class:`plumbing.progress.ProgressLine`)."""
    # In the first moments the ratio of two tiny times is noise (5000x on hardware).
    speed = s["sim_s"] / s["wall_s"] if s["wall_s"] >= 0.25 else 0.0
    return (
        f"waypoint {s['waypoint']}/{s['waypoints'] - 1}  legs {s['legs']}  bumps {s['bumps']}"
        f"  observations {s['observations']}  {s['action']:<8}  sim {s['sim_s']:7.1f} s"
        f"  ({speed:4.1f}x real time)"
    )


def status_line(plain_every_s: float = 5.0, **kw) -> tuple:
    """``(callback, line)``: the session calls ``callback(status)``; on a terminal every update
    is drawn, elsewhere one plain line every ``plain_every_s`` seconds and one per new
    waypoint (so a log still shows each waypoint); ``line.close()`` ends it."""
    line = ProgressLine(tty_every=0.0, plain_every=plain_every_s, **kw)
    return (lambda s: line.show(status_text(s), key=s["waypoint"])), line


def summary_dict(rep, name: str) -> dict:
    o = rep.outcome
    return {
        "run": name,
        "ok": bool(o.ok),
        "reason": o.reason,
        "failed_at": o.failed_at,
        "filter": rep.filter_name,
        "seed": rep.seed,
        "mode": "sim" if rep.sim else "hardware",
        "waypoints": [
            {
                "waypoint": w.index,  # route index: 0 is the start, 1..N-1 the waypoints
                "target": list(w.target),
                # simulation: from the ground truth; hardware: the operator's hand measurement
                "true_distance_to_waypoint_m": _round(w.error_m),
                "estimate_error_m": _estimate_error(w),
                "bumps": w.bumps,
                "legs": w.legs,
                "observations": w.observations,
                "estimate": None if w.estimate is None else [round(v, 4) for v in w.estimate],
                "truth": None if w.truth is None else [round(v, 4) for v in w.truth],
                "t": round(w.t, 3),
            }
            for w in o.waypoints
        ],
        "reached": len([w for w in o.waypoints if w.index != o.failed_at]),
        "legs": o.legs,
        "bumps": o.bumps,
        "observations": o.observations,
        "sim_time_s": round(rep.sim_s, 3),
        "wall_time_s": round(rep.wall_s, 3),
        "realtime_factor": round(rep.realtime_factor, 2),
        "files": {"bag": _bag_of(rep.mcap_path), "mcap": rep.mcap_path, "rrd": rep.rrd_path},
        "dropped_messages": rep.drops,
        "counters": rep.counters,
        "timings": rep.timings,
        "interrupted": rep.interrupted,
        "fault": rep.fault,
    }


def _round(v) -> float | None:
    return None if v is None else round(float(v), 4)


def _estimate_error(w) -> float | None:
    """The filter's estimate against the truth at the waypoint (simulation only)."""
    if w.estimate is None or w.truth is None:
        return None
    return round(math.hypot(w.estimate[0] - w.truth[0], w.estimate[1] - w.truth[1]), 4)


def _bag_of(mcap_path: str | None) -> str | None:
    from runtime.recording.rosbag2 import is_bag_storage

    return str(Path(mcap_path).parent) if mcap_path and is_bag_storage(mcap_path) else None


def format_table(summary: dict) -> str:
    """Per-waypoint distance and bumps, like the thesis's Tables E.1-E.6.

    Waypoints are numbered by their route index, as in every output: 0 is the start (not a
    waypoint), 1..N-1 the waypoints."""
    head = "waypoint  to waypoint (m)  estimate error (m)  bumps  legs"
    rows = [head, "  ".join("-" * len(c) for c in head.split("  "))]
    for w in summary["waypoints"]:
        dist = w["true_distance_to_waypoint_m"]
        err = "-" if dist is None else f"{dist:.2f}"
        if not summary["ok"] and w["waypoint"] == summary["failed_at"]:
            err = "Err" if "distance" in summary["reason"] else "-"
        est = "-" if w["estimate_error_m"] is None else f"{w['estimate_error_m']:.2f}"
        label = "start" if w["waypoint"] == 0 else str(w["waypoint"])
        rows.append(f"{label:>8}  {err:>15}  {est:>18}  {w['bumps']:>5}  {w['legs']:>4}")
    verdict = "completed" if summary["ok"] else f"FAILED: {summary['reason']}"
    rows.append("")
    rows.append(
        f"run {summary['run']}: {verdict}; {summary['legs']} legs, {summary['bumps']} bumps, "
        f"{summary['observations']} observations, {summary['sim_time_s']:.1f} s "
        f"({summary['realtime_factor']:.1f}x real time)"
    )
    if summary["dropped_messages"]:
        rows.append(f"dropped bus messages: {summary['dropped_messages']}")
    for kind, path in summary["files"].items():
        if path:
            rows.append(f"{kind}: {path}")
    return "\n".join(rows)


def _point_at_cut_recordings(out: Path, name: str) -> None:
    """Say how to recover the recordings an earlier, killed run left cut in ``out``."""
    from runtime.recording.recover import find_cut_recordings, recovered_name

    for cut in [c for c in find_cut_recordings(out) if c.name != name][:5]:
        print(
            f"robot-run: {cut} is cut short (a killed run, or one still "
            f"recording); to make it whole: "
            f"robot-replay --recover {cut} -o {recovered_name(cut)}",
            file=sys.stderr,
        )


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    quiet_opencv()  # our one-line errors only, no OpenCV log lines around them
    if args.bench:
        from runtime.bench import main as bench_main

        return bench_main(["--json"] if args.json else [])
    try:
        opts, name = prepare(args)
    except InputError as err:
        print(str(err), file=sys.stderr)
        return 2
    try:
        Path(args.out).mkdir(parents=True, exist_ok=True)
    except OSError as err:  # checked in prepare(); this is a race or an odd file system
        print(f"{args.out}: --out: cannot create the folder ({err.strerror})", file=sys.stderr)
        return 2
    if opts.foxglove is not None:
        host, port = opts.foxglove
        print(f"foxglove: ws://{host}:{port} (Foxglove: Open connection)", file=sys.stderr)
    _point_at_cut_recordings(Path(args.out), name)
    status = None
    if not args.quiet:
        opts.status, status = status_line(args.status_every)
    from runtime.pipeline.session import run_session

    try:
        rep = asyncio.run(run_session(opts))
    except KeyboardInterrupt:
        if status:
            status.close()
        print("robot-run: interrupted", file=sys.stderr)
        return 130
    except InputError as err:
        if status:
            status.close()
        print(str(err), file=sys.stderr)
        return 2
    except Exception as err:  # noqa: BLE001 -- report runtime failures in one line
        if status:
            status.close()
        print(f"robot-run: {type(err).__name__}: {err}", file=sys.stderr)
        if os.environ.get("ROBOT_RUN_DEBUG"):
            raise
        return 1
    if status:
        status.close()
    summary = summary_dict(rep, name)
    rc = 0
    if args.summary_json:
        text = json.dumps(summary, indent=2, default=json_default) + "\n"
        try:
            atomic_write_text(Path(args.summary_json), text)
            summary["files"]["summary"] = args.summary_json
        except InputError as err:  # checked before the run; the recording is already safe
            print(f"{args.summary_json}: --summary-json: {err.problem}", file=sys.stderr)
            rc = 1
        except OSError as err:
            print(f"{args.summary_json}: --summary-json: {err.strerror}", file=sys.stderr)
            rc = 1
    if args.json:
        print(json.dumps(summary, indent=2, default=json_default))
    else:
        print(format_table(summary))
    if rep.fault:
        # The devices failed (the run stopped the motors and closed its recording): that is
        # a runtime error, not a run that failed as the thesis defines it.
        print(f"robot-run: {rep.fault}", file=sys.stderr)
        rc = 1
    if rep.interrupted:
        if "SIGTERM" in rep.interrupted:
            return 128 + signal.SIGTERM
        if "SIGINT" in rep.interrupted:
            return 128 + signal.SIGINT
    return rc


if __name__ == "__main__":
    sys.exit(main())
