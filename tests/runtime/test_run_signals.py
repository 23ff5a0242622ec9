"""robot-run as a subprocess, stopped from outside: SIGTERM (motors stop, valid MCAP and .rrd)
and kill -9 (the MCAP still reads up to about the last second).

Both runs start together on the ECS site with cd.yaml (a long run, so it is surely still
driving when the signal comes) to keep the wall time of this module down.
"""

import contextlib
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import rerun.chunk as rc

from runtime.messages import DriveCommand, NavEvent
from runtime.recording import read_recording

RERUN = Path(sys.executable).parent / "rerun"
STATUS = re.compile(rb"sim +([0-9.]+) s +\( *([0-9.]+)x")


def start(out: Path, name: str) -> subprocess.Popen:
    # Its own session, so kill -9 can take the whole process group (the run and its
    # recording process) down at once, like a power cut.
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "runtime.cli.run",
            "--placement",
            "cd.yaml",
            "--out",
            str(out),
            "--name",
            name,
            "--seed",
            "5",
            # stderr is a pipe: plain status lines, rate-limited; often enough to catch the run
            # early in its (long) route
            "--status-every",
            "0.5",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )


def wait_for_sim_time(proc: subprocess.Popen, t_min: float, timeout: float = 120.0):
    """Read the status line until simulated time passes ``t_min``; returns (sim_s, speed)."""
    os.set_blocking(proc.stderr.fileno(), False)
    buf = b""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.stderr.read()
        chunk = proc.stderr.read()
        if chunk:
            buf += chunk
            found = STATUS.findall(buf)
            if found and float(found[-1][0]) >= t_min:
                return float(found[-1][0]), float(found[-1][1])
        time.sleep(0.1)
    raise AssertionError("the run never got going: " + buf[-400:].decode(errors="replace"))


def test_sigterm_stops_the_motors_and_kill9_keeps_the_recording(tmp_path):
    term = start(tmp_path, "term")
    kill = start(tmp_path, "kill")
    try:
        wait_for_sim_time(term, 12.0)
        sim_at_kill, speed = wait_for_sim_time(kill, 12.0)
        time.sleep(1.5)  # past at least one recorder flush after the status line
        os.killpg(kill.pid, signal.SIGKILL)
        term.send_signal(signal.SIGTERM)
        rc_term = term.wait(timeout=60)
        kill.wait(timeout=10)
    finally:
        for p in (term, kill):
            if p.poll() is None:
                p.kill()
        for p in (term, kill):
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(p.pid, signal.SIGKILL)
    assert rc_term == 128 + signal.SIGTERM

    # SIGTERM: a complete, indexed MCAP whose last motor command is a stop.
    rec = read_recording(tmp_path / "term", include_images=False)  # the bag folder
    assert not rec.truncated
    drives = rec.of_type(DriveCommand)
    assert any(d.velocity_mm_s != 0 for d in drives)
    assert drives[-1].velocity_mm_s == 0
    kinds = [e.kind for e in rec.of_type(NavEvent)]
    assert kinds[0] == "start" and "done" not in kinds
    res = subprocess.run(
        [str(RERUN), "rrd", "verify", str(tmp_path / "term.rrd")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 0, res.stderr
    reader = rc.RrdReader(tmp_path / "term.rrd")
    assert len(reader.recordings()) == 1
    assert "/map/grid" in set(reader.store().schema().entity_paths())

    # kill -9: no footer, but everything up to about the last second reads back.
    rec = read_recording(tmp_path / "kill", include_images=False)
    assert rec.truncated
    assert rec.end_t >= sim_at_kill - 1.0 * speed  # at most ~1 s of wall time lost
    assert rec.of_type(NavEvent)[0].kind == "start"
    assert len(rec.of_type(DriveCommand)) > 0
