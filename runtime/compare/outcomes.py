"""Run outcomes, one dict per run, from recordings or from simulation.

A run row (the same shape from every source, so the report does not care)::

    {"placement": label, "seed": int, "ok": bool, "reason": str, "failed_at": int,
     "reached": int, "n_waypoints": int, "bumps": int, "legs": int, "source": str,
     "waypoints": [{"waypoint": i, "error_m": float | None, "bumps": int, "legs": int}, ...]}

``reached`` counts the waypoint rows with a recorded error, the start included, like Tables
E.1–E.6; the failing waypoint has a row with ``error_m = None`` and the bumps of its leg.

Sources: :func:`from_recording` (a ``robot-run`` MCAP, read with the crash-tolerant reader; the
placement comes from its attachment), :func:`simulate_robot_runs` (``robot-run`` subprocesses,
the full simulator: rendered cameras, the real detector, serial protocols over ptys), and
:func:`fast_runs` (the simulation scorer's closed-loop simulator, :mod:`runtime.simscore`).
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from plumbing.errors import InputError, one_line


def marker_key(markers) -> str:
    """A placement's identity: its markers (id, x, y, θ rounded to 1 mm / 1 mrad)."""
    rows = sorted((int(m.id), round(m.x, 3), round(m.y, 3), round(m.theta, 3)) for m in markers)
    return hashlib.sha1(repr(rows).encode()).hexdigest()[:12]


def from_recording(path: str | Path, force: bool = False) -> tuple[dict, object]:
    """(run row, placement) of one recording.

    Every number the run row takes from the recording is checked where it is read
    (:mod:`runtime.recording.recorded_values`): the waypoint count against the site's route,
    waypoint indices against that count, bumps and legs as bounded integers, errors as finite
    non-negative numbers.  A recording with no readable run events is refused, not counted as
    a run.  ``force`` uses a placement from a damaged attachment."""
    from runtime.messages import NavEvent
    from runtime.recording import load_run_context, read_recording
    from runtime.recording.recorded_values import MAX_COUNT, recorded_float, recorded_int

    rec = read_recording(path, include_images=False)
    src = str(path)
    with tempfile.TemporaryDirectory() as tmp:
        site, placement, _, _ = load_run_context(rec, tmp, force=force)
        if placement is None:
            raise InputError(src, "the recording has no placement attachment", "attachments")
        placement.markers  # noqa: B018 - loaded now, before the files go
    events = [m for m in rec.messages if isinstance(m, NavEvent)]
    if not events:
        note = f"; {rec.integrity_note()}" if rec.integrity_note() else ""
        raise InputError(
            src, f"the recording holds no readable run events ({rec.message_count} messages){note}"
        )
    n_site = len(site.waypoints)
    n_wp = n_site
    rows: dict[int, dict] = {}
    bumps: dict[int, int] = {}
    ok, reason, failed_at = False, "recording ends before the run finished", -1
    legs = 0
    for m in events:
        d = m.detail
        what = f"nav_events[{one_line(m.kind)[:20]} at t={m.t:.3f}]"
        if m.kind == "start":
            if "waypoints" in d:
                n_wp = recorded_int(d["waypoints"], src, what + ".waypoints", 1, n_site)
            continue
        if m.kind not in ("waypoint", "bump", "leg", "done", "failure"):
            continue
        wp = recorded_int(m.waypoint, src, what + ".waypoint", -1, n_wp - 1)
        if m.kind == "waypoint":
            err = d.get("error_m")
            if wp < 0:
                raise InputError(src, "a waypoint event without its waypoint", what)
            rows[wp] = {
                "waypoint": wp,
                "error_m": None
                if err is None
                else recorded_float(err, src, what + ".error_m", 0.0, 1e6),
                "bumps": recorded_int(d.get("bumps", 0), src, what + ".bumps", 0, MAX_COUNT),
                "legs": recorded_int(d.get("legs", 0), src, what + ".legs", 0, MAX_COUNT),
            }
        elif m.kind == "bump":
            count = recorded_int(d.get("count", 1), src, what + ".count", 0, MAX_COUNT)
            bumps[wp] = max(bumps.get(wp, 0), count)
        elif m.kind == "leg":
            legs += 1
        else:
            ok = m.kind == "done"
            reason = one_line(str(d.get("reason", "")))[:300]
            failed_at = -1 if ok else wp
    if not ok:
        if failed_at < 0:
            failed_at = max(rows, default=-1) + 1
        if 0 <= failed_at < n_wp and failed_at not in rows:
            rows[failed_at] = {
                "waypoint": failed_at,
                "error_m": None,
                "bumps": bumps.get(failed_at, 0),
                "legs": 0,
            }
    wps = [rows[i] for i in sorted(rows)]
    row = {
        "seed": rec.seed if rec.seed is not None else -1,
        "ok": ok,
        "reason": reason,
        "failed_at": failed_at,
        "reached": sum(1 for w in wps if w["error_m"] is not None),
        "n_waypoints": n_wp,
        "bumps": sum(w["bumps"] for w in wps),
        "legs": legs,
        "waypoints": wps,
        "source": src,
        "filter": rec.metadata.get("filter", ""),
        "truncated": rec.truncated,
        "damaged_chunks": rec.damaged_chunks,
        "integrity": rec.integrity_note(),
    }
    return row, placement


def _robot_run(placement_path: str, seed: int, out_dir: str, name: str, extra: list[str]) -> str:
    cmd = [
        sys.executable,
        "-c",
        "import sys; from runtime.cli.run import main; sys.exit(main(sys.argv[1:]))",
        "--placement",
        placement_path,
        "--seed",
        str(seed),
        "--out",
        out_dir,
        "--name",
        name,
        "--rerun",
        "off",
        "--no-frames",
        "--json",
        *extra,
    ]
    p = subprocess.run(
        cmd,
        capture_output=True,
        text=True,
        env={**os.environ},
        check=False,
        preexec_fn=lambda: os.nice(10),  # noqa: PLW1509 - the machine is shared
    )
    from runtime.recording.rosbag2 import bag_paths

    bag, mcap = bag_paths(out_dir, name)
    if not mcap.is_file():
        err = (p.stderr or "").strip().splitlines()
        raise RuntimeError(f"robot-run {name} failed: {err[-1] if err else p.returncode}")
    return str(bag)


def simulate_robot_runs(
    placements: list[tuple[str, str]],
    n: int,
    out_dir: Path,
    jobs: int = 2,
    seed0: int = 0,
    extra: list[str] | None = None,
    progress=None,
) -> list[tuple[str, str]]:
    """``n`` simulated ``robot-run`` s per ``(label, placement path)``, ``jobs`` at a time
    (local processes, each niced); returns ``(label, recording path)``.  Seeds ``seed0 ..``:
    the same worlds for every placement (common random numbers)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    tasks = [(lab, p, seed0 + s) for lab, p in placements for s in range(n)]
    extra = list(extra or [])
    done: list[tuple[str, str]] = []

    def one(t):
        lab, p, s = t
        name = f"{lab}-s{s}"
        existing = out_dir / name  # the run's bag folder
        if existing.is_dir() and (out_dir / f".{name}.done").is_file():
            return lab, str(existing)  # resumable: finished runs are kept
        path = _robot_run(p, s, str(out_dir), name, extra)
        (out_dir / f".{name}.done").write_text("ok\n")
        return lab, path

    with cf.ThreadPoolExecutor(max_workers=max(1, jobs)) as ex:
        futs = [ex.submit(one, t) for t in tasks]
        for k, f in enumerate(cf.as_completed(futs)):
            done.append(f.result())
            if progress:
                progress(k + 1, len(tasks))
    return done


def fast_runs(site, markers, n: int, seed0: int = 0, workers: int | None = None, **opts):
    """``n`` closed-loop runs with the simulation scorer's fast simulator (rows + summary)."""
    from runtime.simscore import SimScorer

    sc = SimScorer(runs=n, seed=seed0, workers=workers, **opts)
    try:
        rows, summary = sc.evaluate_markers(site, markers)
    finally:
        sc.close()
    for r in rows:
        r["source"] = "fast-sim"
    return rows, summary
