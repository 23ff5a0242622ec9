"""Hostile input to ``rctag``: one line naming the source/field/problem, exit 2, no output file.

Device targets are FIFOs made in tmp_path: the suite may run as root, where renaming over
/dev/null would replace the real device.
"""

from __future__ import annotations

import os
import struct
import zlib

import cv2
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from codec.cli import main
from plumbing.cli_parser import OneLineParser
from plumbing.errors import InputError, one_line


@pytest.mark.parametrize(
    "source, problem, field",
    [
        ("a\nb.png", "bad", None),
        ("x.yaml", "line1\nline2\r\x1b[2J", "markers.0"),
        ("x.yaml", "p", "key\nwith\x00nul"),
        ("\u2028sep", "\x85next line", "f\u2029"),
    ],
)
def test_input_error_is_always_one_printable_line(source, problem, field):
    text = str(InputError(source, problem, field))
    assert len(text.splitlines()) == 1 and text.isprintable()
    assert one_line(source) in text and one_line(problem) in text


def test_one_line_parser_escapes_the_quoted_argument(capsys):
    p = OneLineParser(prog="t")
    p.add_argument("n", type=int)
    with pytest.raises(SystemExit) as stop:
        p.parse_args(["1\n2"])
    err = capsys.readouterr().err
    assert stop.value.code == 2 and err.count("\n") == 1 and "'1\\n2'" in err


def _png_header(w: int, h: int) -> bytes:
    def chunk(t: bytes, d: bytes) -> bytes:
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d))

    ihdr = struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", ihdr)
        + chunk(b"IDAT", zlib.compress(b"\0" * 64))
        + chunk(b"IEND", b"")
    )


def _run(capsys, *argv) -> str:
    rc = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


@pytest.fixture
def files(tmp_path):
    good = np.full((64, 64), 255, np.uint8)
    cv2.imwrite(str(tmp_path / "ok.png"), good)
    (tmp_path / "trunc.png").write_bytes((tmp_path / "ok.png").read_bytes()[:40])
    (tmp_path / "huge.png").write_bytes(_png_header(100_000, 100_000))
    (tmp_path / "big.png").write_bytes(_png_header(8000, 8000))  # 64 MP, under PIL's bomb
    (tmp_path / "text.png").write_text("not an image")
    os.mkfifo(tmp_path / "fifo.png")
    (tmp_path / "dir.png").mkdir()
    return tmp_path


@pytest.mark.parametrize(
    "name, words",
    [
        ("huge.png", "claims more than"),
        ("big.png", "8000x8000 is too large"),
        ("trunc.png", "not a readable image"),
        ("text.png", "not a readable image"),
        ("fifo.png", "not a regular file"),
        ("dir.png", "is a directory"),
        ("missing.png", "no such image file"),
    ],
)
def test_detect_bad_image_files(files, capsys, name, words):
    err = _run(capsys, "detect", files / name)
    assert err.startswith(str(files / name)) and words in err


@pytest.mark.parametrize(
    "argv, words",
    [
        (["detect", "{d}/ok.png", "--camera", "nan,1,2,3", "--tag-size", "0.1"], "camera"),
        (["detect", "{d}/ok.png", "--camera=-1,1,2,3", "--tag-size", "0.1"], "fx, fy"),
        (["detect", "{d}/ok.png", "--camera", "1,1,2,3", "--tag-size", "-1"], "tag-size"),
        (["detect", "{d}/ok.png", "--camera", "1,1,2,3", "--tag-size", "nan"], "tag-size"),
        (["render", "42", "--size", "-5", "-o", "{d}/o.png"], "size"),
        (["render", "42", "--quiet-zone", "nan", "-o", "{d}/o.png"], "quiet"),
        (["render", "42", "-o", "{d}/dir.png"], "is a directory"),
        (["render", "42", "-o", "{d}/fifo.png"], "not a regular file"),
        (["render", "42", "-o", "{d}/o.bogus"], "no image encoder"),
        (["sheet", "42", "-o", "{d}/o.pdf", "--width-cm", "nan"], "width"),
        (["synth", "{d}/ok.png", "--distances", "1", "--angles", "0"], "not a folder"),
        (["synth", "{d}/s", "--harsh", "nan", "--distances", "1", "--angles", "0"], "harsh"),
        (["synth", "{d}/s", "--seed", "-1", "--distances", "1", "--angles", "0"], "--seed"),
        (["bench", "--reps", "0"], "--reps"),
        (["bench", "--quick", "--harsh", "nan"], "harsh"),
        (["demo", "--distance", "nan"], "distance"),
        (["demo", "--angle", "1e9"], "angle"),
        (["demo", "-o", "{d}/fifo.png"], "not a regular file"),
        (["tune", "{d}", "--plot", "{d}/dir.png"], "is a directory"),
        (["visibility", "{d}", "--plot", "{d}/fifo.png"], "not a regular file"),
        (["visibility", "{d}", "--rate", "nan"], "rate"),
        (["render", "1\n2"], "not an integer"),
        (["--bogus"], "error"),
    ],
)
def test_bad_arguments_are_one_line_and_write_nothing(files, capsys, argv, words):
    before = sorted(p.name for p in files.iterdir())
    argv = [a.format(d=files) for a in argv]
    if argv[0] in ("--bogus",) or "not an integer" in words:
        with pytest.raises(SystemExit) as stop:
            main(argv)
        err = capsys.readouterr().err
        assert stop.value.code == 2 and len(err.splitlines()) == 1
    else:
        err = _run(capsys, *argv)
    assert words in err
    assert sorted(p.name for p in files.iterdir()) == before  # no output, no temp file
    assert (files / "fifo.png").exists() and not (files / "fifo.png").is_file()


def _png_bytes() -> bytes:
    from codec.render import render

    ok, buf = cv2.imencode(".png", render(42, 40, quiet_zone=1.0))
    assert ok
    return buf.tobytes()


_SEED = _png_bytes()


@settings(
    max_examples=40,
    deadline=None,
    database=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    flips=st.lists(st.tuples(st.integers(0, len(_SEED) - 1), st.integers(0, 255)), max_size=6),
    cut=st.integers(0, len(_SEED)),
)
def test_fuzzed_image_bytes_decode_or_fail_in_one_line(tmp_path, capsys, flips, cut):
    """Byte flips and truncations of a real tag PNG: detect prints tags or one error line."""
    data = bytearray(_SEED)
    for i, v in flips:
        data[i] = v
    path = tmp_path / "f.png"
    path.write_bytes(bytes(data[:cut]))
    rc = main(["detect", str(path), "--json"])
    out, err = capsys.readouterr()
    assert rc in (0, 2)
    if rc == 2:
        assert len(err.splitlines()) == 1 and err.startswith(str(path)), err
    else:
        assert out.count("\n") == 1 and err == ""


@pytest.mark.parametrize(
    "cmd", ["render", "sheet", "detect", "codes", "synth", "tune", "visibility", "bench", "demo"]
)
def test_every_subcommand_help_has_an_example(capsys, cmd):
    with pytest.raises(SystemExit) as stop:
        main([cmd, "--help"])
    assert stop.value.code == 0 and f"rctag {cmd}" in capsys.readouterr().out.split("example")[-1]


@pytest.mark.parametrize(
    "data, words",
    [
        (b"filename,tag_id,distance_m,angle_deg\nimg\xff.png,1,1,0\n", "not UTF-8"),
        (b"filename,tag_id,distance_m,angle_deg\nimg\x00.png,1,1,0\n", "bad file name"),
        (b'filename,tag_id,distance_m,angle_deg\n"' + b"a" * 200_000 + b'",1,1,0\n', "field"),
        (b"filename,tag_id,distance_m,angle_deg\n../x.png,1,1,0\n", "bad file name"),
        (b"filename,tag_id,distance_m,angle_deg\na.png,1,inf,0\n", "finite"),
    ],
)
def test_hostile_labels_csv_is_one_line(tmp_path, capsys, data, words):
    (tmp_path / "labels.csv").write_bytes(data)
    err = _run(capsys, "tune", tmp_path, "--plot", tmp_path / "t.png")
    assert err.startswith(str(tmp_path / "labels.csv")) and words in err, err
    assert not (tmp_path / "t.png").exists()


@pytest.mark.parametrize(
    "params, field",
    [
        ({"t_c": float("nan")}, "t_c"),
        ({"sigma": float("inf")}, "sigma"),
        ({"sigma": True}, "sigma"),
        ({"subpix": 1}, "subpix"),
        ({"max_corrected": -1}, "max_corrected"),
        ({"threshold": 3}, "threshold"),
        ({"scales": (2.0,)}, "params"),
        ({"scales": (float("nan"),)}, "scales"),
    ],
)
def test_bad_detector_parameters_are_named(params, field):
    from codec.detection import Detector

    with pytest.raises(InputError) as info:
        Detector("rctag", **params)
    assert info.value.field == field


def test_good_detector_parameter_overrides_still_work():
    from codec.detection import Detector

    det = Detector("rctag", t_c=7, scales=[1.0, 0.5], cell_samples=5, subpix=False)
    assert det.params.t_c == 7 and det.params.scales == (1.0, 0.5) and not det.params.subpix


def test_detect_text_output_is_one_line_per_tag_whatever_the_file_name(tmp_path, capsys):
    path = tmp_path / "a\nb.png"
    path.write_bytes(_SEED)
    assert main(["detect", str(path)]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and "a\\nb.png: rctag 42" in out


def test_a_labelled_folder_too_large_for_memory_is_refused(tmp_path, monkeypatch):
    from codec import labels

    cv2.imwrite(str(tmp_path / "a.png"), np.full((64, 64), 200, np.uint8))
    rows = "".join(f"a.png,{i},1,0\n" for i in range(5))
    (tmp_path / "labels.csv").write_text("filename,tag_id,distance_m,angle_deg\n" + rows)
    monkeypatch.setattr(labels, "MAX_TOTAL_PIXELS", 4 * 64 * 64)
    with pytest.raises(InputError, match="more than 16384 pixels"):
        labels.load_labelled_images(tmp_path)
    monkeypatch.setattr(labels, "MAX_TOTAL_PIXELS", 5 * 64 * 64)
    assert len(labels.load_labelled_images(tmp_path)[1]) == 5
