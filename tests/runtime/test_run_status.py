"""The live status line keeps its wall-clock rate with ``--realtime`` too.

The session used to call the status every 200 pump steps; with ``--realtime`` a step is one
control period of simulated time and lasts that long, so the line came once per 6-20 s (once in
12.8 s in the report), whatever ``--status-every`` said or whether stderr was a terminal.
"""

import asyncio
import time

from placement.placement_file import load_placement
from runtime.pipeline.session import RunOptions, run_session
from runtime.pipeline.short_site import write_short_site
from runtime.robot_config import default_robot_config


def test_realtime_runs_call_the_status_about_twice_a_second(tmp_path):
    calls: list[float] = []
    opts = RunOptions(
        placement=load_placement(write_short_site(tmp_path, route_x=(0.8, 1.8))),
        robot=default_robot_config(),
        rerun="off",
        handle_signals=False,
        realtime=True,
        record_frames=False,
        max_sim_s=8.0,  # a few wall seconds of the run are enough to see the rate
        status=lambda s: calls.append(time.perf_counter()),
    )
    rep = asyncio.run(run_session(opts))
    # Ending at --max-sim-s is a report, not InvalidStateError (the task was still cancelling).
    assert "simulated time limit" in rep.interrupted
    wall = rep.timings["run_wall_s"]
    assert wall > 5.0  # paced to wall time
    # The session's own bound is 0.5 s between calls; a loaded machine may stretch a few.
    assert len(calls) >= 0.5 * wall / 0.5, (len(calls), wall)
    gaps = sorted(b - a for a, b in zip(calls, calls[1:], strict=False))
    # The pump waits for detection jobs and a first snapshot compiles: a few longer gaps.
    assert gaps[len(gaps) // 2] < 0.75, gaps
