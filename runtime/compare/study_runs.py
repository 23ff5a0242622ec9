"""Making the runs of a declared experiment, each cached the moment it finishes
(:mod:`runtime.compare.run_cache`), with a progress line per run and the remaining time.

* ``robot-run``: the full simulator (rendered cameras, the real detector, serial protocols
  over ptys), one subprocess per run, ``jobs`` at a time; its recording goes to a scratch
  folder, is read into the run row (:func:`runtime.compare.outcomes.from_recording`) and then
  deleted unless ``keep_recordings``.  The run's cost is its wall time and the CPU time of the
  subprocess and its children (``os.wait4``'s resource usage).
* ``fast``: the fast engine (:mod:`runtime.simscore.closed_loop`), in ``jobs`` worker
  processes, a few seeds of one (site, placement, filter) per work item so a worker reuses the
  filter it built; each run's cost is the worker's CPU time for it (the first run of an item
  carries the filter's set-up).

A run that ends in a runtime error (exit status 1, no recording) is tried again once (the
lock-step run is deterministic in its seed); if it fails again it is not cached: it is named in
one line and counted, and a rerun of the command tries it again.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from runtime.compare.run_cache import RunCache, Task

FAST_CHUNK = 4


@dataclass
class RunContext:
    """What every run of an experiment shares."""

    cache: RunCache
    sites: dict  # site name -> Site
    placements: dict  # (site, label) -> Placement (with its file path)
    fingerprints: dict  # (engine, site, filter) -> fingerprint dict
    waypoints: int | None = None
    jobs: int = 2
    nice: int = 0
    scratch: Path = Path(".")
    keep_recordings: bool = False
    retries: int = 1  # a robot-run that ends in a runtime error is tried again this often
    running: set = field(default_factory=set)  # robot-run processes now running


@dataclass
class Progress:
    total: int
    say: Callable[[str], None]
    done: int = 0
    errors: list[str] = field(default_factory=list)
    t0: float = field(default_factory=time.monotonic)

    def tick(self, task: Task, row: dict | None, wall_s: float, note: str = "") -> None:
        self.done += 1
        elapsed = time.monotonic() - self.t0
        eta = elapsed / self.done * (self.total - self.done)
        what = f"{task.engine} {self.done}/{self.total} {task.site} {task.placement} "
        what += f"{task.filter} s{task.seed}: "
        if row is None:
            what += f"ERROR {note}"
        else:
            from runtime.compare.stats import run_mean_error

            e = run_mean_error(row)
            what += f"reached {row['reached']}/{row['n_waypoints']}"
            what += f", mean error {e:.3f} m" if e is not None else ""
            what += f", {wall_s:.0f} s"
        self.say(f"{what}; left ~{_hours(eta)}")


def _hours(s: float) -> str:
    return f"{s / 3600:.1f} h" if s >= 5400 else f"{s / 60:.0f} min"


# --- robot-run ---------------------------------------------------------------------------------
def _robot_run(ctx: RunContext, task: Task) -> tuple[dict | None, float, float, str, int]:
    from runtime.compare.outcomes import from_recording
    from runtime.recording.rosbag2 import bag_paths

    pl = ctx.placements[(task.site, task.placement)]
    name = f"{task.site}-{task.placement}-{task.filter}-s{task.seed}"
    out_dir = ctx.scratch / "recordings" / task.engine
    out_dir.mkdir(parents=True, exist_ok=True)
    bag, mcap = bag_paths(str(out_dir), name)
    shutil.rmtree(bag, ignore_errors=True)  # a run killed half-way is made again
    cmd = [
        sys.executable,
        "-c",
        "import sys; from runtime.cli.run import main; sys.exit(main(sys.argv[1:]))",
        "--placement",
        str(pl.path),
        "--seed",
        str(task.seed),
        "--filter",
        task.filter,
        "--out",
        str(out_dir),
        "--name",
        name,
        "--rerun",
        "off",
        "--no-frames",
        "--quiet",
        "--summary-json",
        str(out_dir / f".{name}.summary.json"),
    ]
    if ctx.waypoints:
        cmd += ["--waypoints", str(ctx.waypoints)]
    nice = ctx.nice
    t0 = time.monotonic()
    p = subprocess.Popen(
        cmd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=(lambda: os.nice(nice)) if nice else None,  # noqa: PLW1509
    )
    ctx.running.add(p)
    try:
        err_text = p.stderr.read() if p.stderr else ""
        _, status, usage = os.wait4(p.pid, 0)
    finally:
        ctx.running.discard(p)
    p.returncode = os.waitstatus_to_exitcode(status)
    wall = time.monotonic() - t0
    cpu = usage.ru_utime + usage.ru_stime  # the run and its children (wait4 sums them)
    (out_dir / f".{name}.summary.json").unlink(missing_ok=True)
    if p.returncode != 0 or not mcap.is_file():
        lines = err_text.strip().splitlines()
        note = f"robot-run exit {p.returncode}: {lines[-1] if lines else ''}"
        return None, wall, cpu, note, p.returncode
    row, _ = from_recording(bag)
    if row.get("filter") and row["filter"] != task.filter:  # never file a run under another
        note = f"the recording's filter is {row['filter']!r}, not {task.filter!r}"
        return None, wall, cpu, note, 2
    if not ctx.keep_recordings:
        shutil.rmtree(bag, ignore_errors=True)
    return row, wall, cpu, "", 0


def run_robot_runs(ctx: RunContext, tasks: list[Task], progress: Progress) -> None:
    def one(task: Task):
        # The lock-step run is deterministic in its seed, so a run that died of a runtime error
        # (e.g. the pump's wall-clock stall guard on a loaded machine) is made again as is.
        for attempt in range(1 + max(0, ctx.retries)):
            row, wall, cpu, note, rc = _robot_run(ctx, task)
            if row is not None or rc == 2 or attempt == ctx.retries:  # 2: bad input, final
                break
            progress.say(f"{task.relpath()}: {note}; trying again")
        if row is not None:
            fp = ctx.fingerprints[(task.engine, task.site, task.filter)]
            ctx.cache.write(task, row, fp, wall, cpu)
        return task, row, wall, note

    ex = cf.ThreadPoolExecutor(max_workers=max(1, ctx.jobs))
    try:
        futs = [ex.submit(one, t) for t in tasks]
        for f in cf.as_completed(futs):
            task, row, wall, note = f.result()
            if row is None:
                progress.errors.append(f"{task.relpath()}: {note}")
            progress.tick(task, row, wall, note)
    except BaseException:
        # Interrupted: start no further run, stop the running ones (their runs are not cached
        # and are made again from the start next time).
        ex.shutdown(wait=False, cancel_futures=True)
        for p in list(ctx.running):
            with contextlib.suppress(OSError):
                p.terminate()
        raise
    ex.shutdown(wait=True)


# --- fast engine -------------------------------------------------------------------------------
def fast_chunk(
    site,
    markers: tuple,
    filter_name: str,
    tasks: list[Task],
    options: dict,
    cache_root: str,
    fingerprint: dict,
) -> list[tuple[Task, dict, float, float]]:
    """Worker: the fast runs of ``tasks`` (one site, placement and filter), each cached as it
    finishes; returns ``(task, row, wall_s, cpu_s)``."""
    from runtime.simscore.runs import run_batch

    cache = RunCache(cache_root)
    out = []
    for t in tasks:
        c0, w0 = time.process_time(), time.perf_counter()
        (row,) = run_batch(site, markers, [t.seed], filter_name, options)
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
        cache.write(t, row, fingerprint, wall, cpu, row.get("filter_s"))
        out.append((t, row, wall, cpu))
    return out


def run_fast_runs(ctx: RunContext, tasks: list[Task], progress: Progress) -> None:

    groups: dict[tuple, list[Task]] = {}
    for t in tasks:
        groups.setdefault((t.site, t.placement, t.filter), []).append(t)
    options = {"route_limit": ctx.waypoints} if ctx.waypoints else {}
    items = []
    for (site, lab, filt), ts in groups.items():
        for i in range(0, len(ts), FAST_CHUNK):
            items.append((site, lab, filt, ts[i : i + FAST_CHUNK]))
    import multiprocessing as mp

    from runtime.simscore.runs import markers_tuple

    work = []
    for site, lab, filt, ts in items:
        pl = ctx.placements[(site, lab)]
        fp = ctx.fingerprints[("fast", site, filt)]
        args = (ctx.sites[site], markers_tuple(pl.markers), filt, ts, options, str(ctx.cache.root))
        work.append((*args, fp))
    # The workers ignore Ctrl-C; the parent stops them at once (a run cut short is not cached
    # and is made again from its start next time).
    pool = mp.get_context("spawn").Pool(max(1, ctx.jobs), initializer=_ignore_sigint)
    try:
        for ts, results in pool.imap_unordered(_fast_item, work):
            if isinstance(results, str):  # a worker's runtime error: named, not cached
                for t in ts:
                    progress.errors.append(f"{t.relpath()}: {results}")
                    progress.tick(t, None, 0.0, results)
                continue
            for t, row, wall, _ in results:
                progress.tick(t, row, wall)
    except BaseException:
        pool.terminate()
        pool.join()
        raise
    pool.close()
    pool.join()


def _ignore_sigint() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _fast_item(args: tuple):
    """Worker: ``(tasks, results)``, or ``(tasks, "Error: why")`` for a runtime error."""
    tasks = args[3]
    try:
        return tasks, fast_chunk(*args)
    except Exception as err:
        return tasks, f"{type(err).__name__}: {err}"


def run_tasks(ctx: RunContext, tasks: list[Task], say: Callable[[str], None]) -> list[str]:
    """Make ``tasks`` (robot-run ones first, then fast ones); returns the error lines."""
    errors: list[str] = []
    for engine, runner in (("robot-run", run_robot_runs), ("fast", run_fast_runs)):
        mine = [t for t in tasks if t.engine == engine]
        if mine:
            prog = Progress(len(mine), say)
            runner(ctx, mine, prog)
            errors += prog.errors
    return errors


__all__ = ["RunContext", "fast_chunk", "run_tasks"]
