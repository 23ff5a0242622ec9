"""The live Foxglove WebSocket server: a protocol client subscribes and gets the recording's
topics (same schemas, same CDR), latched ones included; ``robot-run --foxglove`` streams."""

from __future__ import annotations

import asyncio
import importlib.util
import signal
import socket
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from runtime.bus import Bus
from runtime.pipeline.short_site import write_short_site
from runtime.pipeline.sinks import RecordingSinks, make_foxglove
from runtime.recording import cdr, synthetic
from runtime.recording.ros2_msgs import schema_text

sys.path.insert(0, str(Path(__file__).parent))
from foxglove_client import receive  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def feed_until(bus: Bus, stop: threading.Event, seconds: float = 600.0) -> None:
    """Publish synthetic messages (looping over a 2 s stream) until ``stop`` is set."""
    msgs = list(synthetic.messages(2.0, cameras=2))
    n = 0
    while not stop.is_set() and n < 200:  # bounded: 200 loops
        for m in msgs:
            bus.publish(m)
        n += 1
        stop.wait(0.05)


def test_a_client_subscribes_and_decodes_odom_and_the_latched_map(tmp_path):
    """Fed as robot-run feeds it: a bus tap, the sinks' host."""
    site, placement = synthetic.make_site(tmp_path / "site")
    port = _free_port()
    spec = (make_foxglove, ("127.0.0.1", port, site, placement, None, {}))
    sinks = RecordingSinks({"foxglove": spec}, "thread")
    bus = Bus()
    bus.taps.append(sinks.tap)
    stop = threading.Event()
    feeder = threading.Thread(target=feed_until, args=(bus, stop), daemon=True)
    feeder.start()
    try:
        channels, got = asyncio.run(
            receive(f"ws://127.0.0.1:{port}", {"/odom": 3, "/map": 1, "/tf": 2}, deadline_s=60)
        )
    finally:
        stop.set()
        feeder.join(10)
        sinks.close()
    odom = channels["/odom"]
    assert odom["encoding"] == "cdr" and odom["schemaEncoding"] == "ros2msg"
    assert odom["schemaName"] == "nav_msgs/msg/Odometry"
    assert odom["schema"] == schema_text("nav_msgs/msg/Odometry")
    assert len(got["/odom"]) == 3
    msg = cdr.decoder("nav_msgs/msg/Odometry")(got["/odom"][0][1])
    assert msg.header.frame_id == "odom" and msg.child_frame_id == "base_link"
    # /map was written once, before the client came: it is re-sent on subscription
    assert len(got["/map"]) == 1
    grid = cdr.decoder("nav_msgs/msg/OccupancyGrid")(got["/map"][0][1])
    assert grid.info.width == site.map.state.shape[1]
    # every topic the recorder writes is advertised, with the recording's types
    assert "/tag_detections" in channels and "/camera_0/image_raw/compressed" in channels


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_robot_run_foxglove_streams_odom_live(tmp_path):
    port = _free_port()
    cmd = [
        sys.executable, "-m", "runtime.cli.run", "--placement", "cd.yaml", "--waypoints", "4",
        "--out", str(tmp_path / "runs"), "--name", "live", "--rerun", "off", "--quiet",
        "--no-frames", "--realtime", "--foxglove", str(port),
    ]  # fmt: skip
    # --realtime on four ECS route points (about 85 s): long enough for a client to join even
    # when the recording process (which hosts the server) starts slowly on a busy machine.
    # Once the client has what it waits for, the run is stopped as an operator would stop it
    # (SIGTERM), so the test does not wait out the route.
    proc = subprocess.Popen(
        cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        channels, got = asyncio.run(
            receive(f"ws://127.0.0.1:{port}", {"/odom": 5, "/tf_static": 1}, deadline_s=180)
        )
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
        try:
            out, err = proc.communicate(timeout=300)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, err = proc.communicate()
    assert proc.returncode in (0, 128 + signal.SIGTERM), err
    assert f"foxglove: ws://127.0.0.1:{port}" in err
    seen = {t: len(v) for t, v in got.items()}
    assert len(got["/odom"]) == 5 and got["/tf_static"], (seen, sorted(channels), err[-2000:])
    stamps = [t for t, _ in got["/odom"]]
    assert stamps == sorted(stamps) and len(set(stamps)) == 5
    dec = cdr.decoder("nav_msgs/msg/Odometry")
    assert all(dec(p).child_frame_id == "base_link" for _, p in got["/odom"])
    tfs = cdr.decoder("tf2_msgs/msg/TFMessage")(got["/tf_static"][0][1])
    assert {t.child_frame_id for t in tfs.transforms} >= {"camera_0", "camera_0_optical"}
    # the run's recording is still written as usual
    assert (tmp_path / "runs" / "live" / "live_0.mcap").stat().st_size > 0  # the run's bag


def test_foxglove_sdk_is_installed_with_the_dev_extra():
    assert importlib.util.find_spec("foxglove") is not None
    assert importlib.util.find_spec("websockets") is not None


def test_a_busy_port_is_one_line_before_the_run(tmp_path):
    placement = write_short_site(tmp_path / "site")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        port = s.getsockname()[1]
        cmd = [
            sys.executable, "-m", "runtime.cli.run", "--placement", str(placement),
            "--out", str(tmp_path / "runs"), "--foxglove", str(port),
        ]  # fmt: skip
        res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1 and "--foxglove" in res.stderr
    assert "Traceback" not in res.stderr
    assert not (tmp_path / "runs").exists()
    bad = subprocess.run(
        cmd[:-1] + ["http"], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert bad.returncode == 2 and "expected a port number" in bad.stderr
