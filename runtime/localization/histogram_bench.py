"""Benchmark of the histogram reference on the ECS site: replays of the sample recording, and
its sparse scatter predict against the dense shift-and-add it replaced.

    python -m runtime.localization.histogram_bench            # table
    python -m runtime.localization.histogram_bench --json     # machine-readable

Replays: ``recordings/sample/ecs-cd-s0.mcap`` (35 s of run, 29 predicts, 10 observations)
through each histogram config, as ``robot-replay --filter`` does (build, reset, the recorded
calls).  Reported per config: states, the largest support (states of non-zero probability),
the filter's time (median of ``--repeat`` replays, the first one also compiles or loads
numba's cache), the error of the estimate to the ground truth, and its distance to a
20 000-particle filter with the same observation model (``--pf-particles``; both report the
posterior mean, ``estimate: mean``: the default mode estimate jumps between cells).  The
particle filter converges to the same posterior, so that distance bounds the histogram's
discretization error plus the particles' Monte Carlo error.

Predict: one 1 m move with the default motion noise from a Gaussian belief (σ 0.1 m, 0.05 rad)
on the ECS map at ``--dense-cell`` m cells with every cell a state, by the scatter kernel and by
the dense shift-and-add over the whole grid (this module's ``dense_move``, the previous
implementation, kept as the baseline), in the same process; medians of ``--repeat`` runs, the
ratio, and the largest difference between the two results.
"""

from __future__ import annotations

import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from placement.ecs import BUNDLED_DIR as ECS_DIR
from plumbing.errors import InputError
from plumbing.kernel_cache import njit

from . import motion
from .histogram import _nodes

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "recordings" / "sample" / "ecs-cd-s0.mcap"
ECS = ECS_DIR / "site.yaml"

# posterior means on both sides (estimate: mean): the mode estimate jumps between grid cells
_MEAN = {"estimate": "mean"}
_BINARY = {"base": "binary", **_MEAN}
_RB = {"base": "range-bearing", **_MEAN}
CONFIGS = {
    "histogram": ({"base": "histogram", **_MEAN}, _BINARY),
    "histogram 0.10 m": ({"base": "histogram", "hist_cell_m": 0.1, **_MEAN}, _BINARY),
    "histogram 72 bins": ({"base": "histogram", "hist_n_theta": 72, **_MEAN}, _BINARY),
    "histogram range-bearing": (
        {"base": "histogram", "observation_model": "range-bearing", **_MEAN},
        _RB,
    ),
    "histogram range-bearing, no cell noise": (
        {
            "base": "histogram",
            "observation_model": "range-bearing",
            "hist_cell_noise": False,
            **_MEAN,
        },
        _RB,
    ),
}


@njit(cache=True)
def dense_move(b, out, thetas, xp, qp, xg, qg, d_lin, s_drift, res, dtheta, k23):
    """Baseline: the dense straight move, each node's mass split over 4 cells × 2 heading bins
    by shifting and adding the whole (heading, row, col) grid."""
    nt, rows, cols = b.shape
    ad = abs(d_lin)
    for kt in range(nt):
        c = math.cos(thetas[kt])
        s = math.sin(thetas[kt])
        for ip in range(xp.shape[0]):
            dist = d_lin + xp[ip]
            for i1 in range(xg.shape[0]):
                g1 = xg[i1]
                for i2 in range(xg.shape[0]):
                    q = qp[ip] * qg[i1] * qg[i2]
                    lat = ad * s_drift * (0.5 * g1 + k23 * xg[i2])
                    fc = (dist * c - lat * s) / res
                    fr = (dist * s + lat * c) / res
                    ft = kt + s_drift * g1 / dtheta
                    c0 = int(math.floor(fc))
                    r0 = int(math.floor(fr))
                    t0 = int(math.floor(ft))
                    ac = fc - c0
                    ar = fr - r0
                    at = ft - t0
                    for dt_ in range(2):
                        wt = (1.0 - at) if dt_ == 0 else at
                        if wt == 0.0:
                            continue
                        kd = (t0 + dt_) % nt
                        for dr in range(2):
                            wr = (1.0 - ar) if dr == 0 else ar
                            for dc in range(2):
                                wc = (1.0 - ac) if dc == 0 else ac
                                wgt = q * wt * wr * wc
                                if wgt == 0.0:
                                    continue
                                sr = r0 + dr
                                sc = c0 + dc
                                for r in range(max(0, -sr), min(rows, rows - sr)):
                                    for cc in range(max(0, -sc), min(cols, cols - sc)):
                                        out[kd, r + sr, cc + sc] += wgt * b[kt, r, cc]


def _errors(run, inputs) -> np.ndarray:
    from runtime.replay.inputs import truth_at

    tr = np.array([truth_at(inputs.truth, t) for t in run.t])
    return np.hypot(run.mean[:, 0] - tr[:, 0], run.mean[:, 1] - tr[:, 1])


def bench_replays(repeat: int, pf_particles: int, names, say) -> list[dict]:
    from runtime.localization import load_filter_config, make_filter
    from runtime.replay.engine import replay_filter
    from runtime.replay.inputs import load_inputs

    inputs = load_inputs(SAMPLE)
    rows = []
    for name in names:
        cfg, pf_cfg = CONFIGS[name]
        say(f"replaying {name} ...")
        times, run = [], None
        for _ in range(repeat):
            t0 = time.perf_counter()
            run = replay_filter(inputs, cfg)
            times.append(time.perf_counter() - t0)
        # the state count only: no models needed
        bare = load_filter_config(cfg).model_copy(update={"use_markers": False, "use_bump": False})
        flt = make_filter(bare, inputs.site, [])
        err = _errors(run, inputs)
        pf = replay_filter(inputs, {**pf_cfg, "n_particles": pf_particles}, seed=1)
        gap = np.hypot(*(pf.mean[:, :2] - run.mean[:, :2]).T)
        rows.append({
            "config": name, "states": flt.n, "cell_m": flt.cell, "bins": flt.nt,
            "first_s": round(times[0], 3), "median_s": round(statistics.median(times), 3),
            "runs": repeat, "err_truth_max_m": round(float(err.max()), 4),
            "err_truth_rmse_m": round(float(np.sqrt(np.mean(err**2))), 4),
            "gap_pf_max_m": round(float(gap.max()), 4),
            "gap_pf_mean_m": round(float(gap.mean()), 4),
            "spread_max_m": round(float(run.spread.max()), 4), "pf_particles": pf_particles,
        })  # fmt: skip
    return rows


def bench_predict(repeat: int, cell_m: float, say) -> dict:
    from placement.site import load_site
    from runtime.localization import make_filter

    site = load_site(ECS)
    cfg = {"base": "histogram", "hist_states": "all", "hist_cell_m": cell_m, "use_markers": False}
    flt = make_filter(cfg, site, [])
    flt.reset(site.start)
    say(f"predict on {flt.n} states ...")
    b = flt.p.reshape(flt.shape)
    d_lin = 1.0
    s_ang, s_lin, s_drift = motion.noise_sigmas(flt.cfg, d_lin, 0.0, 1.0)
    ts_sparse, ts_dense = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        sparse = flt._move(b, d_lin, s_lin, s_drift)
        ts_sparse.append(time.perf_counter() - t0)
    rows, cols = flt.grid.shape
    grid = np.zeros((flt.nt, rows, cols))
    grid[:, flt.cell_r, flt.cell_c] = b.T
    nq = flt.cfg.hist_quadrature
    xp, qp = _nodes(nq, s_lin)
    xg, qg = _nodes(min(nq, 3), 1.0)
    args = (flt.thetas, xp, qp, xg, qg, d_lin, s_drift, flt.cell, flt.dtheta, motion.INV_2SQRT3)
    dense_move(grid[:, :2, :2].copy(), np.zeros((flt.nt, 2, 2)), *args)  # compile / load
    for _ in range(repeat):
        out = np.zeros_like(grid)
        t0 = time.perf_counter()
        dense_move(grid, out, *args)
        ts_dense.append(time.perf_counter() - t0)
    diff = float(np.abs(out[:, flt.cell_r, flt.cell_c].T - sparse).max())
    ms, md = statistics.median(ts_sparse) * 1e3, statistics.median(ts_dense) * 1e3
    return {
        "states": flt.n, "cell_m": flt.cell, "support": int(np.count_nonzero(flt.p)),
        "scatter_ms": round(ms, 2), "dense_ms": round(md, 2), "speedup": round(md / ms, 1),
        "max_abs_diff": diff, "runs": repeat,
    }  # fmt: skip


def format_text(res: dict) -> str:
    lines = ["ECS sample replays (filter time; error of the estimate, m)"]
    lines.append(
        f"{'config':<40} {'states':>9} {'first s':>8} {'median s':>9} {'truth max':>10} "
        f"{'truth rms':>10} {'to PF max':>10} {'to PF mean':>10}"
    )
    for r in res["replays"]:
        lines.append(
            f"{r['config']:<40} {r['states']:>9} {r['first_s']:>8.2f} {r['median_s']:>9.2f} "
            f"{r['err_truth_max_m']:>10.3f} {r['err_truth_rmse_m']:>10.3f} "
            f"{r['gap_pf_max_m']:>10.3f} {r['gap_pf_mean_m']:>10.3f}"
        )
    p = res.get("predict")
    if p:
        lines.append(
            f"predict (1 m move, {p['states']} states of {p['cell_m']:g} m, support "
            f"{p['support']}): scatter {p['scatter_ms']:.1f} ms, dense shift-and-add "
            f"{p['dense_ms']:.1f} ms, x{p['speedup']:.1f}; max |diff| {p['max_abs_diff']:.1e}"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    from plumbing.cli_parser import OneLineParser

    p = OneLineParser(
        prog="python -m runtime.localization.histogram_bench",
        description="The histogram reference on the ECS site: sample replays and the predict "
        "kernel against the dense baseline.",
        epilog="example: python -m runtime.localization.histogram_bench --repeat 3 --json",
    )
    p.add_argument("--repeat", type=int, default=3, help="runs per measurement (median)")
    p.add_argument("--pf-particles", type=int, default=20_000)
    p.add_argument("--configs", nargs="+", default=list(CONFIGS), metavar="NAME")
    p.add_argument("--dense-cell", type=float, default=0.1, help="cell (m) of the predict bench")
    p.add_argument("--no-predict", action="store_true", help="skip the predict benchmark")
    p.add_argument("--json", action="store_true")
    p.add_argument("-q", "--quiet", action="store_true")
    args = p.parse_args(argv)
    say = (lambda s: None) if args.quiet else (lambda s: print(s, file=sys.stderr, flush=True))
    try:
        if not 1 <= args.repeat <= 20:
            raise InputError("<arg>", "must be 1..20", "--repeat")
        if not 100 <= args.pf_particles <= 1_000_000:
            raise InputError("<arg>", "must be 100..1000000", "--pf-particles")
        if not 0.05 <= args.dense_cell <= 1.0:
            raise InputError("<arg>", "must be 0.05..1.0", "--dense-cell")
        bad = [c for c in args.configs if c not in CONFIGS]
        if bad:
            raise InputError("<arg>", f"unknown config {bad[0]!r} (known: {', '.join(CONFIGS)})",
                             "--configs")  # fmt: skip
        res = {"replays": bench_replays(args.repeat, args.pf_particles, args.configs, say)}
        if not args.no_predict:
            res["predict"] = bench_predict(args.repeat, args.dense_cell, say)
    except InputError as err:
        print(str(err).splitlines()[0], file=sys.stderr)
        return 2
    print(json.dumps(res, indent=1) if args.json else format_text(res))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
