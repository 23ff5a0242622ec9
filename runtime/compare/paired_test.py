"""Does placement A beat placement B on the robot?  Both run on the same seeds (the same
simulated worlds), and the paired differences A − B get 95 % CIs.

    python -m runtime.compare.paired_test A.yaml B.yaml [--seeds 6000-6029]
                                          [--engine robot-run|fast] [--jobs 2] [--json] [-o F]

The differences are :func:`runtime.compare.study_stats.held_out_test`'s, the same as the
two-site report's held-out test: mean waypoint error over the reached waypoints, the penalized
error (unreached waypoints at 4 m), waypoints reached and runs completed.  ``robot-run`` is the
full simulated robot (rendered frames, the real detector), in worker processes; ``fast`` the
fast engine.  Both use the default filter.  Pick seeds that nothing was tuned on.
"""

from __future__ import annotations

import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from plumbing.cli_parser import OneLineParser
from plumbing.errors import InputError
from runtime.compare.json_command import add_run_options, run_json_command, say
from runtime.compare.options import ENGINES
from runtime.compare.seed_list import parse_seeds


def _chunk(args: tuple) -> tuple[int, list[dict]]:
    which, path, engine, seeds = args
    from placement.placement_file import load_placement
    from runtime.simscore.agreement import run_engine

    return which, run_engine(engine, load_placement(path), seeds)


def paired_test(a: str, b: str, seeds: list[int], engine: str = "robot-run", jobs: int = 2,
                say=None) -> dict:  # fmt: skip
    """Runs of both placements on ``seeds`` and the paired CIs of A − B (module doc)."""
    from placement.placement_file import load_placement
    from runtime.compare.stats import run_mean_error
    from runtime.compare.study_stats import held_out_test

    if engine not in ENGINES:
        raise InputError("<arg>", f"--engine must be one of {', '.join(ENGINES)}", "engine")
    for path in (a, b):
        load_placement(path)  # a bad file fails here, in one line, before any run
    n = max(1, jobs)
    parts = [seeds[i::n] for i in range(n) if seeds[i::n]]
    work = [(w, p, engine, s) for w, p in ((0, a), (1, b)) for s in parts]
    rows: dict[int, list[dict]] = {0: [], 1: []}
    ex = ProcessPoolExecutor(max_workers=n)
    try:
        for i, (which, rs) in enumerate(ex.map(_chunk, work), 1):
            rows[which] += rs
            if say:
                say(f"paired test: {i}/{len(work)} batches")
    finally:  # a failed batch cancels the ones not started
        ex.shutdown(cancel_futures=True)
    for w in rows:
        rows[w].sort(key=lambda r: r["seed"])

    def summary(rs: list[dict]) -> dict:
        errs = [e for e in map(run_mean_error, rs) if e is not None]
        return {
            "runs": len(rs),
            "completed": sum(1 for r in rs if r["ok"]),
            "reached_mean": sum(r["reached"] for r in rs) / len(rs),
            "mean_waypoint_error_m": sum(errs) / len(errs) if errs else None,
        }

    return {
        "a": str(a),
        "b": str(b),
        "engine": engine,
        "filter": "range-bearing (the default)",
        "seeds": seeds,
        "summary": {"a": summary(rows[0]), "b": summary(rows[1])},
        "a_minus_b": held_out_test(rows[0], rows[1]),
        "runs": {"a": rows[0], "b": rows[1]},
    }


def format_report(out: dict) -> str:
    seeds = out["seeds"]
    lines = [f"{out['engine']}, default filter, {len(seeds)} seeds ({min(seeds)}..{max(seeds)})"]
    for key in ("a", "b"):
        s = out["summary"][key]
        err = s["mean_waypoint_error_m"]
        lines.append(
            f"  {key} {Path(out[key]).name}: {s['completed']}/{s['runs']} completed, "
            f"{s['reached_mean']:.2f} reached, error " + ("-" if err is None else f"{err:.4f} m")
        )
    for k, c in out["a_minus_b"].items():
        if k == "runs" or not isinstance(c, dict) or c.get("diff") is None:
            continue
        tie = "excludes 0" if c.get("excludes_zero") else "a tie"
        lines.append(f"  a - b {k}: {c['diff']:+.4f} [{c['low']:+.4f}, {c['high']:+.4f}] ({tie})")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = OneLineParser(
        prog="python -m runtime.compare.paired_test",
        description="Run two placements on the same seeds and give paired CIs of A - B.",
        epilog="example: python -m runtime.compare.paired_test cd.yaml uniform.yaml "
        "--seeds 6000-6029 --engine robot-run --json",
    )
    ap.add_argument("a", help="placement A")
    ap.add_argument("b", help="placement B (the baseline)")
    add_run_options(ap, "6000-6029", "robot-run", output_note=" (with every run)")
    args = ap.parse_args(argv)
    return run_json_command(
        args,
        lambda: paired_test(
            args.a, args.b, parse_seeds(args.seeds), args.engine, args.jobs, say=say
        ),
        format_report,
    )


if __name__ == "__main__":
    sys.exit(main())
