"""``rctag calibrate-camera`` on rendered board photos with known intrinsics, and its refusals.

The photos come from :class:`codec.board_views.ViewRenderer`: a chessboard or ChArUco board
seen through a known K and a small known distortion, at 12 seeded hand-held poses, anti-aliased,
blurred (σ 0.7 px) and noisy (σ 2 grey levels).  Recovered fx, fy must be within 1 % and cx, cy
within 3 px of the truth (measured: fx +0.16 % / −0.13 %, cx, cy within 0.7 px, RMS 0.06 px).
"""

from __future__ import annotations

import json
import shutil

import cv2
import numpy as np
import pytest

from codec.board_views import ViewRenderer, varied_poses
from codec.calibration_board import make_board
from codec.calibration_file import load_camera_calibration
from codec.cli import main

TRUE_K = np.array([[610.0, 0.0, 322.3], [0.0, 605.0, 237.8], [0.0, 0.0, 1.0]])
TRUE_DIST = np.array([-0.08, 0.05, 0.001, -0.0008, 0.0])
SIZE = (640, 480)
CHESS = ["--cols", "9", "--rows", "6", "--square-m", "0.025"]
CHARUCO = ["--board", "charuco", "--cols", "7", "--rows", "5", "--square-m", "0.035"]


@pytest.fixture(scope="module")
def renderer():
    return ViewRenderer(TRUE_K, TRUE_DIST, SIZE)


def _render_set(folder, renderer, spec, n=12, seed=1):
    folder.mkdir()
    rng = np.random.default_rng(seed)
    paths = []
    for i, (r, t) in enumerate(varied_poses(n, spec, 0.45, rng)):
        img = renderer.render(spec, r, t, blur_sigma=0.7, noise_sigma=2.0, rng=rng)
        p = folder / f"view{i:02d}.png"
        cv2.imwrite(str(p), img)
        paths.append(str(p))
    return paths


@pytest.fixture(scope="module")
def chess_photos(tmp_path_factory, renderer):
    spec = make_board("chessboard", 9, 6, 0.025)
    return _render_set(tmp_path_factory.mktemp("chess") / "v", renderer, spec)


@pytest.fixture(scope="module")
def charuco_photos(tmp_path_factory, renderer):
    spec = make_board("charuco", 7, 5, 0.035)
    return _render_set(tmp_path_factory.mktemp("charuco") / "v", renderer, spec, seed=2)


def _assert_recovers_truth(cal):
    k = cal.camera_matrix
    assert (cal.image_width, cal.image_height) == SIZE
    assert abs(k.fx / TRUE_K[0, 0] - 1) < 0.01 and abs(k.fy / TRUE_K[1, 1] - 1) < 0.01
    assert abs(k.cx - TRUE_K[0, 2]) < 3.0 and abs(k.cy - TRUE_K[1, 2]) < 3.0
    assert cal.rms_reprojection_px < 0.5
    # the distortion is recovered where it matters: the radial factor at the image corner
    r2 = ((0 - k.cx) / k.fx) ** 2 + ((0 - k.cy) / k.fy) ** 2
    d = cal.distortion
    got = 1 + d.k1 * r2 + d.k2 * r2**2 + d.k3 * r2**3
    want = 1 + TRUE_DIST[0] * r2 + TRUE_DIST[1] * r2**2
    assert abs(got - want) < 0.005


def test_chessboard_recovers_known_intrinsics(tmp_path, chess_photos, capsys):
    out = tmp_path / "cam.yaml"
    assert main(["calibrate-camera", *chess_photos, "-o", str(out), *CHESS]) == 0
    io = capsys.readouterr()
    assert io.err.count(" corners\n") == len(chess_photos)  # progress: one line per photo
    assert "wrote" in io.out and "RMS" in io.out
    cal = load_camera_calibration(out, 640, 480)
    _assert_recovers_truth(cal)
    assert cal.views_used == 12 and len(cal.per_view) == 12
    assert all(v.points == 54 and v.rms_px < 0.5 for v in cal.per_view)
    assert cal.board.type == "chessboard" and (cal.board.cols, cal.board.rows) == (9, 6)


def test_charuco_recovers_known_intrinsics_json(tmp_path, charuco_photos, capsys):
    out = tmp_path / "cam.yaml"
    assert main(["calibrate-camera", *charuco_photos, "-o", str(out), *CHARUCO, "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["output"] == str(out) and res["board"]["dictionary"] == "DICT_5X5_100"
    cal = load_camera_calibration(out)
    _assert_recovers_truth(cal)
    assert res["camera_matrix"] == cal.camera_matrix.model_dump()
    assert abs(res["hfov_deg"] - cal.hfov_deg) < 1e-9


def test_unreadable_photos_are_reported_and_skipped(tmp_path, chess_photos, capsys):
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"not a png")
    missing = tmp_path / "missing.png"
    out = tmp_path / "cam.yaml"
    photos = [str(junk), *chess_photos[:6], str(missing)]
    assert main(["calibrate-camera", *photos, "-o", str(out), *CHESS]) == 0
    err = capsys.readouterr().err
    assert f"{junk}: skipped: not a readable image" in err
    assert f"{missing}: skipped: no such image file" in err
    cal = load_camera_calibration(out)
    assert cal.views_used == 6 and [s.image for s in cal.skipped] == [str(junk), str(missing)]


def _refused(capsys, args, out, *needles):
    rc = main(["calibrate-camera", *args, "-o", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2, err
    assert not out.exists() and not list(out.parent.glob(f".{out.name}*"))  # no half file
    last = err[-1]
    for n in needles:
        assert n in last, last
    return last


def test_no_photos(tmp_path, capsys):
    _refused(capsys, CHESS, tmp_path / "cam.yaml", "photos", "no photos given")


def test_only_unreadable_photos(tmp_path, capsys):
    junk = tmp_path / "a.png"
    junk.write_text("text")
    last = _refused(capsys, [str(junk), *CHESS], tmp_path / "cam.yaml", "could be read")
    assert last.startswith("<photos>: photos:")


def test_too_few_usable_views(tmp_path, chess_photos, capsys):
    junk = tmp_path / "a.png"
    junk.write_text("text")
    args = [*chess_photos[:2], str(junk), *CHESS]
    _refused(capsys, args, tmp_path / "cam.yaml", "views", "2 usable view(s)", "at least 3")


def test_board_not_found_with_the_wrong_grid(tmp_path, chess_photos, capsys):
    args = [*chess_photos[:4], "--cols", "11", "--rows", "8"]  # a sub-grid would be found
    last = _refused(capsys, args, tmp_path / "cam.yaml", "0 usable view(s)")
    assert "4 photo(s) skipped" in last


def test_mixed_image_sizes(tmp_path, chess_photos, capsys):
    big = tmp_path / "big.png"
    cv2.imwrite(str(big), cv2.resize(cv2.imread(chess_photos[0]), (800, 600)))
    last = _refused(capsys, [*chess_photos[:3], str(big), *CHESS], tmp_path / "cam.yaml")
    assert last.startswith(f"{big}: image size: photo is 800x600 but ") and "640x480" in last


def test_copies_of_one_photo_are_not_views(tmp_path, chess_photos, capsys):
    copies = []
    for i in range(5):
        copies.append(tmp_path / f"copy{i}.png")
        shutil.copy(chess_photos[3], copies[-1])
    last = _refused(capsys, [*map(str, copies), *CHESS], tmp_path / "cam.yaml", "1 usable")
    assert "4 photo(s) skipped" in last


def test_square_on_views_are_a_degenerate_calibration(tmp_path, renderer, capsys):
    """Views that differ only by distance and shift cannot tell fx from distance."""
    spec = make_board("chessboard", 9, 6, 0.025)
    photos = []
    for i, (d, sx) in enumerate([(0.4, 0.0), (0.45, 0.02), (0.5, -0.03), (0.55, 0.01)]):
        p = tmp_path / f"f{i}.png"
        t = np.array([-0.1 + sx, -0.0625, d])
        cv2.imwrite(str(p), renderer.render(spec, np.zeros(3), t, blur_sigma=0.7, noise_sigma=2))
        photos.append(str(p))
    last = _refused(capsys, [*photos, *CHESS], tmp_path / "cam.yaml", "degenerate calibration")
    assert last.startswith("<photos>: views:") and "same angle in every view" in last


@pytest.mark.parametrize(
    "args, field",
    [
        (["--cols", "1", "--rows", "6"], "cols"),
        (["--cols", "9", "--rows", "600"], "rows"),
        (["--cols", "9", "--rows", "6", "--square-m", "0"], "square-m"),
        (["--cols", "9", "--rows", "6", "--marker-m", "0.01"], "marker-m"),
        ([*CHARUCO, "--marker-m", "0.035"], "marker-m"),
        ([*CHARUCO, "--dictionary", "DICT_9X9_1"], "dictionary"),
        (["--board", "charuco", "--cols", "20", "--rows", "20", "--dictionary", "4X4_50"], "dict"),
    ],
)
def test_bad_board_options(tmp_path, chess_photos, capsys, args, field):
    last = _refused(capsys, [chess_photos[0], *args], tmp_path / "cam.yaml")
    assert last.startswith(f"<arg>: {field}") or f": {field}" in last, last


@pytest.mark.parametrize("value", ["nan", "inf", "x"])
def test_non_finite_square_is_a_usage_error(tmp_path, chess_photos, capsys, value):
    args = [chess_photos[0], "-o", str(tmp_path / "c.yaml"), *CHESS[:4], "--square-m", value]
    with pytest.raises(SystemExit) as stop:
        main(["calibrate-camera", *args])
    err = capsys.readouterr().err
    assert stop.value.code == 2 and err.count("\n") == 1 and "--square-m" in err


def test_output_is_a_directory(tmp_path, chess_photos, capsys):
    rc = main(["calibrate-camera", *chess_photos[:3], "-o", str(tmp_path), *CHESS])
    err = capsys.readouterr().err
    assert rc == 2 and "is a directory" in err and " corners" not in err  # refused before work


def test_help_has_an_example(capsys):
    with pytest.raises(SystemExit):
        main(["calibrate-camera", "--help"])
    assert "rctag calibrate-camera cam0/*.png -o cam0.yaml" in capsys.readouterr().out


def test_photos_larger_than_the_search_size_are_refined_at_full_size(tmp_path, capsys):
    """1280x960 photos: the board is searched at 1024 px and refined on the full photo."""
    k = TRUE_K * np.array([[2.0], [2.0], [1.0]])
    renderer = ViewRenderer(k, TRUE_DIST, (1280, 960), supersample=1)
    spec = make_board("chessboard", 9, 6, 0.025)
    photos = _render_set(tmp_path / "big", renderer, spec, n=6, seed=1)
    out = tmp_path / "cam.yaml"
    assert main(["calibrate-camera", *photos, "-o", str(out), *CHESS]) == 0
    cal = load_camera_calibration(out, 1280, 960)
    assert abs(cal.camera_matrix.fx / k[0, 0] - 1) < 0.01
    assert abs(cal.camera_matrix.cx - k[0, 2]) < 4.0 and cal.rms_reprojection_px < 0.5


def test_photos_without_a_board_are_skipped(tmp_path, chess_photos, capsys):
    noise = tmp_path / "noise.png"
    cv2.imwrite(str(noise), np.random.default_rng(0).integers(0, 256, (480, 640), np.uint8))
    out = tmp_path / "cam.yaml"
    assert main(["calibrate-camera", str(noise), *chess_photos[:5], "-o", str(out), *CHESS]) == 0
    assert f"{noise}: board not found" in capsys.readouterr().err
    assert load_camera_calibration(out).skipped[0].reason == "board not found"


def test_an_output_folder_that_is_a_file_is_refused_before_work(tmp_path, chess_photos, capsys):
    out = tmp_path / "file.txt" / "cam.yaml"
    (tmp_path / "file.txt").write_text("x")
    rc = main(["calibrate-camera", *chess_photos[:3], "-o", str(out), *CHESS])
    err = capsys.readouterr().err
    assert rc == 2 and f"{out}: output: {tmp_path / 'file.txt'} is not a folder" in err
    assert " corners" not in err
