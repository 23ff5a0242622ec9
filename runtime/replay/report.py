"""Per-filter figures of a replay: waypoint errors, ATE, final error, waypoints reached, runtime.

Definitions (the thesis measures a run only at its waypoints, §5.4; we add trajectory figures):

Names say what each distance is: ``estimate_error_m`` is the filter's estimate against the
truth; ``true_distance_to_waypoint_m`` is how far the robot really was from the waypoint mark.
Waypoints are numbered by route index (0 is the start, 1..N-1 the waypoints), as in every output.

* **estimate error at a waypoint** (``estimate_error_m``) — simulation: the distance between
  the filter's position estimate and the true position at the moment the live robot declared
  the waypoint reached (its ``waypoint`` event).  Hardware: the truth is known only as the
  operator's hand measurement ``m`` of the distance from the robot to the waypoint mark, so
  the filter's error is bracketed: ``| |E − W| − m | ≤ error ≤ |E − W| + m``
  (``estimate_error_low_m`` / ``estimate_error_high_m``).  The live filter's own row also carries
  ``true_distance_to_waypoint_m``, the figure the live run recorded (true distance robot →
  waypoint in simulation, the measurement on hardware: Tables E.1–E.6).
* **ATE RMSE** — :func:`runtime.replay.metrics.ate_rmse` over every estimate associated with a
  ground-truth pose within 50 ms (no alignment; the same number as ``evo_ape tum`` on the files
  ``--export-tum`` writes).  Hardware: not available (no ground truth).
* **final error** — the last estimate against the truth at that time.
* **waypoints reached** — open loop, so our definition: the waypoints from the start, in route
  order, up to the first one whose error exceeds ``reach_m`` (default 0.5 m, ``--reach-m``),
  counting the start like Tables E.1–E.6 do; only the waypoints the live run itself reached can
  count.  (Closed loop, a different filter would have steered elsewhere: this is what the
  filter's estimate would have been along the path the live robot actually drove.)
* **runtime** — seconds inside the filter's own calls (construction included, JIT compilation
  not: the kernels are warmed up before the clock starts), and the ratio of the recording's
  duration to it.
"""

from __future__ import annotations

import math

import numpy as np

from runtime.replay.engine import FilterRun
from runtime.replay.inputs import ReplayInputs, truth_at
from runtime.replay.metrics import associate, ate_rmse

DEFAULT_REACH_M = 0.5
ERR, ERR_LOW, ERR_HIGH = "estimate_error_m", "estimate_error_low_m", "estimate_error_high_m"
ASSOCIATE_DT = 0.05
# The reproduction contract: replaying with the live filter's config and seed gives the live
# estimates within this bound (metres for x, y; radians for theta).  It is not 0 because the
# filter's transcendental functions (numpy's SIMD exp/sin/cos, libm) may round differently in
# the last bit on another CPU (AVX-512 vs AVX2 vs arm64); on the machine that recorded, the
# difference is 0.  A genuine divergence (a resampling that picked another particle, a missed
# call) is many orders of magnitude larger.
REPRODUCE_TOL = 1e-9


def reproduces(max_abs_diff: float | None) -> bool:
    """Whether a replay's largest estimate difference from the live run is within the contract."""
    ok = max_abs_diff is not None and math.isfinite(max_abs_diff)
    return ok and max_abs_diff <= REPRODUCE_TOL


def _estimate_at(run: FilterRun, t: float) -> np.ndarray | None:
    """The filter's estimate in force at time t (the last one published at or before t)."""
    j = int(np.searchsorted(run.t, t + 1e-9, side="right")) - 1
    return run.mean[j] if j >= 0 else None


def ate_pairs(run: FilterRun, truth: np.ndarray):
    """The associated (estimate xy, truth xy) pairs ATE is computed from."""
    i_e, i_r = associate(run.t, truth[:, 0] if len(truth) else np.zeros(0), ASSOCIATE_DT)
    return run.mean[i_e, :2], truth[i_r, 1:3]


def filter_report(
    inputs: ReplayInputs, run: FilterRun, reach_m: float = DEFAULT_REACH_M, live: bool = False
) -> dict:
    sim = len(inputs.truth) > 0
    rows = []
    for w in inputs.waypoints:
        e = _estimate_at(run, w.t)
        row: dict = {"waypoint": w.index, "t": round(w.t, 3), "target": list(w.target)}
        if e is not None:
            row["estimate"] = [round(float(v), 4) for v in e]
        if live:
            row["true_distance_to_waypoint_m"] = w.error_m
        tr = truth_at(inputs.truth, w.t) if sim else None
        if e is None:
            row[ERR] = None
        elif tr is not None:
            row[ERR] = round(float(math.hypot(e[0] - tr[0], e[1] - tr[1])), 4)
        elif w.error_m is not None:
            d = math.hypot(e[0] - w.target[0], e[1] - w.target[1])
            row[ERR] = None
            row[ERR_LOW] = round(abs(d - w.error_m), 4)
            row[ERR_HIGH] = round(d + w.error_m, 4)
        else:
            row[ERR] = None
        rows.append(row)
    reached = 0
    for r in rows:
        err = r.get(ERR)
        if err is None and ERR_HIGH in r:
            err = r[ERR_LOW]  # hardware: reached unless even the best case is too far
        if err is None or not math.isfinite(err) or err > reach_m:
            break  # a non-finite error is invalid data, never a reached waypoint
        reached += 1
    ate = final = math.nan
    n_pairs = 0
    if sim and len(run.t):
        est_xy, ref_xy = ate_pairs(run, inputs.truth)
        n_pairs = len(est_xy)
        ate = ate_rmse(est_xy, ref_xy)
        tr = truth_at(inputs.truth, float(run.t[-1]))
        if tr is not None:
            final = float(math.hypot(run.mean[-1, 0] - tr[0], run.mean[-1, 1] - tr[1]))
    errs = [r[ERR] for r in rows if r.get(ERR) is not None and r["waypoint"] > 0]
    dur = inputs.duration_s
    return {
        "filter": run.name,
        "config": run.config if isinstance(run.config, str) else "<config>",
        "seed": run.seed,
        "estimates": int(len(run.t)),
        "waypoints": rows,
        "mean_estimate_error_m": round(float(np.mean(errs)), 4) if errs else None,
        "ate_rmse_m": None if math.isnan(ate) else round(ate, 4),
        "ate_pairs": n_pairs,
        "final_estimate_error_m": None if math.isnan(final) else round(final, 4),
        "reached": reached,
        "reach_m": reach_m,
        "runtime_s": round(run.runtime_s, 4),
        "speedup_vs_recording": round(dur / run.runtime_s, 1) if run.runtime_s > 0 else None,
        "calls": run.calls,
        "max_abs_diff_vs_live": float(np.max(np.abs(run.mean - run.live))) if len(run.t) else None,
    }


def format_report(report: dict) -> str:
    """Human-readable tables: one summary line per filter, then errors per waypoint."""
    lines = [
        f"recording {report['recording']}: {report['mode']}, live filter "
        f"{report['live_filter']} (seed {report['seed']}), {report['duration_s']:.1f} s, "
        f"{report['live_outcome']}"
        + (" [TRUNCATED: read up to the crash]" if report["truncated"] else "")
    ]
    if report.get("counterfactual"):
        lines.append("COUNTERFACTUAL, OPEN LOOP: " + report["counterfactual"]["note"])
    if report.get("redetect"):
        lines.append("re-detected: " + report["redetect"]["note"])
    # columns as wide as the longest filter name, so no name is ever cut
    name_w = max([22] + [len(r["filter"]) + 2 for r in report["filters"]])
    lines.append(
        f"{'filter':<{name_w}}{'ATE m':>8}{'final m':>9}{'mean wp m':>10}{'reached':>9}"
        f"{'runtime s':>11}{'x rec':>8}"
    )

    def f(v, fmt="{:.3f}"):
        return "-" if v is None else fmt.format(v)

    for r in report["filters"]:
        lines.append(
            f"{r['filter']:<{name_w}}{f(r['ate_rmse_m']):>8}{f(r['final_estimate_error_m']):>9}"
            f"{f(r['mean_estimate_error_m']):>10}"
            f"{str(r['reached']) + '/' + str(len(r['waypoints'])):>9}"
            f"{f(r['runtime_s']):>11}{f(r['speedup_vs_recording'], '{:.0f}'):>8}"
        )
    if report["filters"] and report["filters"][0]["waypoints"]:
        col_w = [max(13, len(r["filter"]) + 2) for r in report["filters"]]
        head = f"{'waypoint':>8} " + "".join(
            f"{r['filter']:>{w}}" for r, w in zip(report["filters"], col_w)
        )
        lines.append("estimate error at each waypoint (m; filter estimate vs truth):")
        lines.append(head)
        for k, w in enumerate(report["filters"][0]["waypoints"]):
            cells = []
            for r in report["filters"]:
                row = r["waypoints"][k]
                if row.get(ERR) is not None:
                    cells.append(f"{row[ERR]:.3f}")
                elif ERR_LOW in row:
                    cells.append(f"{row[ERR_LOW]:.2f}-{row[ERR_HIGH]:.2f}")
                else:
                    cells.append("-")
            label = "start" if w["waypoint"] == 0 else str(w["waypoint"])
            lines.append(f"{label:>8} " + "".join(f"{c:>{cw}}" for c, cw in zip(cells, col_w)))
    lines.append(
        f"reached = route points from the start (included) with estimate error <= "
        f"{report['reach_m']} m (open loop: along the path the live robot drove)"
    )
    for r in report["filters"]:
        if r.get("reproduces_live") is None:
            continue
        verdict = "reproduces" if r["reproduces_live"] else "does NOT reproduce"
        lines.append(
            f"{r['filter']}: {verdict} the live run (max |difference| "
            f"{r['max_abs_diff_vs_live']:.1e}, contract <= {REPRODUCE_TOL:.0e})"
        )
    for kind, path in report.get("files", {}).items():
        lines.append(f"{kind}: {path}")
    return "\n".join(lines)
