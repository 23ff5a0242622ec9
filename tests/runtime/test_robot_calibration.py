"""Per-camera calibration files in ``robot.yaml``: the rig's intrinsics come from them."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from codec.board_views import varied_poses
from codec.calibration_board import chessboard_object_points, make_board
from codec.calibration_file import load_camera_calibration, write_camera_calibration
from codec.camera_calibration import calibrate_views
from placement.validation import validate
from plumbing.errors import InputError
from runtime.camera_models import MLC3000, with_intrinsics
from runtime.recording.rig import camera_geometry
from runtime.robot_config import RobotConfig, load_robot_config

TRUE_K = np.array([[640.0, 0.0, 330.0], [0.0, 636.0, 245.0], [0.0, 0.0, 1.0]])
TRUE_DIST = np.array([-0.1, 0.04, 0.0005, -0.0005, 0.0])

ROBOT = """create: {{port: x}}
cameras:
  - {{device: 0, model: MLC3000, mount_yaw_deg: 0{cal0}}}
  - {{device: 1, model: LC310, mount_yaw_deg: 72}}
"""


def _calibration(tmp_path, name="cam0.yaml"):
    """A calibration file from calibrate_views on exactly projected board corners (no render:
    the codec tests cover detection)."""
    spec = make_board("chessboard", 9, 6, 0.025)
    obj = chessboard_object_points(spec)
    rng = np.random.default_rng(3)
    objects, images = [], []
    for r, t in varied_poses(10, spec, 0.45, rng):
        img, _ = cv2.projectPoints(obj.astype(float), r, t, TRUE_K, TRUE_DIST)
        images.append(img.reshape(-1, 2) + rng.normal(0, 0.05, (len(obj), 2)))
        objects.append(obj)
    cal = calibrate_views(objects, images, (640, 480), [f"v{i}" for i in range(10)], spec)
    return write_camera_calibration(tmp_path / name, cal)


def _robot(tmp_path, cal0=""):
    p = tmp_path / "robot.yaml"
    p.write_text(ROBOT.format(cal0=cal0))
    return p


def test_without_calibration_the_rig_keeps_the_nominal_pinhole(tmp_path):
    rig = load_robot_config(_robot(tmp_path)).rig()
    m = rig[0].model
    assert not m.calibrated and m == MLC3000
    assert math.isclose(m.fx, 320 / math.tan(math.radians(57.0) / 2))
    assert (m.cx, m.cy, m.dist) == (319.5, 239.5, (0.0,) * 5)


def test_a_calibration_file_sets_that_cameras_intrinsics(tmp_path, monkeypatch):
    _calibration(tmp_path)
    robot = _robot(tmp_path, ", calibration: cam0.yaml")
    monkeypatch.chdir(tmp_path.parent)  # relative to the robot file's folder, not the cwd
    cfg = load_robot_config(robot)
    rig = cfg.rig()
    m = rig[0].model
    assert m.calibrated
    np.testing.assert_allclose(m.K, TRUE_K, rtol=2e-3, atol=0.5)
    # k2 and k3 trade off; what must match is where the lens puts rays across the image (to
    # within the fit's own uncertainty: OpenCV's std dev of cx is ~0.5 px here, and the image
    # corners lie outside most board views)
    gx, gy = np.meshgrid(np.linspace(-0.48, 0.48, 9), np.linspace(-0.36, 0.36, 7))
    rays = np.stack([gx.ravel(), gy.ravel(), np.ones(gx.size)], axis=1)
    want, _ = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), TRUE_K, TRUE_DIST)
    got, _ = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), m.K, np.array(m.dist))
    assert np.abs(got - want).max() < 2.0
    assert np.median(np.abs(got - want)) < 0.7
    assert math.isclose(m.hfov, 2 * math.atan(320 / m.fx))
    assert math.isclose(m.hfov_deg, math.degrees(m.hfov))
    assert math.isclose(m.vfov, 2 * math.atan(240 / m.fy))
    assert not rig[1].model.calibrated  # the other camera stays nominal
    # the recorders' camera_info carries the calibrated K and distortion
    geo = camera_geometry(rig)[0]
    assert np.asarray(geo.K).tolist() == m.K.reshape(-1).tolist()
    assert geo.dist == m.dist


def test_a_recorded_config_replays_with_the_calibrated_intrinsics(tmp_path):
    """A recording stores the validated config; replays validate it without the file."""
    _calibration(tmp_path)
    cfg = load_robot_config(_robot(tmp_path, ", calibration: cam0.yaml"))
    (tmp_path / "cam0.yaml").unlink()
    again = validate(RobotConfig, cfg.model_dump(mode="json"), "recording")
    np.testing.assert_array_equal(again.rig()[0].model.K, cfg.rig()[0].model.K)
    assert again.rig()[0].model.dist == cfg.rig()[0].model.dist


def test_intrinsics_may_be_typed_in(tmp_path):
    intr = ", intrinsics: {fx: 600, fy: 601, cx: 318, cy: 242, dist: [-0.1, 0.01, 0, 0, 0]}"
    m = load_robot_config(_robot(tmp_path, intr)).rig()[0].model
    assert (m.fx, m.fy, m.cx, m.cy) == (600.0, 601.0, 318.0, 242.0) and m.dist[0] == -0.1


def test_with_intrinsics_keeps_the_camera_model_api():
    m = with_intrinsics(MLC3000, 1280, 720, 1000.0, 1002.0, 641.0, 355.0, (0.1, 0, 0, 0, 0))
    assert m.K.tolist() == [[1000.0, 0.0, 641.0], [0.0, 1002.0, 355.0], [0.0, 0.0, 1.0]]
    assert (m.width, m.height, m.name, m.profile) == (1280, 720, "MLC3000", "MLC3000")
    assert math.isclose(m.hfov, 2 * math.atan(640 / 1000.0))
    assert m.to_dict()["calibrated"] and m.to_dict()["fx"] == 1000.0
    assert not MLC3000.calibrated and MLC3000.hfov == math.radians(57.0)  # unchanged
    with pytest.raises(ValueError, match="5 coefficients"):
        with_intrinsics(MLC3000, 640, 480, 600, 600, 320, 240, (0.1,))


def _one_line_error(robot):
    with pytest.raises(InputError) as e:
        load_robot_config(robot)
    text = str(e.value)
    assert len(text.splitlines()) == 1
    return text


def test_missing_calibration_file_names_the_field(tmp_path):
    robot = _robot(tmp_path, ", calibration: nope/cam0.yaml")
    text = _one_line_error(robot)
    assert text.startswith(f"{robot}: cameras.0.calibration: {tmp_path / 'nope/cam0.yaml'}: ")
    assert "calibration file not found" in text


@pytest.mark.parametrize(
    "content, field, problem",
    [
        ("image_width: [\n", None, "malformed YAML"),
        ("just text\n", None, "expected a YAML mapping"),
        ("fx: .nan\n", "camera_matrix.fx", "finite"),
        ("fx: -5\n", "camera_matrix.fx", "> 0"),
        ("cx: .inf\n", "camera_matrix.cx", "finite"),
        ("cx: 900\n", "camera_matrix.cx", "outside"),
        ("k1: .nan\n", "distortion.k1", "finite"),
        ("k2: 1e30\n", "distortion.k2", "absurd"),
        ("image_width: 1280\n", "image_width", "configured for 640x480"),
    ],
)
def test_bad_calibration_file_is_one_line_naming_file_and_field(tmp_path, content, field, problem):
    cal = _calibration(tmp_path)
    text = cal.read_text()
    if ":" in content and not content.startswith(("image_width: [", "just")):
        key = content.split(":")[0]
        lines = text.splitlines()
        i = next(n for n, ln in enumerate(lines) if ln.strip().startswith(key + ":"))
        indent = lines[i][: len(lines[i]) - len(lines[i].lstrip())]
        lines[i] = indent + content.strip()
        text = "\n".join(lines) + "\n"
    else:
        text = content
    cal.write_text(text)
    robot = _robot(tmp_path, ", calibration: cam0.yaml")
    msg = _one_line_error(robot)
    assert msg.startswith(f"{cal}: {field}: " if field else f"{cal}: "), msg
    assert problem in msg and f"(named by {robot} cameras.0.calibration)" in msg


def test_the_loaded_calibration_matches_the_file(tmp_path):
    cal = load_camera_calibration(_calibration(tmp_path))
    m = load_robot_config(_robot(tmp_path, ", calibration: cam0.yaml")).rig()[0].model
    k = cal.camera_matrix
    assert (m.fx, m.fy, m.cx, m.cy) == (k.fx, k.fy, k.cx, k.cy)
    assert m.dist == cal.distortion.as_tuple()


@pytest.mark.parametrize(
    "extra, problem",
    [
        (", intrinsics: {fx: 0, fy: 600, cx: 320, cy: 240}", "cameras.0: intrinsics.fx: must be"),
        (", intrinsics: {fx: 600, fy: 600, cx: 320, cy: 999}", "cameras.0: intrinsics.cy: 999"),
        (", intrinsics: {fx: .nan, fy: 600, cx: 320, cy: 240}", "cameras.0.intrinsics.fx"),
        (", intrinsics: {fx: 600, fy: 600, cx: 320, cy: 240, dist: [1]}", "intrinsics.dist"),
        (", calibration: ''", "cameras.0.calibration"),
    ],
)
def test_bad_inline_intrinsics(tmp_path, extra, problem):
    robot = _robot(tmp_path, extra)
    text = _one_line_error(robot)
    assert text.startswith(f"{robot}: ") and problem in text, text


@pytest.mark.parametrize(
    "name, problem",
    [("a" * 300, "File name too long"), ("/dev/null", "not a regular file"), (".", "directory")],
)
def test_calibration_names_that_are_no_file(tmp_path, name, problem):
    robot = _robot(tmp_path, f", calibration: '{name}'")
    text = _one_line_error(robot)
    assert problem in text and f"(named by {robot} cameras.0.calibration)" in text, text
