"""Hostile input to the simulated devices and their commands.

* the sim config YAML: NaN/inf, wrong types, bombs -> one-line InputError naming the field;
* ``robot-sim create|gyro|drift`` and ``python -m runtime.localization.bench``: bad arguments ->
  exit 2 with ONE line on stderr, nothing on stdout, no file written;
* bytes from a client: the Create emulator never hangs (a script that plays itself used to spin
  forever inside one tick) and never crashes; the protocol parsers take any bytes.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from plumbing.errors import InputError
from runtime.cli import sim as sim_cli
from runtime.protocols import create_oi as oi
from runtime.protocols.gyro_line import LineReader, banner_lines, parse_banner
from runtime.sim.config import SimConfig, load_sim_config
from runtime.sim.default_world import corridor_site
from runtime.sim.robot import SimRobot

SETTINGS = settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
    derandomize=True,
    database=None,  # reproducible: the same examples every run, no saved failures replayed
)


def _config_error(tmp_path: Path, text: str) -> str:
    p = tmp_path / "sim.yaml"
    p.write_text(text)
    with pytest.raises(InputError) as info:
        load_sim_config(p)
    msg = str(info.value)
    assert msg.startswith(f"{p}: ") and "\n" not in msg
    return msg


@pytest.mark.parametrize(
    "text, words",
    [
        ("tick_s: .nan\n", ["tick_s", "finite"]),
        ("gyro: {temp_tau_s: .inf}\n", ["gyro.temp_tau_s", "finite"]),
        ("faults: {create: {disconnect_at_s: .nan}}\n", ["faults.create.disconnect_at_s"]),
        ("gyro: {rate_hz: 100.5}\n", ["gyro.rate_hz"]),
        ("sim: 3\n", ["sim", "mapping"]),
        ("events: [{t: 1, wheel_drop: [up]}]\n", ["events.0.wheel_drop.0"]),
        ("create: {battery_initial_mah: 6000, battery_capacity_mah: 10}\n", ["create", "battery"]),
        ("create: {voltage_full_mv: 100, voltage_empty_mv: 6000}\n", ["create", "voltage"]),
        (
            "a0: &a [1,1,1,1,1,1,1,1,1,1]\n"
            + "".join(
                f"a{i}: &a{i} [" + ",".join(["*a" if i == 1 else f"*a{i - 1}"] * 10) + "]\n"
                for i in range(1, 7)
            )
            + "events: *a6\n",
            ["expand to more than"],
        ),
        ("a: " + "[" * 200 + "]" * 200 + "\n", ["nests deeper"]),
        ("nosuch: 1\n", ["nosuch", "unknown field"]),
    ],
)
def test_bad_sim_configs(tmp_path, text, words):
    msg = _config_error(tmp_path, text)
    for w in words:
        assert w in msg, msg


_leaf = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**20), max_value=10**20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
)


@SETTINGS
@given(
    section=st.sampled_from(["wheels", "bumper", "create", "gyro", "faults", "events", "tick_s"]),
    key=st.sampled_from(
        ["radius_scale_sigma", "rate_hz", "noise_dps", "center_deg", "create", "t", "x"]
    ),
    value=st.one_of(
        _leaf, st.lists(_leaf, max_size=3), st.dictionaries(st.text(max_size=3), _leaf)
    ),
)
def test_fuzzed_sim_config_is_valid_or_one_line_error(tmp_path, section, key, value):
    p = tmp_path / "fuzz.yaml"
    p.write_text(yaml.safe_dump({section: {key: value}}))
    try:
        cfg = load_sim_config(p)
    except InputError as err:
        assert "\n" not in str(err) and str(err).startswith(str(p))
        return
    assert isinstance(cfg, SimConfig)
    assert np.isfinite([cfg.tick_s, cfg.gyro.noise_dps, cfg.wheels.radius_scale_sigma]).all()


# --- commands ------------------------------------------------------------------------------


def _run(*argv: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, *argv], capture_output=True, text=True, timeout=120, cwd=cwd
    )


def test_bad_arguments_are_one_line_exit_2(tmp_path):
    # One process per command family (start-up dominates); the rest run in-process below.
    for argv in (
        ["-m", "runtime.cli.sim", "drift", "--seeds", "nan"],
        ["-m", "runtime.localization.bench", "--n", "0"],
        ["-m", "runtime.localization.bench", "--reps", "x"],
    ):
        r = _run(*argv, cwd=tmp_path)
        assert r.returncode == 2, (argv, r.stderr)
        assert r.stdout == "" and len(r.stderr.strip().splitlines()) == 1, (argv, r.stderr)
        assert "--help" in r.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "argv",
    [
        ["create", "--seed", "x"],
        ["gyro", "--speed", "fast"],
        ["drift", "--seeds", "1.5"],
        ["create", "extra"],
        ["bogus"],
    ],
)
def test_argparse_errors_in_process(argv, capsys):
    with pytest.raises(SystemExit) as info:
        sim_cli.main(argv)
    assert info.value.code == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.strip().splitlines()) == 1 and "error:" in err


@pytest.mark.parametrize(
    "argv, words",
    [
        (["create", "--speed", "nan"], ["--speed"]),
        (["gyro", "--speed", "inf"], ["--speed"]),
        (["drift", "--seeds", "0"], ["--seeds"]),
        (["create", "--placement", "a\nb"], ["placement not found"]),
        (["create", "--config", "{d}"], ["is a directory"]),
        (["gyro", "--config", "{d}/none.yaml"], ["not found"]),
        (["drift", "--site", "{d}"], ["is a directory"]),
        (["create", "--port-dir", "{d}/file"], ["--port-dir", "not a folder"]),
        (["gyro", "--port-dir", "{d}/taken"], ["--port-dir", "not a device link"]),
    ],
)
def test_bad_inputs_are_one_line_exit_2(tmp_path, argv, words, capsys):
    (tmp_path / "file").write_text("x")
    (tmp_path / "taken").mkdir()
    (tmp_path / "taken" / "gyro").write_text("my notes")
    argv = [a.replace("{d}", str(tmp_path)) for a in argv]
    assert sim_cli.main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.strip().splitlines()) == 1, err
    for w in words:
        assert w in err, err
    assert (tmp_path / "taken" / "gyro").read_text() == "my notes"  # a user's file survives


def test_help_has_examples():
    for cmd in ("create", "gyro", "drift"):
        with pytest.raises(SystemExit):
            sim_cli.main([cmd, "--help"])
    parser = sim_cli.build_parser()
    subs = parser._subparsers._group_actions[0].choices  # argparse has no public API for this
    for cmd in ("create", "gyro", "drift"):
        assert "example" in (subs[cmd].epilog or ""), cmd


# --- device input --------------------------------------------------------------------------


@pytest.fixture(scope="module")
def robot():
    r = SimRobot(corridor_site(), seed=0)
    yield r
    r.close()


@pytest.mark.timeout(60)  # before the fix the first tick never returned
def test_self_playing_script_does_not_freeze_the_simulator(robot):
    emu = robot.create
    emu.inbuf.clear()
    # Script = [Drive 100, Play Script, Drive 200]: the manual's loop idiom, plus a tail that
    # each play leaves behind, so the loop both spins and grows the input.
    body = oi.drive(100, 0x8000) + oi.play_script() + oi.drive(200, 0x8000)
    emu.feed(oi.start() + oi.safe() + oi.script(body) + oi.play_script())
    for k in range(300):
        emu.tick(k * 0.005, 0.005)  # returned at all: before the fix the first tick never did
    assert len(emu.inbuf) <= 1 << 16
    assert emu.req_velocity == 100  # the looping script ran (and keeps running across ticks)
    emu.inbuf[:] = oi.start()  # let the module's robot go on with a clean input
    emu.tick(0.2, 0.005)


@SETTINGS
@given(data=st.binary(min_size=1, max_size=600))
def test_create_emulator_takes_any_bytes(robot, data):
    emu = robot.create
    emu.inbuf.clear()
    emu._wait = None  # an earlier example may have left a Wait
    emu.feed(oi.start() + oi.full() + data)
    for k in range(3):
        out = emu.tick(1.0 + k * 0.005, 0.005)
        assert isinstance(out, bytes | bytearray)


@SETTINGS
@given(data=st.binary(max_size=2000), cut=st.integers(min_value=0, max_value=2000))
def test_stream_parser_takes_any_bytes(data, cut):
    enc = oi.FrameEncoder((7, 19, 20), oi.CHECKSUM_INCLUDES_HEADER)
    good = enc.frame({7: 1, 19: -5, 20: 3})
    parser = oi.StreamParser(expected_ids=(7, 19, 20))
    stream = data[:cut] + good + data[cut:]
    frames = []
    for i in range(0, len(stream), 37):
        frames += list(parser.feed(stream[i : i + 37]))
    assert len(parser.buf) <= 258
    # Resynchronisation: whatever garbage surrounds it, the good frame is found.
    assert any(f.get(7) == 1 and f.get(19) == -5 and f.get(20) == 3 for f in frames)


@SETTINGS
@given(data=st.binary(max_size=3000))
def test_gyro_line_reader_takes_any_bytes(data):
    reader = LineReader()
    for kind, _ in reader.feed(data):
        assert kind in ("sample", "banner", "info", "error")
    assert len(reader.buf) <= 4096


@pytest.mark.parametrize("rate", ["nan", "inf", "-100", "0"])
def test_banner_with_nonsense_rate_is_ignored(rate):
    good = parse_banner(banner_lines(100)[0])
    assert good is not None and good.rate_hz == 100.0
    text = banner_lines(100)[0].decode().replace("rate_hz=100", f"rate_hz={rate}")
    assert parse_banner(text) is None
    nan_lsb = re.sub(r"lsb_per_dps=\S+", "lsb_per_dps=nan", banner_lines(100)[0].decode())
    assert "lsb_per_dps=nan" in nan_lsb and parse_banner(nan_lsb) is None
