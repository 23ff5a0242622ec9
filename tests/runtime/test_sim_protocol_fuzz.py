"""The emulated devices survive every legal command, and any bytes at all.

* Query List / Sensors replies have no length byte, so no 255-byte limit: ``149, 5, 6,6,6,6,6``
  (260 bytes of reply) is legal and answered; only a stream frame is limited to 255 bytes.
* A protocol fuzz (hypothesis, derandomized: the same examples every run) sends random bytes and
  structured streams of real opcodes with random arguments at the Create emulator.  Afterwards
  it still answers a Sensors request for packet 7, and what it holds stays bounded.
* ``robot-sim create``: the reply goes out over the pty, and a crash of the serving thread ends
  the process with exit 1 and one line naming the cause (it used to exit 0).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import tracemalloc

import numpy as np
import pytest
import serial
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from runtime.protocols import create_oi as oi
from runtime.protocols.create_oi import Opcode
from runtime.sim import create_emulator as ce
from runtime.sim.default_world import corridor_site
from runtime.sim.robot import SimRobot

SETTINGS = settings(
    max_examples=120,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
    derandomize=True,
    database=None,
)
PACKET_IDS = sorted(set(oi.PACKETS) | set(oi.GROUPS))
BIG_QUERY = bytes([149, 5, 6, 6, 6, 6, 6])  # 5 x 52 bytes of group 6


@pytest.fixture(scope="module")
def robot():
    r = SimRobot(corridor_site(), seed=0)
    yield r
    r.close()


def _command(draw_op, draw_bytes, draw_ids):
    """One command with a real opcode and arguments of the right length (random values)."""
    op = draw_op
    fixed = oi.ARG_BYTES[op]
    if fixed is not None:
        return bytes([op]) + draw_bytes[:fixed].ljust(fixed, b"\0")
    if op == Opcode.SONG:
        count = len(draw_ids) % 17
        return bytes([op, draw_ids[0] if draw_ids else 0, count]) + bytes(2 * count)
    args = bytes(draw_ids) if op in (Opcode.QUERY_LIST, Opcode.STREAM) else draw_bytes
    return bytes([op, len(args)]) + args


commands = st.builds(
    _command,
    st.sampled_from(sorted(oi.ARG_BYTES)),
    st.binary(max_size=40),
    st.lists(st.sampled_from(PACKET_IDS) | st.integers(0, 255), max_size=255),
)
# Group requests, long ones too: a reply or frame past 255 bytes is the edge that broke.
group_requests = st.builds(
    lambda op, ids: bytes([op, len(ids)]) + bytes(ids),
    st.sampled_from([Opcode.QUERY_LIST, Opcode.STREAM]),
    st.lists(st.sampled_from(sorted(oi.GROUPS)), min_size=1, max_size=40),
)
streams = st.binary(max_size=3000) | st.lists(commands | group_requests, max_size=30).map(b"".join)


def _still_answers(emu) -> bytes:
    """Packet 7 after the fuzz.  A pending Wait or a script that plays itself legitimately
    keeps the OI from reading on (the manual: it reacts to no input until the wait ends), so
    the OI's input is cleared first, as a power cycle would."""
    emu._wait = None
    emu.inbuf.clear()
    emu.feed(oi.start() + oi.stream([]) + oi.sensors(7))
    return emu.tick(emu.now, 0.005)


def _assert_bounded(emu) -> None:
    assert len(emu.inbuf) <= ce.MAX_INPUT_BYTES
    assert len(emu._encoders) <= 256
    assert len(emu.songs) <= 16 and len(emu.script) <= 255


def test_a_query_list_reply_longer_than_255_bytes_is_answered(robot):
    emu = robot.create
    emu.inbuf.clear()
    emu.feed(oi.start() + BIG_QUERY)
    out = emu.tick(emu.now, 0.005)  # raised ValueError: stream body longer than 255 bytes
    assert len(out) == 5 * oi.packet_size(6) == 260
    assert oi.decode_sensors([6], out[:52])[35] == int(oi.Mode.PASSIVE)
    with pytest.raises(ValueError, match="at most 255"):  # a stream frame still cannot
        oi.FrameEncoder([6] * 5).frame({})


def test_a_stream_request_longer_than_a_frame_streams_what_fits(robot):
    emu = robot.create
    emu.inbuf.clear()
    emu.feed(oi.start() + bytes([148, 5, 6, 6, 6, 6, 6]))
    out = emu.tick(emu.now, 0.005)
    assert out[0] == oi.STREAM_HEADER and oi.verify_stream_frame(out)
    assert out[1] <= 255
    emu.feed(oi.stream([]))
    emu.tick(emu.now, 0.005)


@SETTINGS
@given(data=st.lists(streams, min_size=1, max_size=4))
def test_fuzzed_byte_streams_leave_the_emulator_answering(robot, data):
    emu = robot.create
    emu.inbuf.clear()
    emu._wait = None
    emu.feed(oi.start() + oi.full())
    for chunk in data:
        emu.feed(chunk)
        for _ in range(3):
            assert isinstance(emu.tick(emu.now, 0.005), bytes)
        _assert_bounded(emu)
    out = _still_answers(emu)
    assert len(out) == 1 and out[0] <= 0x1F, out


def test_memory_stays_bounded_under_a_long_fuzz(robot):
    """A fixed-seed stream of about 200 KB of commands: the traced memory stops growing."""
    rng = np.random.default_rng(7)
    ops = np.array(sorted(oi.ARG_BYTES))
    emu = robot.create

    def burst(n: int) -> None:
        for _ in range(n):
            op = int(rng.choice(ops))
            if op in (Opcode.QUERY_LIST, Opcode.STREAM):
                ids = rng.choice(PACKET_IDS, int(rng.integers(0, 256))).astype(np.uint8)
                cmd = bytes([op, len(ids)]) + ids.tobytes()
            else:
                cmd = _command(op, rng.bytes(40), list(rng.integers(0, 256, 20)))
            emu.feed(cmd)
            emu._wait = None
            emu.tick(emu.now, 0.005)

    def ours() -> int:  # bytes held by the simulator's own code (not numba compiling)
        only = [tracemalloc.Filter(True, f"*{os.sep}runtime{os.sep}*")]
        return sum(
            s.size for s in tracemalloc.take_snapshot().filter_traces(only).statistics("filename")
        )

    emu.inbuf.clear()
    burst(400)  # the caches fill
    tracemalloc.start()
    try:
        before = ours()
        burst(1200)
        grown = ours() - before
    finally:
        tracemalloc.stop()
    _assert_bounded(emu)
    assert grown < 1 << 20, grown  # input capped at 64 KiB, short lists' encoders cached
    assert len(_still_answers(emu)) == 1


def _start_robot_sim(tmp_path, which="create"):
    proc = subprocess.Popen(
        [sys.executable, "-m", "runtime.cli.sim", which, "--port-dir", str(tmp_path / "ports")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    path = proc.stdout.readline().strip()
    assert path, proc.stderr.read()
    return proc, path


def _read(port: serial.Serial, n: int, timeout_s: float = 20.0) -> bytes:
    got = b""
    t_end = time.monotonic() + timeout_s
    while len(got) < n and time.monotonic() < t_end:
        got += port.read(n - len(got))
    return got


def test_robot_sim_create_answers_a_big_query_and_stops_with_exit_0(tmp_path):
    proc, path = _start_robot_sim(tmp_path)
    try:
        with serial.Serial(path, 57600, timeout=0.2) as port:
            port.write(oi.start() + BIG_QUERY)
            assert len(_read(port, 260)) == 260
            port.write(oi.sensors(7))
            assert len(_read(port, 1)) == 1  # the serving thread is alive
        assert proc.poll() is None
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err


def test_a_crashed_serving_thread_is_exit_1_and_one_line(tmp_path, monkeypatch, capsys):
    from runtime.cli import sim as sim_cli
    from runtime.sim import realtime

    def broken(robot, stop, speed=1.0, tick_s=None):
        robot.step(0.005)
        raise RuntimeError("injected device fault")

    monkeypatch.setattr(realtime, "run_realtime", broken)
    for which in ("create", "gyro"):
        rc = sim_cli.main([which, "--port-dir", str(tmp_path / "ports")])
        err = capsys.readouterr().err.strip().splitlines()
        assert rc == 1
        assert err[-1].startswith(f"robot-sim {which}: the serving thread failed")
        assert err[-1].endswith("RuntimeError: injected device fault")
        assert "Traceback" not in "\n".join(err)


def test_robot_sim_gyro_takes_any_bytes_and_keeps_sending_samples(tmp_path):
    """The Nano's sketch ignores its input; a flood of noise must change nothing."""
    from runtime.protocols.gyro_line import LineReader

    proc, path = _start_robot_sim(tmp_path, "gyro")
    try:
        with serial.Serial(path, 115200, timeout=0.2) as port:
            rng = np.random.default_rng(3)
            for _ in range(16):
                port.write(rng.bytes(4096))
            reader = LineReader()
            samples = [k for k, _ in reader.feed(_read(port, 4000)) if k == "sample"]
        assert len(samples) > 10  # after the 1.5 s boot, 100 lines a second
        assert proc.poll() is None
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
