"""``robot-replay``: run recorded runs through other localization filters, other detector
settings, or other marker placements, and compare them against the truth."""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
from pathlib import Path

from codec.image_input import quiet_opencv
from plumbing.atomic import check_replaceable
from plumbing.cli_parser import OneLineParser
from plumbing.errors import InputError
from plumbing.json_default import json_default
from plumbing.params import parse_params

EPILOG = """examples:
  robot-replay recordings/sample/ecs-cd-s0.mcap                       # the live filter again
  robot-replay rec.mcap --filter thesis --filter kld --filter dead-reckoning --rerun cmp.rrd
  robot-replay rec.mcap --filter my_filter.yaml --json --export-tum tum/
  robot-replay rec.mcap --filter thesis --out rec-filters.mcap        # each under /filters/<name>
  robot-replay rec.mcap --redetect --profile LC310 --param t_c=7      # detect again, then filter
  robot-replay rec.mcap --placement uniform.yaml                      # counterfactual, open loop
  robot-replay --recover cut.mcap -o fixed.mcap     # a crash-cut file -> complete, indexed MCAP
  robot-replay --recover runs/cut-run -o fixed-run  # a bag folder -> a new bag folder

  evo_ape tum tum/ground_truth.tum tum/thesis.tum                     # same ATE as reported

Filters: thesis, binary, gradient, kld, amcl-recovery, dead-reckoning, histogram, or a YAML
file (a FilterConfig, optionally 'base: NAME' plus overrides).  Without --filter the live run's
own config (attached to the recording) is replayed with its seed: the estimates reproduce the
live run exactly.  'reached' counts the route points from the start (included) whose
estimate error stays within --reach-m (default 0.5 m), along the path the live robot drove
(open loop).  Waypoints are numbered by route index: 0 is the start.
"""


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(
        prog="robot-replay",
        description="Replay a robot-run recording (MCAP) through localization filters and "
        "report waypoint errors, ATE, final error, waypoints reached and filter runtime.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "recording",
        type=Path,
        help="a robot-run bag folder or .mcap (complete or cut by a crash)",
    )
    p.add_argument(
        "--filter",
        action="append",
        metavar="NAME|FILE",
        help="filter config (repeatable; default: the live run's config)",
    )
    p.add_argument("--seed", type=int, default=None, help="filter seed (default: the live run's)")
    p.add_argument("--rerun", type=Path, metavar="OUT.rrd", help="write every filter to one .rrd")
    p.add_argument(
        "--out", "-o", type=Path, metavar="OUT.mcap", help="write a new MCAP with the filters"
    )
    p.add_argument(
        "--recover",
        action="store_true",
        help="rewrite the readable part of a crash-cut recording into a complete, indexed "
        "MCAP (-o FIXED.mcap) or bag folder (-o FOLDER); nothing is replayed",
    )
    p.add_argument("--export-tum", type=Path, metavar="DIR", help="write TUM trajectories")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--reach-m", type=float, default=0.5, help="reached-waypoint threshold (m)")
    p.add_argument("--redetect", action="store_true", help="detect again from the images")
    p.add_argument("--family", help="tag family for --redetect")
    p.add_argument("--profile", help="detector profile for --redetect (default: per camera)")
    p.add_argument("--param", action="append", metavar="K=V", help="detector parameter")
    p.add_argument(
        "--placement", metavar="ALT.yaml", help="counterfactual markers (sim recordings only)"
    )
    p.add_argument(
        "--detect-seed", type=int, default=0, help="seed of the counterfactual detection draws"
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="use the placement/configs of attachments whose CRC fails (default: refuse)",
    )
    p.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    return p


def _label(spec: str, used: set[str], live_name: str, live_default: bool) -> str:
    from runtime.localization import NAMED_CONFIGS

    base = spec if spec in NAMED_CONFIGS else Path(spec).stem
    if not live_default and base == live_name:
        base = f"{base}-replay"  # the live estimates keep the plain name (MCAP/Rerun topics)
    name, k = base, 2
    while name in used:
        name, k = f"{base}-{k}", k + 1
    used.add(name)
    return name


def _recording_files(recording: Path) -> set[str]:
    """The recording argument and, for a bag folder, its storage file (never overwritten)."""
    from runtime.recording.rosbag2 import resolve_recording

    # realpath, not resolve(): it never raises on a symlink loop
    out = {os.path.realpath(recording)}
    with contextlib.suppress(InputError, OSError):  # reported when the recording is read
        out.add(os.path.realpath(resolve_recording(recording)))
    return out


def _recover(args) -> dict:
    from runtime.recording.recover import recover

    if args.out is None:
        raise InputError("<arg>", "--recover needs -o FIXED.mcap (or a new bag folder)", "-o")
    others = [
        f
        for f, v in (
            ("--filter", args.filter),
            ("--rerun", args.rerun),
            ("--export-tum", args.export_tum),
            ("--redetect", args.redetect),
            ("--placement", args.placement),
        )
        if v
    ]
    if others:
        raise InputError("<arg>", f"--recover takes no {others[0]}", "--recover")
    return recover(args.recording, args.out)


def run(args) -> dict:
    from runtime.localization import load_filter_config
    from runtime.localization.model_set import with_resolved_params
    from runtime.replay import counterfactual, redetect
    from runtime.replay.engine import replay_filter
    from runtime.replay.inputs import load_inputs
    from runtime.replay.outputs import particle_stride, write_mcap, write_rrd, write_tum_dir
    from runtime.replay.report import filter_report, reproduces

    if not (args.reach_m > 0):
        raise InputError("<arg>", "must be positive", "--reach-m")
    for flag, path, suffix in (("--rerun", args.rerun, ".rrd"), ("--out", args.out, ".mcap")):
        if path is not None and path.suffix != suffix:
            raise InputError(str(path), f"expected a {suffix} file name", flag)
        if path is not None:
            check_replaceable(path, flag)  # first: refuses a symlink loop before resolve()
        # realpath, not resolve(): it never raises on a symlink loop
        if path is not None and os.path.realpath(path) in _recording_files(args.recording):
            raise InputError(str(path), "would overwrite the recording", flag)
    tum = args.export_tum
    if tum is not None and os.path.lexists(tum) and not tum.is_dir():  # lexists: a link loop
        raise InputError(tum, "exists and is not a directory", "--export-tum")
    if not args.redetect and (args.family or args.profile or args.param):
        raise InputError("<arg>", "--family/--profile/--param need --redetect", "--redetect")
    specs = args.filter or [None]
    configs = []
    for s in specs:  # check every filter before any work
        configs.append(None if s is None else load_filter_config(s))
    want_images = args.redetect or args.rerun is not None or args.out is not None
    progress = (lambda s: print(s, file=sys.stderr)) if not args.quiet else (lambda s: None)
    progress(f"reading {args.recording} ...")
    inputs = load_inputs(args.recording, include_images=want_images, force=args.force)
    note = inputs.recording.integrity_note()
    if note:
        print(note, file=sys.stderr)  # always, even with --quiet: data was lost
    observations = None
    extra: dict = {}
    markers = None
    report: dict = {
        "recording": str(args.recording),
        "mode": inputs.mode,
        "live_filter": inputs.filter_name,
        "seed": inputs.seed,
        "duration_s": round(inputs.duration_s, 3),
        "truncated": inputs.truncated,
        "damaged_chunks": inputs.recording.damaged_chunks,
        "damaged_attachments": sorted(inputs.recording.damaged_attachments),
        "live_outcome": ("completed" if inputs.outcome["ok"] else inputs.outcome["reason"]),
        "reach_m": args.reach_m,
        "ground_truth": len(inputs.truth) > 0,
    }
    if args.redetect:
        observations, info = redetect.redetect(
            inputs, args.family, args.profile, parse_params(args.param)
        )
        report["redetect"] = info
        extra["redetect"] = info["note"]
    if args.placement:
        alt = counterfactual.load_alternative(inputs, args.placement)
        markers = alt.markers
        if observations is not None:
            raise InputError("<arg>", "--placement and --redetect exclude each other", "--redetect")
        observations, info = counterfactual.resimulate(inputs, markers, args.detect_seed)
        info["placement"] = str(args.placement)
        report["counterfactual"] = info
        extra["counterfactual"] = args.placement
    used: set[str] = set()
    runs = []
    live_replays: list[bool] = []
    stride = particle_stride(sum(1 for s in inputs.steps if type(s).__name__ == "EstimatePoint"))
    keep = stride if (args.rerun is not None or args.out is not None) else 0
    for spec, cfg in zip(specs, configs):
        live_default = spec is None and observations is None
        label = _label(spec or inputs.filter_name, used, inputs.filter_name, live_default)
        if spec is None and not live_default:
            label = f"{inputs.filter_name}-{'cf' if args.placement else 'redetect'}"
        progress(f"replaying {label} ...")
        r = replay_filter(
            inputs,
            cfg,
            seed=args.seed,
            name=label,
            markers=markers,
            observations=observations,
            keep_particles_every=keep,
        )
        # the live filter's replay: its config, its seed and the recorded detections, whether it
        # was asked for implicitly or by name (--filter thesis on a thesis run)
        same_cfg = cfg is None or (  # compared with the models' parameters filled in
            with_resolved_params(load_filter_config(inputs.filter_config)).model_dump()
            == with_resolved_params(cfg).model_dump()
        )
        is_live_replay = observations is None and same_cfg and args.seed in (None, inputs.seed)
        runs.append((r, live_default))
        live_replays.append(is_live_replay)
    live_run = None
    if not any(ld for _, ld in runs):
        # the live filter's own recorded estimates as the reference row
        import numpy as np

        from runtime.replay.engine import FilterRun

        r0 = runs[0][0]
        live_run = FilterRun(
            inputs.filter_name + " (live)",
            "live",
            inputs.seed,
            r0.t,
            r0.live,
            np.zeros((len(r0.t), 3, 3)),
            np.zeros(len(r0.t)),
            np.zeros(len(r0.t)),
            r0.live,
            0.0,
        )
    reports = []
    if live_run is not None:
        lr = filter_report(inputs, live_run, args.reach_m, live=True)
        lr["runtime_s"] = None
        lr["speedup_vs_recording"] = None
        lr["live_recorded"] = True
        reports.append(lr)
    for (r, ld), is_live_replay in zip(runs, live_replays):
        rep = filter_report(inputs, r, args.reach_m, live=ld)
        # None for filters that are not the live one: there is nothing to reproduce
        rep["reproduces_live"] = reproduces(rep["max_abs_diff_vs_live"]) if is_live_replay else None
        reports.append(rep)
    report["filters"] = reports
    files: dict = {}
    plain = [r for r, _ in runs]
    if args.export_tum is not None:
        files["tum"] = write_tum_dir(args.export_tum, inputs, plain)
    if args.rerun is not None:
        progress(f"writing {args.rerun} ...")
        out_runs = [r for r, ld in runs if not ld]
        files["rrd"] = write_rrd(args.rerun, inputs, out_runs or plain)
    if args.out is not None:
        progress(f"writing {args.out} ...")
        out_runs = [r for r, ld in runs if not ld] or [
            _renamed(r, f"{r.name}-replay") for r, _ in runs
        ]
        files["mcap"] = write_mcap(
            args.out,
            inputs,
            out_runs,
            {"replayed_filters": ",".join(r.name for r in out_runs), **extra},
        )
    report["files"] = files
    if inputs.tmpdir is not None:
        inputs.tmpdir.cleanup()
    return report


def _renamed(r, name):
    import dataclasses

    return dataclasses.replace(r, name=name)


def main(argv: list[str] | None = None) -> int:
    quiet_opencv()  # our one-line errors only, no OpenCV log lines around them
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:
        return int(stop.code or 0) if not isinstance(stop.code, str) else 2
    try:
        report = _recover(args) if args.recover else run(args)
    except InputError as err:
        print(str(err).splitlines()[0], file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("robot-replay: interrupted", file=sys.stderr)
        return 130
    if args.json:
        print(json.dumps(report, indent=2, default=json_default))
    elif args.recover:
        lost = report["damaged_chunks"]
        print(
            f"wrote {report['output']}: {report['messages']} messages on "
            f"{len(report['topics'])} topics, {len(report['attachments'])} attachments"
            + (" (the recording was cut short)" if report["was_cut"] else "")
            + (f"; {lost} damaged chunk(s) skipped" if lost else "")
        )
    else:
        from runtime.replay.report import format_report

        print(format_report(report))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
