"""Images that used to crash ``rctag detect`` or talk past our one line.

* a 33000 x 400 panorama (under the 40 MP bound) crashed in ``cv2.remap`` (sides < SHRT_MAX);
* the panorama is now one line for that file, and the other files are still read;
* an image tiled with hundreds of tags crashed the same way (remap's map of every candidate's
  samples): the detector now splits its maps, so every tag is found;
* a half JPEG was read as grey and gave ``no tags`` with exit 0 (libjpeg's "Premature end of
  JPEG file" on stderr); a half PNG or PGM, a float32 TIFF got OpenCV's log lines around ours.
  Each is now "truncated image" / "unsupported pixel format" in one line, exit 2 at the end.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

import codec
from codec.cli import main
from plumbing.errors import InputError


def _tiled(n: int) -> np.ndarray:
    tag = cv2.resize(codec.render(42, size_px=40), (50, 50), interpolation=cv2.INTER_NEAREST)
    tile = np.full((60, 60), 255, np.uint8)
    tile[5:55, 5:55] = tag
    return np.tile(tile, (n, n))


@pytest.fixture()
def good(tmp_path):
    path = tmp_path / "good.png"
    cv2.imwrite(str(path), _tiled(2))
    return path


def _detect(capfd, *paths):
    rc = main(["detect", *map(str, paths)])
    out, err = capfd.readouterr()
    return rc, out, err.splitlines()


def test_an_image_longer_than_opencv_can_remap_is_one_line(tmp_path, good, capfd):
    wide = tmp_path / "wide.png"
    cv2.imwrite(str(wide), np.full((400, 33000), 255, np.uint8))
    rc, out, err = _detect(capfd, wide, good)
    assert rc == 2
    assert err[0] == f"{wide}: image 33000x400 is too long (max 32766 px a side)"
    assert len(err) == 2 and "1 of 2" in err[1]
    assert out.count("good.png: rctag 42") == 4  # the other file is still read
    with pytest.raises(InputError, match="too long"):  # arrays are checked the same way
        codec.Detector().detect(np.zeros((400, 33000), np.uint8))


def test_an_image_with_hundreds_of_tag_candidates_is_read_whole(tmp_path, good, capfd):
    crowd = tmp_path / "crowd.png"
    cv2.imwrite(str(crowd), _tiled(20))  # 400 tags, 1200 x 1200 px: > 32767 cell samples
    rc, out, err = _detect(capfd, crowd, good)
    assert rc == 0 and err == []
    assert out.count("crowd.png: rctag 42") == 400
    assert "good.png: rctag 42" in out


def test_an_opencv_failure_inside_the_detector_is_that_images_one_line(monkeypatch):
    """The last guard (any OpenCV limit the checks before did not foresee): one InputError."""
    det = codec.Detector()

    def fail(gray):
        raise cv2.error("OpenCV(5.1.0) imgwarp.cpp:1454: error: (-215:Assertion failed) "
                        "dst.cols < SHRT_MAX in function 'remap'")  # fmt: skip

    monkeypatch.setattr(det._impl, "detect", fail)
    with pytest.raises(InputError, match="cannot be processed: too many tag candidates"):
        det.detect(np.zeros((64, 64), np.uint8), source="x.png")


def _half(data: bytes) -> bytes:
    return data[: len(data) // 2]


@pytest.mark.parametrize(
    ("name", "words"),
    [
        ("half.jpg", "truncated image"),
        ("half.png", "truncated image"),
        ("half.pgm", "truncated image"),
        ("float.tiff", "unsupported pixel format 'F'"),
    ],
)
def test_truncated_and_undecodable_files_are_one_line_each(tmp_path, good, capfd, name, words):
    img = (np.random.default_rng(0).random((120, 160)) * 255).astype(np.uint8)
    path = tmp_path / name
    if name == "float.tiff":
        cv2.imwrite(str(path), img.astype(np.float32))
    else:
        ok, buf = cv2.imencode(path.suffix, img)
        path.write_bytes(_half(buf.tobytes()))
    rc, out, err = _detect(capfd, path, good)
    assert rc == 2
    assert err[0].startswith(f"{path}: {words}"), err
    assert len(err) == 2, err  # ours, and the "1 of 2" summary: no library lines, no blank
    assert "good.png: rctag 42" in out and name not in out


def test_the_commands_silence_opencvs_logger(good, capfd):
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_WARNING)
    assert main(["detect", str(good)]) == 0
    assert cv2.utils.logging.getLogLevel() == cv2.utils.logging.LOG_LEVEL_SILENT


def test_an_image_that_is_a_symlink_loop_says_so(tmp_path, good, capfd):
    import os

    os.symlink(tmp_path / "b.png", tmp_path / "a.png")
    os.symlink(tmp_path / "a.png", tmp_path / "b.png")
    rc, out, err = _detect(capfd, tmp_path / "a.png", good)
    assert (
        rc == 2
        and err[0] == f"{tmp_path / 'a.png'}: is a symlink to nothing readable (dangling or a loop)"
    )


def test_a_jpeg_damaged_in_the_middle_is_one_line_not_libjpegs(tmp_path, good, capfd):
    img = (np.random.default_rng(0).random((200, 300)) * 255).astype(np.uint8)
    data = bytearray(cv2.imencode(".jpg", img)[1].tobytes())
    for i in range(800, 3000, 7):  # markers inside the scan: libjpeg warns and decodes on
        data[i] = 0xFF if data[i - 1] != 0xFF else 0
    path = tmp_path / "mid.jpg"
    path.write_bytes(bytes(data))
    rc, out, err = _detect(capfd, path, good)
    assert rc == 2
    assert err[0].startswith(f"{path}: damaged image (Corrupt JPEG data"), err
    assert len(err) == 2, err


def test_an_image_with_more_candidates_than_the_detector_reads_is_one_line(
    tmp_path, good, capfd, monkeypatch
):
    """A 6000 x 6000 image tiled with 10,000 tags ran for minutes; past MAX_CANDIDATES quads an
    image is refused in one line (shown here with a small cap on the 400-tag image)."""
    import codec.rctag_detector as rd

    monkeypatch.setattr(rd, "MAX_CANDIDATES", 100)
    crowd = tmp_path / "crowd.png"
    cv2.imwrite(str(crowd), _tiled(20))
    rc, out, err = _detect(capfd, crowd, good)
    assert rc == 2 and "400 tag candidates (at most 100)" in err[0]
    assert len(err) == 2 and "1 of 2" in err[1]
    assert "good.png: rctag 42" in out  # the other file is still read
