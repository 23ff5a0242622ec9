"""Rerun's live sinks: ``spawn`` fails in one line up front without a display and the run
keeps its ``.rrd``; ``connect`` with a save path streams and writes the ``.rrd`` too."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import rerun as rr

from runtime.pipeline.short_site import write_short_site
from runtime.recording import synthetic
from runtime.recording.rerun_logger import RerunLogger, spawn_problem

ROOT = Path(__file__).resolve().parents[2]
RERUN = Path(sys.executable).with_name("rerun")


def _verify(rrd: Path) -> None:
    res = subprocess.run(
        [str(RERUN), "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=60
    )
    assert res.returncode == 0, res.stderr


def test_spawn_problem_names_the_missing_display():
    if sys.platform.startswith("linux"):
        assert "no display" in spawn_problem({"PATH": os.environ.get("PATH", "")})
    assert spawn_problem({"DISPLAY": ":0", "PATH": ""}) is None  # the venv's rerun is found


def test_robot_run_spawn_without_a_display_says_so_once_and_keeps_the_rrd(tmp_path):
    placement = write_short_site(tmp_path / "site")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    cmd = [
        sys.executable, "-m", "runtime.cli.run", "--placement", str(placement),
        "--out", str(tmp_path / "runs"), "--name", "sp", "--rerun", "spawn", "--quiet",
        "--no-frames",
    ]  # fmt: skip
    res = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if "spawn" in ln]
    assert len(lines) == 1 and "no display" in lines[0] and "sp.rrd" in lines[0]
    assert res.stderr.splitlines()[0] == lines[0]  # up front, before the run
    assert "Flush timed out" not in res.stderr
    rrd = tmp_path / "runs" / "sp.rrd"
    assert f"rrd: {rrd}" in res.stdout
    _verify(rrd)


def test_connect_with_a_save_path_streams_and_writes_the_rrd(tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    viewer = rr.RecordingStream("stand-in-viewer")  # a gRPC server like the viewer's
    url = viewer.serve_grpc(grpc_port=port)
    site, placement = synthetic.make_site(tmp_path / "site")
    rrd = tmp_path / "live.rrd"
    logger = RerunLogger(f"connect:{url}", site, placement, save_path=rrd)
    for m in synthetic.messages(1.0, cameras=1):
        logger.handle(m)
    stats = logger.close()
    assert stats["error"] is None and stats["save_path"] == str(rrd)
    _verify(rrd)
