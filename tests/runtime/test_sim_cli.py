"""robot-sim create / gyro as real processes, driven by an independent raw-pyserial client."""

import signal
import struct
import subprocess
import sys
import time

import serial

from runtime.cli import sim as sim_cli

ROBOT_SIM = [sys.executable, "-m", "runtime.cli.sim"]


def start(*args):
    p = subprocess.Popen(
        [*ROBOT_SIM, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    path = p.stdout.readline().strip()
    return p, path


def stop(p):
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=15)
    return p.returncode, err


def read_exact(ser, n, timeout=3.0):
    out = b""
    deadline = time.monotonic() + timeout
    while len(out) < n and time.monotonic() < deadline:
        out += ser.read(n - len(out))
    return out


def test_robot_sim_create_serves_any_create1_client():
    p, path = start("create", "--seed", "1")
    try:
        assert path.startswith("/") and "create" in path
        s = serial.Serial(path, 57600, timeout=0.2)
        # Start, Safe, drive straight with the "other" special radius 32767
        s.write(bytes([128, 131, 137, 0x00, 0xC8, 0x7F, 0xFF]))
        time.sleep(0.6)
        s.reset_input_buffer()
        s.write(bytes([142, 6]))
        g6 = read_exact(s, 52)
        assert len(g6) == 52
        distance = struct.unpack_from(">h", g6, 12)[0]
        assert 0 < distance < 300 and g6[40] == 2  # moving (however loaded the CPU); Safe
        s.write(bytes([148, 1, 35]))  # stream the OI mode: [19][2][35][mode][checksum]
        data = read_exact(s, 5 * 20, timeout=3.0)
        frame = bytes([19, 2, 35, 2, (-(19 + 2 + 35 + 2)) & 0xFF])  # header in the checksum
        assert data == frame * 20
        s.write(bytes([148, 0, 137, 0, 0, 0, 0]))
        s.close()
    finally:
        rc, err = stop(p)
    assert rc == 0, err
    assert "stopped at sim time" in err


def test_robot_sim_gyro_banner_after_open():
    p, path = start("gyro")
    try:
        s = serial.Serial(path, 115200, timeout=0.2)
        t0 = time.monotonic()
        first = b""
        # A generous cap: the check below is a lower bound (the boot delay); on a loaded
        # machine the real-time sim may lag, which must not fail the test.
        while not first.endswith(b"\n") and time.monotonic() - t0 < 30:
            first += s.read(1)
        waited = time.monotonic() - t0
        assert first.startswith(b"# ITG3200 gyro v1")
        assert waited > 1.2  # the Nano's boot delay after the open
        s.readline()
        line = s.readline()
        assert line.startswith(b"$GZ,0,")
        s.close()
    finally:
        rc, err = stop(p)
    assert rc == 0, err


def test_missing_subcommand_module_fails_only_at_dispatch(monkeypatch, capsys):
    monkeypatch.setattr(
        sim_cli, "SUBCOMMANDS", ["runtime.cli.sim_create", "runtime.cli.sim_nosuchthing"]
    )
    assert sim_cli.build_parser() is not None
    assert sim_cli.main(["nosuchthing", "--x"]) == 2
    err = capsys.readouterr().err
    assert "robot-sim nosuchthing: not available" in err and "sim_nosuchthing" in err


def test_bad_placement_is_one_line_exit_2():
    r = subprocess.run(
        [*ROBOT_SIM, "create", "--placement", "/nonexistent/p.yaml"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1 and "not found" in r.stderr
