"""Hostile input to ``robot-run`` (and the pipeline benchmark): every bad file or argument is one
line naming the file, the field and the problem, exit 2, before anything moves or is written.

"Before anything moves" is checked by replacing the session with one that fails the test if it
is ever started: each case must be refused in ``prepare``, before a port is opened.
"""

import io
import json

import pytest

from runtime.cli import run as run_cli
from runtime.cli.run import main, status_line
from runtime.messages import DriveCommand
from runtime.pipeline.short_site import write_short_site
from runtime.recording import read_recording

ROBOT_OK = "create: {port: sim}\ngyro: {enabled: false}\n"
CAM0 = "{device: 0, model: MLC3000, mount_yaw_deg: 0}"


@pytest.fixture(scope="module")
def short_placement(tmp_path_factory):
    return write_short_site(tmp_path_factory.mktemp("site"))


@pytest.fixture
def no_motion(monkeypatch):
    """Fail loudly if a case gets as far as starting the robot."""

    async def refuse(opts):  # pragma: no cover - only reached when a check is missing
        raise AssertionError("the run started: the bad input was not refused before motion")

    monkeypatch.setattr("runtime.pipeline.session.run_session", refuse)


def _write(tmp_path, name: str, text: str):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def _one_line_exit_2(capsys, argv, needles):
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse usage errors
        rc = exc.code
    captured = capsys.readouterr()
    err = captured.err
    assert rc == 2, (argv, err)
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err
    for needle in needles:
        assert needle in err, (needle, err)
    return err


ROBOT_CASES = {
    # name: (robot.yaml text, words the one line must hold)
    "deep": ("[" * 5000 + "\n", ["deep.yaml", "YAML"]),
    "bigint": ("watchdog_s: " + "9" * 5000 + "\n", ["bigint.yaml", "malformed YAML"]),
    "alias_bomb": (
        "a: &a [x, x, x, x, x, x, x, x, x, x]\n"
        + "".join(f"{k}: &{k} [{', '.join(['*' + p] * 10)}]\n" for p, k in zip("abcdef", "bcdefg")),
        ["alias_bomb.yaml", "expand"],
    ),
    "not_mapping": ("- 1\n- 2\n", ["not_mapping.yaml", "mapping"]),
    "nan_yaw": (
        ROBOT_OK + "cameras: [{device: 0, model: MLC3000, mount_yaw_deg: .nan}]\n",
        ["nan_yaw.yaml", "cameras.0.mount_yaw_deg", "finite"],
    ),
    "inf_watchdog": (
        ROBOT_OK + f"cameras: [{CAM0}]\nwatchdog_s: .inf\n",
        ["inf_watchdog.yaml", "watchdog_s", "finite"],
    ),
    "wrong_type": (
        "create: {port: [1, 2]}\n" + f"cameras: [{CAM0}]\n",
        ["wrong_type.yaml", "create.port"],
    ),
    "unknown_model": (
        ROBOT_OK + "cameras: [{device: 0, model: C920, mount_yaw_deg: 0}]\n",
        ["unknown_model.yaml", "cameras.0.model", "unknown camera model 'C920'"],
    ),
    "duplicate_camera": (
        ROBOT_OK + f"cameras: [{CAM0}, {{device: 0, model: LC310, mount_yaw_deg: 72}}]\n",
        ["duplicate_camera.yaml", "cameras.1.device", "cameras.0.device"],
    ),
    "negative_index": (
        ROBOT_OK + "cameras: [{device: -1, model: MLC3000, mount_yaw_deg: 0}]\n",
        ["negative_index.yaml", "cameras.0.device", "0..1023"],
    ),
    "unknown_key": (
        ROBOT_OK + f"cameras: [{CAM0}]\nwheels: 3\n",
        ["unknown_key.yaml", "wheels"],
    ),
    "no_cameras": (ROBOT_OK + "cameras: []\n", ["no_cameras.yaml", "cameras"]),
    "bad_detector_param": (
        ROBOT_OK + f"cameras: [{CAM0}]\ndetector: {{params: {{bogus: 1}}}}\n",
        ["bad_detector_param.yaml", "detector.params", "bogus"],
    ),
    "not_utf8": (None, ["not_utf8.yaml", "UTF-8"]),
}


@pytest.mark.parametrize("case", sorted(ROBOT_CASES))
def test_a_bad_robot_file_is_one_line_exit_2_and_nothing_written(
    case, short_placement, tmp_path, capsys, no_motion
):
    text, needles = ROBOT_CASES[case]
    path = tmp_path / f"{case}.yaml"
    if text is None:
        path.write_bytes(b"create: {port: \xff\xfe}\n")
    else:
        path.write_text(text)
    out = tmp_path / "out"
    argv = ["--placement", str(short_placement), "--robot", str(path), "--sim"]
    _one_line_exit_2(capsys, [*argv, "--out", str(out), "--quiet"], needles)
    assert not out.exists()


def test_robot_file_that_is_missing_a_directory_or_a_device(
    short_placement, tmp_path, capsys, no_motion
):
    out = tmp_path / "out"
    for path, needle in (
        (tmp_path / "missing.yaml", "not found"),
        (tmp_path, "is a directory"),
        ("/dev/zero", "not a regular file"),
    ):
        argv = ["--placement", str(short_placement), "--robot", str(path), "--out", str(out)]
        _one_line_exit_2(capsys, argv, [str(path), needle])
    assert not out.exists()


def test_hardware_run_with_a_missing_or_wrong_serial_port_is_refused(
    short_placement, tmp_path, capsys, no_motion
):
    out = tmp_path / "out"
    cams = f"cameras: [{CAM0}]\n"
    missing = _write(
        tmp_path, "r1.yaml", "create: {port: /dev/no-such-tty}\ngyro: {enabled: false}\n" + cams
    )
    regular = _write(
        tmp_path, "r2.yaml", f"create: {{port: {missing}}}\ngyro: {{enabled: false}}\n"
    )
    with open(regular, "a") as fh:
        fh.write(cams)
    gyro = _write(
        tmp_path, "r3.yaml", "create: {port: /dev/null}\ngyro: {port: /dev/no-gyro}\n" + cams
    )
    base = ["--placement", str(short_placement), "--out", str(out)]
    _one_line_exit_2(capsys, [*base, "--robot", missing], ["create.port", "no such serial device"])
    _one_line_exit_2(capsys, [*base, "--robot", regular], ["create.port", "not a serial"])
    _one_line_exit_2(capsys, [*base, "--robot", gyro], ["gyro.port", "/dev/no-gyro"])
    assert not out.exists()


def test_bad_arguments_are_one_line_exit_2(short_placement, tmp_path, capsys, no_motion):
    afile = _write(tmp_path, "afile", "x")
    out = tmp_path / "out"
    base = ["--placement", str(short_placement), "--quiet"]
    hw_robot = _write(tmp_path, "r.yaml", ROBOT_OK + f"cameras: [{CAM0}]\n")
    cases = [
        (["--bogus"], ["robot-run: error:", "--bogus"]),
        (["--seed", "x"], ["--seed"]),
        (["--seed", "-1"], ["--seed", "0..2147483647"]),  # numpy refused it mid-run before
        (["--seed", "9" * 5000], ["--seed"]),
        (["--unplug-camera", "x"], ["--unplug-camera", "I:T[:T2]"]),
        (["--unplug-camera", "9:1"], ["--unplug-camera", "no camera 9"]),
        (["--unplug-camera", "1:nan"], ["--unplug-camera", "finite"]),
        (["--unplug-camera", "1:inf"], ["--unplug-camera", "finite"]),
        (["--unplug-camera", "1:-1"], ["--unplug-camera", "finite and >= 0"]),
        (["--unplug-camera", "1:5:3"], ["--unplug-camera", "re-plug"]),
        (["--unplug-camera", "1:2:3:4"], ["--unplug-camera", "I:T[:T2]"]),
        (["--sim-config", str(tmp_path)], ["sim config", "directory"]),
        (["--sim-config", "/dev/zero"], ["/dev/zero", "not a regular file"]),
        (["--sim-config", str(tmp_path / "nope.yaml")], ["nope.yaml", "not found"]),
        (["--sim-config", _write(tmp_path, "s.yaml", "[" * 5000)], ["s.yaml", "YAML"]),
        (["--sim-config", _write(tmp_path, "t.yaml", "wheel: 3\n")], ["t.yaml", "wheel"]),
        (["--filter", "/dev/zero"], ["/dev/zero"]),
        (["--filter", "oracle", "--robot", hw_robot], ["simulation only"]),
        (["--waypoints", "1"], ["--waypoints"]),
        (["--max-sim-s", "nan"], ["--max-sim-s"]),
        (["--status-every", "0"], ["--status-every", "positive"]),
        (["--rerun", "connect", "a", "b"], ["--rerun"]),
        (["--name", "a\nb"], ["--name", "\\n"]),
        (["--name", "../x"], ["--name"]),
        (["--out", afile], ["afile", "--out", "not a directory"]),
        (["--out", afile + "/sub"], ["--out", "cannot create"]),
        (["--summary-json", str(tmp_path / "no" / "dir" / "s.json")], ["--summary-json", "exist"]),
        (["--summary-json", str(tmp_path)], ["--summary-json", "directory"]),
    ]
    for extra, needles in cases:
        argv = [*base, *extra] if "--out" in extra else [*base, "--out", str(out), *extra]
        _one_line_exit_2(capsys, argv, needles)
    assert not out.exists()
    assert not (tmp_path / "no").exists()


def test_the_unwritable_folder_check_itself(tmp_path, monkeypatch):
    """An unwritable --out / --summary-json folder, with the permission test faked (these
    tests may run as root, who can write anywhere)."""
    monkeypatch.setattr(run_cli.os, "access", lambda p, mode: False)
    with pytest.raises(run_cli.InputError, match="not writable"):
        run_cli._check_out_dir(tmp_path, "--out")
    with pytest.raises(run_cli.InputError, match="cannot create"):
        run_cli._check_out_dir(tmp_path / "a" / "b", "--out")
    with pytest.raises(run_cli.InputError, match="not writable"):
        run_cli._check_output_file(tmp_path / "s.json", "--summary-json")


def test_bench_arguments_are_one_line_errors(capsys):
    from runtime.bench import main as bench_main

    for argv in (["--waypoints", "0"], ["--waypoints", "1"], ["--fps", "nan"], ["--repeat", "x"]):
        with pytest.raises(SystemExit) as exc:
            bench_main(argv)
        err = capsys.readouterr().err
        assert exc.value.code == 2 and len(err.strip().splitlines()) == 1, (argv, err)


def test_status_line_is_plain_and_rate_limited_when_not_a_terminal():
    stream = io.StringIO()
    now = {"t": 0.0}
    # StringIO.isatty() is False
    status, line = status_line(5.0, stream=stream, tty=None, clock=lambda: now["t"])
    assert line.tty is False

    def tick(waypoint, t):
        now["t"] = t
        status(dict(waypoint=waypoint, waypoints=4, legs=1, bumps=0, observations=2,
                    action="Drive", sim_s=10 * t, wall_s=t))  # fmt: skip

    for k in range(100):  # 0.1 s apart: 9.9 s of wall time on waypoint 0
        tick(0, k * 0.1)
    tick(1, 10.05)  # a new waypoint is always shown
    tick(1, 10.1)
    line.close()
    text = stream.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    assert len(lines) == 3  # t=0, t=5 and the new waypoint (not one per 0.1 s tick)
    assert lines[-1].startswith("waypoint 1/3")


def test_status_line_rewrites_in_place_on_a_terminal():
    stream = io.StringIO()
    status, line = status_line(stream=stream, tty=True)
    s = dict(waypoint=0, waypoints=3, legs=0, bumps=0, observations=0, action="Turn",
             sim_s=1.0, wall_s=0.5)  # fmt: skip
    status(s)
    status(s)
    line.close()
    text = stream.getvalue()
    assert text.count("\r") == 2 and text.endswith("\n") and text.count("\n") == 1


def test_a_run_that_fails_half_way_stops_the_motors_and_leaves_a_readable_mcap(
    short_placement, tmp_path, capsys, monkeypatch
):
    from runtime.navigation.executor import Executor

    real = Executor.snapshot
    calls = {"n": 0}

    async def failing_snapshot(self, index):
        calls["n"] += 1
        if calls["n"] == 3:  # after the robot has driven and observed
            raise RuntimeError("injected fault")
        return await real(self, index)

    monkeypatch.setattr(Executor, "snapshot", failing_snapshot)
    out = tmp_path / "runs"
    summary = tmp_path / "s.json"
    argv = ["--placement", str(short_placement), "--out", str(out), "--name", "half"]
    rc = main([*argv, "--rerun", "off", "--quiet", "--summary-json", str(summary)])
    err = capsys.readouterr().err
    assert rc == 1
    assert err.strip().splitlines()[-1] == "robot-run: RuntimeError: injected fault"
    assert not summary.exists()  # no summary of a run that did not finish
    rec = read_recording(out / "half")  # the run's bag folder
    assert not rec.truncated  # closed properly on the way out
    assert rec.topic_counts.get("/odom", 0) > 10
    assert rec.topic_counts.get("/camera_0/image_raw/compressed", 0) >= 2
    drives = rec.of_type(DriveCommand)
    assert any(d.velocity_mm_s != 0 for d in drives)  # it did move ...
    assert drives[-1].velocity_mm_s == 0  # ... and the last command is a stop
    assert not list(out.glob("*.tmp"))
    json.dumps(rec.topic_counts)  # plain data


def _sim_one_line_exit_2(capsys, argv, needles):
    from runtime.cli.sim import main as sim_main

    try:
        rc = sim_main(argv)
    except SystemExit as exc:
        rc = exc.code
    err = capsys.readouterr().err
    assert rc == 2, (argv, err)
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    for needle in needles:
        assert needle in err, (needle, err)


def test_robot_sim_render_bad_inputs(short_placement, tmp_path, capsys):
    adir = tmp_path / "adir"
    adir.mkdir()
    png = str(tmp_path / "f.png")
    base = ["render", "--placement", str(short_placement)]
    cases = [
        (["--pose", "1e308", "0", "0", "-o", png], ["pose", "not in free space"]),
        (["--pose", "nan", "0", "0", "-o", png], ["pose.0", "finite"]),
        (["--pose", "0.5", "0.9", "0", "--seed", "-1", "-o", png], ["seed", "0..2147483647"]),
        (["--pose", "0.5", "0.9", "0", "--camera", "7", "-o", png], ["camera", "0..4"]),
        (["--pose", "0.5", "0.9", "0", "-o", str(adir)], ["adir", "is a directory"]),
        (["--pose", "0.5", "0.9", "0", "-o", str(tmp_path / "no" / "f.png")], ["does not exist"]),
        (["--pose", "0.5", "0.9", "0", "-o", str(tmp_path / "f.txt")], ["unsupported image"]),
        (["--pose", "0.5", "0.9", "0"], ["--output"]),
    ]
    for extra, needles in cases:
        _sim_one_line_exit_2(capsys, [*base, *extra], needles)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["adir"]  # nothing written


def test_robot_sim_calibrate_checks_its_outputs_before_the_work(tmp_path, capsys, monkeypatch):
    def refuse(*a, **k):  # pragma: no cover - only reached when a check is missing
        raise AssertionError("calibration started before its outputs were checked")

    monkeypatch.setattr("runtime.sim.calibrate.calibrate", refuse)
    adir = tmp_path / "adir"
    adir.mkdir()
    base = ["calibrate", "--quick"]
    cases = [
        (["--seed", "-1"], ["seed"]),
        (["--table", str(tmp_path / "no" / "t.npz")], ["table", "does not exist"]),
        (["--table", str(adir)], ["table", "is a directory"]),
        (["--no-save", "--plot", str(tmp_path / "no" / "p.png")], ["plot", "does not exist"]),
        (["--no-save", "--plot", str(tmp_path / "p.jpg")], ["plot", ".png"]),
        (["--p", "nan"], ["p"]),
        (["--frames", "0"], ["frames"]),
        (["--tag-height", "inf"], ["tag-height"]),
    ]
    for extra, needles in cases:
        _sim_one_line_exit_2(capsys, [*base, *extra], needles)
