"""Benchmark: replaying a recording through a filter vs the recording's own duration.

    python -m runtime.replay.bench [--recording recordings/sample/ecs-cd-s0.mcap]
                                   [--filter thesis] [--repeat 5] [--json]

Reports medians over ``--repeat`` warm repeats (the first, untimed, pays numba's compilation):
the filter replay alone (``replay_filter``: rebuilding the filter and making every recorded
call), and end to end (reading the MCAP without images + loading its attachments + the
replay), each with its ratio to the recorded run's simulated duration.  Goal: ≥ 50×.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

DEFAULT = Path(__file__).resolve().parents[2] / "recordings" / "sample" / "ecs-cd-s0.mcap"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m runtime.replay.bench",
        description="Time robot-replay's filter replay against the recording's duration.",
        epilog="example: python -m runtime.replay.bench --filter thesis --repeat 5 --json",
    )
    p.add_argument("--recording", type=Path, default=DEFAULT)
    p.add_argument("--filter", default="thesis")
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)

    from runtime.replay.engine import replay_filter
    from runtime.replay.inputs import load_inputs

    inputs = load_inputs(args.recording)
    replay_filter(inputs, args.filter)  # warm-up: numba compilation, caches
    t_filter, t_total, t_inside = [], [], []
    for r in range(args.repeat):
        t0 = time.perf_counter()
        inp = load_inputs(args.recording)
        t1 = time.perf_counter()
        run = replay_filter(inp, args.filter)
        t2 = time.perf_counter()
        inp.tmpdir.cleanup()
        t_filter.append(t2 - t1)
        t_total.append(t2 - t0)
        t_inside.append(run.runtime_s)
        print(
            f"  repeat {r + 1}/{args.repeat}: replay {t2 - t1:.3f} s, total {t2 - t0:.3f} s",
            file=sys.stderr,
        )
    dur = inputs.duration_s
    mf, mt = statistics.median(t_filter), statistics.median(t_total)
    out = {
        "recording": str(args.recording),
        "filter": args.filter,
        "recording_duration_s": round(dur, 3),
        "steps": len(inputs.steps),
        "replay_s_median": round(mf, 4),
        "filter_calls_s_median": round(statistics.median(t_inside), 4),
        "end_to_end_s_median": round(mt, 4),
        "speedup_replay": round(dur / mf, 1),
        "speedup_end_to_end": round(dur / mt, 1),
        "goal_speedup": 50.0,
    }
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(
            f"{args.recording.name} ({dur:.1f} s of run) through {args.filter}: replay median "
            f"{mf:.3f} s = {out['speedup_replay']}x faster than the run (goal 50x); end to end "
            f"(read + attachments + replay) {mt:.3f} s = {out['speedup_end_to_end']}x"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
