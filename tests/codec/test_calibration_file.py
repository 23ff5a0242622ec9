"""The camera calibration file loader: untrusted YAML, one line naming the file and the field."""

from __future__ import annotations

import math

import pytest

from codec.calibration_file import (
    CameraCalibration,
    load_camera_calibration,
    write_camera_calibration,
)
from plumbing.errors import InputError

GOOD = """image_width: 640
image_height: 480
camera_matrix: {fx: 611.0, fy: 606.0, cx: 321.7, cy: 238.2}
distortion: {k1: -0.077, k2: 0.057, p1: 0.001, p2: -0.001, k3: -0.08}
"""


def _write(tmp_path, text, name="cam.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_a_hand_typed_file_loads(tmp_path):
    cal = load_camera_calibration(_write(tmp_path, GOOD), 640, 480)
    assert cal.camera_matrix.fx == 611.0 and cal.distortion.as_tuple()[0] == -0.077
    assert math.isclose(cal.hfov_deg, math.degrees(2 * math.atan(320 / 611.0)))


def test_write_then_load_round_trips(tmp_path):
    cal = load_camera_calibration(_write(tmp_path, GOOD))
    out = write_camera_calibration(tmp_path / "sub" / "again.yaml", cal)
    assert load_camera_calibration(out) == cal
    assert out.read_text().startswith("# written by rctag calibrate-camera")


def test_writing_an_absurd_calibration_leaves_no_file(tmp_path):
    cal = load_camera_calibration(_write(tmp_path, GOOD))
    bad = cal.model_copy(update={"camera_matrix": cal.camera_matrix.model_copy(update={"fx": -1})})
    with pytest.raises(InputError, match="camera_matrix.fx"):
        write_camera_calibration(tmp_path / "bad.yaml", bad)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cam.yaml"]


@pytest.mark.parametrize(
    "old, new, field, problem",
    [
        ("fx: 611.0", "fx: .nan", "camera_matrix.fx", "finite"),
        ("fx: 611.0", "fx: -.inf", "camera_matrix.fx", "finite"),
        ("fx: 611.0", "fx: 0", "camera_matrix.fx", "> 0"),
        ("fx: 611.0", "fx: -611", "camera_matrix.fx", "> 0"),
        ("fx: 611.0", "fx: 1e9", "camera_matrix.fx", "not a pinhole"),
        ("fy: 606.0", "fy: 2", "camera_matrix.fy", "not a pinhole"),
        ("fy: 606.0", "fy: 1500", "camera_matrix.fy", "square pixels"),
        ("cx: 321.7", "cx: 700", "camera_matrix.cx", "outside the 640-px-wide image"),
        ("cx: 321.7", "cx: -3", "camera_matrix.cx", "outside"),
        ("cy: 238.2", "cy: 481", "camera_matrix.cy", "outside the 480-px-high image"),
        ("cy: 238.2", "cy: hello", "camera_matrix.cy", "number"),
        ("k1: -0.077", "k1: 1e6", "distortion.k1", "absurd"),
        ("k1: -0.077", "k1: .nan", "distortion.k1", "finite"),
        ("p2: -0.001", "p2: 3", "distortion.p2", "absurd"),
        ("k3: -0.08", "k3: -0.08, k4: 1", "distortion.k4", "unknown field"),
        ("image_width: 640", "image_width: 0", "image_width", "greater than or equal to 8"),
        ("image_width: 640", "image_width: 640.5", "image_width", "integer"),
        ("image_width: 640", "image_width: true", "image_width", "integer"),
        (
            "image_height: 480",
            "image_height: 99999999",
            "image_height",
            "less than or equal to 16384",
        ),
        ("image_height: 480\n", "", "image_height", "Field required"),
        (
            "distortion: {k1: -0.077, k2: 0.057, p1: 0.001, p2: -0.001, k3: -0.08}",
            "",
            "distortion",
            "Field required",
        ),
        ("camera_matrix: {", "camera_matrix: [", "", "malformed YAML"),
        ("image_width: 640", "image_width: 640\nlens: fisheye", "lens", "unknown field"),
    ],
)
def test_bad_values_are_one_line_naming_file_and_field(tmp_path, old, new, field, problem):
    assert old in GOOD
    p = _write(tmp_path, GOOD.replace(old, new))
    with pytest.raises(InputError) as e:
        load_camera_calibration(p)
    text = str(e.value)
    assert len(text.splitlines()) == 1
    assert text.startswith(f"{p}: {field}" if field else f"{p}: "), text
    assert problem in text, text


def test_resolution_mismatch_names_the_field(tmp_path):
    p = _write(tmp_path, GOOD)
    with pytest.raises(InputError) as e:
        load_camera_calibration(p, 1280, 720)
    assert str(e.value).startswith(f"{p}: image_width: calibrated at 640x480")
    with pytest.raises(InputError, match=r"image_height: calibrated at 640x480.*640x400"):
        load_camera_calibration(p, 640, 400)


@pytest.mark.parametrize(
    "content, problem",
    [
        (None, "calibration file not found"),
        ("", "expected a YAML mapping"),
        ("- 1\n- 2\n", "expected a YAML mapping"),
        (
            "a: &a [1]\n"
            + "".join(
                f"b{i}: &b{i} [*{'a' if i == 0 else f'b{i - 1}'}, "
                f"*{'a' if i == 0 else f'b{i - 1}'}]\n"
                for i in range(30)
            ),
            "expand",
        ),
        (b"\xff\xfe", "not UTF-8"),
        ("x" * 1_000_001, "larger than"),
    ],
)
def test_missing_and_hostile_files(tmp_path, content, problem):
    p = tmp_path / "cam.yaml"
    if isinstance(content, bytes):
        p.write_bytes(content)
    elif content is not None:
        p.write_text(content)
    with pytest.raises(InputError) as e:
        load_camera_calibration(p)
    assert str(e.value).startswith(str(p)) and problem in str(e.value)


def test_a_directory_is_not_a_calibration(tmp_path):
    with pytest.raises(InputError, match="directory"):
        load_camera_calibration(tmp_path)


def test_the_schema_refuses_long_lists():
    with pytest.raises(ValueError):
        CameraCalibration.model_validate(
            {
                "image_width": 640,
                "image_height": 480,
                "camera_matrix": {"fx": 600, "fy": 600, "cx": 320, "cy": 240},
                "distortion": {},
                "per_view": [{"image": "a", "points": 1, "rms_px": 0.1}] * 2001,
            }
        )
