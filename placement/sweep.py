"""The thesis's simulation study (§4.3, Tables 4.1 and 4.2): every optimizer on maps 0..29.

One *task* is one optimization ``(map, algorithm, run)``.  HC, SA and CD are stochastic and run
``runs`` times (30 in the thesis) with seeds ``1000 * map + run``; UP and GH are deterministic
and run once, as in the thesis.  Each map is :func:`placement.hallway.generate_site` of its ID,
its candidates are sampled at ``sample_fraction`` (15 %) and ``k`` comes from
:func:`placement.hallway.suggested_k` (grows with the map, ~19 on average like Table 4.1).

Resumable: every finished task is written atomically as ``results/map003_cd_r07.json`` in the
output folder before the next is collected, and a rerun skips the tasks whose file exists (an
interrupted sweep keeps all it finished).  ``config.json`` pins the settings a result depends
on; resuming with different settings is refused instead of mixing results.

Outputs (:func:`write_reports`): ``scores.md``/``scores.csv`` (Table 4.1 layout: mean ± std of
the score per map and algorithm, plus an ALL row), ``seconds.md``/``seconds.csv`` (Table 4.2),
``sweep.png`` (score per map relative to GH, and seconds), ``summary.json`` with the check of
the thesis's finding GH ≈ HC ≈ CD < SA ≪ UP, UP ≈ 3×GH, SA ≈ 1.6×GH.
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import io
import json
import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from placement.algorithms import ALGORITHMS
from plumbing.errors import InputError

DETERMINISTIC = ("up", "gh")
RESULT_VERSION = 1

# The thesis's finding, and the tolerances we judge "≈" with (ratios of the ALL-row means).
THESIS_RATIOS = {"up/gh": 3.25, "sa/gh": 1.66, "hc/gh": 1.03, "cd/gh": 1.03}
SIMILAR_TOL = 0.15  # GH, HC, CD within 15 % of each other
RATIO_BANDS = {"up/gh": (2.0, 4.5), "sa/gh": (1.25, 2.2)}


@dataclass(frozen=True)
class SweepConfig:
    maps: tuple[int, ...] = tuple(range(30))
    runs: int = 30
    algorithms: tuple[str, ...] = ALGORITHMS
    sample_fraction: float = 0.15
    scorer: str = "set"
    k_override: int | None = None  # same k on every map (tests); None = suggested_k

    def settings(self) -> dict:
        """What a stored result depends on (maps, runs and algorithms may grow on resume)."""
        return {
            "version": RESULT_VERSION,
            "sample_fraction": self.sample_fraction,
            "scorer": self.scorer,
            "k_override": self.k_override,
        }


@dataclass(frozen=True)
class Task:
    map_id: int
    algorithm: str
    run: int

    @property
    def seed(self) -> int:
        return 1000 * self.map_id + self.run

    @property
    def name(self) -> str:
        return f"map{self.map_id:03d}_{self.algorithm}_r{self.run:02d}"


def tasks(config: SweepConfig) -> list[Task]:
    out: list[Task] = []
    for m in config.maps:
        for a in config.algorithms:
            n = 1 if a in DETERMINISTIC else config.runs
            out.extend(Task(m, a, r) for r in range(n))
    return out


# --- one task (runs in a worker) --------------------------------------------------------------
@lru_cache(maxsize=4)
def _map_problem(map_id: int, sample_fraction: float):
    """(problem, site) of one generated map; cached per worker process."""
    from placement.hallway import generate_site
    from placement.problem import PlacementProblem

    site = generate_site(map_id)
    return PlacementProblem.from_site(site, sample_fraction=sample_fraction), site


def map_k(map_id: int, config: SweepConfig) -> int:
    """The k a map's runs use (computed in the parent too, to spot stale stored results)."""
    if config.k_override:
        return int(config.k_override)
    return _suggested_k(map_id)


@lru_cache(maxsize=256)
def _suggested_k(map_id: int) -> int:
    from placement.hallway import generate_site, suggested_k

    return int(suggested_k(generate_site(map_id)))


_WARM: set[tuple[str, str]] = set()


def _warm_up(algorithm: str, scorer: str, problem) -> None:
    """Run each algorithm once, untimed, per worker process: the first call of a numba kernel
    compiles (or loads) it, and that must not count as the first run's seconds."""
    from placement.optimizers import optimize

    if (algorithm, scorer) in _WARM or problem.n_candidates < 3:
        return
    _WARM.add((algorithm, scorer))
    optimize(problem, algorithm, 2, seed=0, scorer=scorer)


def run_task(task: Task, config: SweepConfig) -> dict:
    """Run one optimization; returns the JSON-able result record."""
    from placement.optimizers import optimize

    problem, _ = _map_problem(task.map_id, config.sample_fraction)
    k_requested = map_k(task.map_id, config)
    k = max(1, min(k_requested, problem.n_candidates - 1))
    _warm_up(task.algorithm, config.scorer, problem)
    res = optimize(problem, task.algorithm, k, seed=task.seed, scorer=config.scorer)
    return {
        "version": RESULT_VERSION,
        "map_id": task.map_id,
        "algorithm": task.algorithm,
        "run": task.run,
        "seed": task.seed,
        "k": k,
        "k_requested": k_requested,
        "candidates": problem.n_candidates,
        "waypoints": problem.n_waypoints,
        "score": float(res.score),
        "seconds": float(res.seconds),
        "evaluations": int(res.evaluations),
        "indices": [int(i) for i in res.indices],
        "params": dict(res.params or {}),
        "stats": dict(getattr(res, "stats", None) or {}),
        "scorer": config.scorer,
        "sample_fraction": config.sample_fraction,
    }


# --- the sweep ----------------------------------------------------------------------------------
def result_path(out_dir: Path, task: Task) -> Path:
    return Path(out_dir) / "results" / f"{task.name}.json"


def _atomic_json(path: Path, obj) -> None:
    from plumbing.atomic import atomic_write_text
    from plumbing.json_default import json_default

    text = json.dumps(obj, indent=1, sort_keys=True, default=json_default)
    atomic_write_text(path, text + "\n")


def load_result(path: Path) -> dict | None:
    """A stored result, or None when missing or unreadable (then the task is rerun)."""
    path = Path(path)
    if not path.is_file():  # a FIFO would block the read forever
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):  # RecursionError: absurdly nested JSON
        return None
    if not isinstance(data, dict) or data.get("version") != RESULT_VERSION:
        return None
    if not isinstance(data.get("score"), int | float):
        return None
    return data


def prepare_output(out_dir: Path, config: SweepConfig) -> None:
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(out_dir, "exists and is not a folder", "--output")
    (out_dir / "results").mkdir(parents=True, exist_ok=True)
    cfg_path = out_dir / "config.json"
    want = config.settings()
    if cfg_path.is_file():
        try:
            have = json.loads(cfg_path.read_text(encoding="utf-8"))
        except (OSError, ValueError, RecursionError):
            have = None
        if have != want:
            raise InputError(
                cfg_path,
                f"this folder holds a sweep with other settings ({have}); use another --output",
            )
    else:
        _atomic_json(cfg_path, want)


@dataclass
class SweepRun:
    results: list[dict]
    skipped: int
    ran: int
    seconds: float
    failures: list[str] = field(default_factory=list)


def run_sweep(
    config: SweepConfig,
    out_dir: str | Path,
    executor: cf.Executor | None = None,
    progress: Callable[[int, int], None] | None = None,
    max_in_flight: int | None = None,
) -> SweepRun:
    """Run (or resume) the sweep into ``out_dir`` on ``executor`` (in-process if None)."""
    from placement.executors import InlineExecutor

    out_dir = Path(out_dir)
    prepare_output(out_dir, config)
    all_tasks = tasks(config)
    done: dict[Task, dict] = {}
    todo: list[Task] = []
    for t in all_tasks:
        r = load_result(result_path(out_dir, t))
        # A result made with another k (e.g. the generator's k rule changed) is stale.
        if r is not None and r.get("k_requested") == map_k(t.map_id, config):
            done[t] = r
        else:
            todo.append(t)
    skipped = len(done)
    total = len(all_tasks)
    if progress:
        progress(len(done), total)
    ex = executor or InlineExecutor()
    t0 = time.perf_counter()
    failures: list[str] = []
    # Bound the futures in flight so a huge sweep does not queue everything at once, and so
    # an interrupt loses at most that many running tasks.
    window = max_in_flight or 64
    pending: dict[cf.Future, Task] = {}
    it = iter(todo)
    try:
        while True:
            while len(pending) < window:
                nxt = next(it, None)
                if nxt is None:
                    break
                pending[ex.submit(run_task, nxt, config)] = nxt
            if not pending:
                break
            finished, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            for fut in finished:
                t = pending.pop(fut)
                try:
                    rec = fut.result()
                except Exception as err:  # keep the others; report and rerun next time
                    failures.append(f"{t.name}: {type(err).__name__}: {err}")
                    continue
                _atomic_json(result_path(out_dir, t), rec)
                done[t] = rec
                if progress:
                    progress(len(done), total)
    except BaseException:
        for fut in pending:
            fut.cancel()
        raise
    ordered = [done[t] for t in all_tasks if t in done]
    return SweepRun(ordered, skipped, len(done) - skipped, time.perf_counter() - t0, failures)


# --- tables -------------------------------------------------------------------------------------
def summarize(results: Iterable[dict], algorithms: Iterable[str] = ALGORITHMS) -> dict:
    """Per map and algorithm: mean/std/n of score and seconds; plus the ALL row and the check."""
    algs = [a for a in algorithms]
    by: dict[tuple[int, str], list[dict]] = {}
    ks: dict[int, int] = {}
    for r in results:
        by.setdefault((r["map_id"], r["algorithm"]), []).append(r)
        ks[r["map_id"]] = r["k"]
    maps = sorted(ks)
    rows = []
    for m in maps:
        row: dict[str, Any] = {"map_id": m, "k": ks[m]}
        for a in algs:
            rs = by.get((m, a), [])
            sc = np.array([r["score"] for r in rs], float)
            se = np.array([r["seconds"] for r in rs], float)
            row[a] = {
                "n": len(rs),
                "score_mean": float(sc.mean()) if len(sc) else None,
                "score_std": float(sc.std(ddof=1)) if len(sc) > 1 else 0.0,
                "seconds_mean": float(se.mean()) if len(se) else None,
                "seconds_std": float(se.std(ddof=1)) if len(se) > 1 else 0.0,
            }
        rows.append(row)
    # ALL row as in the thesis: mean and std over maps of the per-map means.
    all_row: dict = {"map_id": "ALL", "k": float(np.mean([ks[m] for m in maps])) if maps else 0}
    for a in algs:
        means = [r[a]["score_mean"] for r in rows if r[a]["score_mean"] is not None]
        secs = [r[a]["seconds_mean"] for r in rows if r[a]["seconds_mean"] is not None]
        all_row[a] = {
            "n": len(means),
            "score_mean": float(np.mean(means)) if means else None,
            "score_std": float(np.std(means, ddof=1)) if len(means) > 1 else 0.0,
            "seconds_mean": float(np.mean(secs)) if secs else None,
            "seconds_std": float(np.std(secs, ddof=1)) if len(secs) > 1 else 0.0,
        }
    return {
        "algorithms": algs,
        "rows": rows,
        "all": all_row,
        "finding": check_finding(all_row, rows, algs),
    }


def check_finding(all_row: dict, rows: list[dict], algs: list[str]) -> dict:
    """Does GH ≈ HC ≈ CD < SA ≪ UP hold, with UP ≈ 3×GH and SA ≈ 1.6×GH?"""
    mean = {a: all_row[a]["score_mean"] for a in algs}
    out: dict = {"thesis_ratios": THESIS_RATIOS, "bands": RATIO_BANDS, "similar_tol": SIMILAR_TOL}
    if mean.get("gh") in (None, 0):
        out["holds"] = None
        out["note"] = "needs GH results"
        return out
    ratios = {f"{a}/gh": mean[a] / mean["gh"] for a in algs if a != "gh" and mean[a] is not None}
    per_map = {}
    for a in algs:
        if a == "gh":
            continue
        vals = [
            r[a]["score_mean"] / r["gh"]["score_mean"]
            for r in rows
            if r[a]["score_mean"] is not None and r["gh"]["score_mean"]
        ]
        if vals:
            per_map[f"{a}/gh"] = float(np.mean(vals))
    out["ratios"] = ratios
    out["mean_per_map_ratios"] = per_map
    checks = {}
    trio = [mean[a] for a in ("gh", "hc", "cd") if mean.get(a) is not None]
    if len(trio) >= 2:
        checks["gh~hc~cd"] = (max(trio) / min(trio) - 1.0) <= SIMILAR_TOL
    if mean.get("sa") is not None and trio:
        checks["trio<sa"] = max(trio) < mean["sa"]
    if mean.get("sa") is not None and mean.get("up") is not None:
        checks["sa<<up"] = mean["up"] > 1.3 * mean["sa"]
    for key, (lo, hi) in RATIO_BANDS.items():
        if key in ratios:
            checks[f"{key} in [{lo}, {hi}]"] = lo <= ratios[key] <= hi
    out["checks"] = checks
    out["holds"] = bool(checks) and all(checks.values())
    return out


def _fmt(v: float | None, std: float | None = None, n: int = 1) -> str:
    if v is None:
        return "-"
    s = f"{v:.2E}"
    return f"{s} ±{std:.2E}" if n > 1 and std is not None else s


def _fmt_s(v: float | None, std: float | None = None, n: int = 1) -> str:
    if v is None:
        return "-"
    return f"{v:.3f} ± {std:.3f}" if n > 1 and std is not None else f"{v:.3f}"


def table_rows(summary: dict, what: str) -> tuple[list[str], list[list[str]], list[list]]:
    """(header, formatted rows, raw CSV rows) for ``what`` in {"score", "seconds"}."""
    algs = summary["algorithms"]
    header = ["Map ID", "# of Markers"] + [a.upper() for a in algs]
    fmt = _fmt if what == "score" else _fmt_s
    text, raw = [], []
    for row in [*summary["rows"], summary["all"]]:
        mid = row["map_id"]
        label = f"{mid:03d}" if isinstance(mid, int) else str(mid)
        k = row["k"]
        cells = [label, f"{k:.1f}" if isinstance(k, float) else str(k)]
        rr: list = [mid, k]
        for a in algs:
            c = row[a]
            n = c["n"] if mid != "ALL" else max(c["n"], 2)
            cells.append(fmt(c[f"{what}_mean"], c[f"{what}_std"], n))
            rr += [c[f"{what}_mean"], c[f"{what}_std"], c["n"]]
        text.append(cells)
        raw.append(rr)
    return header, text, raw


def markdown_table(summary: dict, what: str) -> str:
    header, rows, _ = table_rows(summary, what)
    unit = "score (dm², lower is better)" if what == "score" else "seconds per run"
    lines = [f"<!-- {unit}; mean ± std over runs (ALL: over the per-map means) -->"]
    lines.append("| " + " | ".join(header) + " |")
    lines.append("|" + "|".join("---" for _ in header) + "|")
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def csv_table(summary: dict, what: str) -> str:
    algs = summary["algorithms"]
    header = ["map_id", "k"]
    for a in algs:
        header += [f"{a}_{what}_mean", f"{a}_{what}_std", f"{a}_n"]
    _, _, raw = table_rows(summary, what)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in raw:
        w.writerow(["" if v is None else v for v in r])
    return buf.getvalue()


def plot(summary: dict) -> bytes:
    """PNG: per map, each algorithm's mean score relative to GH; and mean seconds (log)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    algs = summary["algorithms"]
    rows = summary["rows"]
    maps = [r["map_id"] for r in rows]
    fig = Figure(figsize=(10, 7), dpi=100)
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2)
    x = np.arange(len(maps))
    width = 0.8 / max(1, len(algs))
    colours = {"up": "#7f7f7f", "hc": "#1f77b4", "sa": "#d62728", "cd": "#2ca02c", "gh": "#ff7f0e"}
    for i, a in enumerate(algs):
        ref = [r["gh"]["score_mean"] if "gh" in r else None for r in rows]
        ys = [
            (r[a]["score_mean"] / g) if (r[a]["score_mean"] is not None and g) else np.nan
            for r, g in zip(rows, ref)
        ]
        err = [
            (r[a]["score_std"] / g) if (r[a]["score_mean"] is not None and g) else 0
            for r, g in zip(rows, ref)
        ]
        ax1.bar(x + i * width, ys, width, yerr=err, label=a.upper(), color=colours.get(a))
        secs = [r[a]["seconds_mean"] or np.nan for r in rows]
        ax2.plot(x, secs, "o-", label=a.upper(), color=colours.get(a), ms=3)
    ax1.axhline(1.0, color="k", lw=0.6)
    ax1.set_ylabel("mean score / GH score")
    ax1.set_xticks(x + 0.4 - width / 2, [f"{m:03d}" for m in maps], fontsize=7, rotation=90)
    ax1.legend(ncol=len(algs), fontsize=8)
    f = summary["finding"]
    if f.get("ratios"):
        ax1.set_title(
            "score relative to GH (thesis: UP 3.25x, SA 1.66x) - ours: "
            + ", ".join(f"{k} {v:.2f}" for k, v in f["ratios"].items()),
            fontsize=9,
        )
    ax2.set_yscale("log")
    ax2.legend(ncol=len(algs), fontsize=8)
    ax2.set_ylabel("seconds per run")
    ax2.set_xticks(x, [f"{m:03d}" for m in maps], fontsize=7, rotation=90)
    ax2.set_xlabel("map ID")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def write_reports(out_dir: str | Path, summary: dict, extra: dict | None = None) -> list[Path]:
    from plumbing.atomic import atomic_write_bytes, atomic_write_text

    out_dir = Path(out_dir)
    files = []
    for what, stem in (("score", "scores"), ("seconds", "seconds")):
        files.append(atomic_write_text(out_dir / f"{stem}.md", markdown_table(summary, what)))
        files.append(atomic_write_text(out_dir / f"{stem}.csv", csv_table(summary, what)))
    files.append(atomic_write_bytes(out_dir / "sweep.png", plot(summary)))
    body = dict(summary, **(extra or {}))
    files.append(
        atomic_write_text(out_dir / "summary.json", json.dumps(body, indent=1, default=str) + "\n")
    )
    return files


def finding_lines(summary: dict) -> list[str]:
    f = summary["finding"]
    if f.get("holds") is None:
        return [f"thesis finding: not checked ({f.get('note')})"]
    lines = [
        "thesis finding GH ~ HC ~ CD < SA << UP, UP ~ 3x GH, SA ~ 1.6x GH: "
        + ("HOLDS" if f["holds"] else "does NOT hold")
    ]
    lines.append(
        "  ratios of ALL-row means (thesis): "
        + ", ".join(
            f"{k} {v:.2f} ({THESIS_RATIOS.get(k, math.nan):.2f})" for k, v in f["ratios"].items()
        )
    )
    for name, ok in f["checks"].items():
        lines.append(f"  {'ok ' if ok else 'NO '} {name}")
    return lines


__all__ = [
    "ALGORITHMS",
    "SweepConfig",
    "SweepRun",
    "Task",
    "csv_table",
    "load_result",
    "markdown_table",
    "plot",
    "result_path",
    "run_sweep",
    "run_task",
    "summarize",
    "tasks",
    "write_reports",
]
