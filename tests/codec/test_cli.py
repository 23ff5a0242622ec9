import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

import codec
import codec.synth
from codec.cli import main
from codec.labels import load_labels, make_labelled_set

ROOT = Path(__file__).resolve().parents[2]


def test_render_then_detect_json(tmp_path, capsys):
    out = tmp_path / "t.png"
    assert main(["render", "42", "-o", str(out), "--size", "200"]) == 0
    img = cv2.imread(str(out), cv2.IMREAD_GRAYSCALE)
    assert img.shape == (280, 280)
    # put it in a frame so it has surroundings, then detect through the CLI
    frame = np.full((480, 640), 140, np.uint8)
    frame[100:380, 200:480] = img
    f2 = tmp_path / "frame.png"
    cv2.imwrite(str(f2), frame)
    capsys.readouterr()
    assert main(["detect", str(f2), "--json"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1
    obj = json.loads(lines[0])
    assert obj["image"] == str(f2)
    (d,) = obj["detections"]
    assert d["tag_id"] == 42
    assert np.allclose(
        d["corners"], [[239.5, 139.5], [439.5, 139.5], [439.5, 339.5], [239.5, 339.5]], atol=1
    )


@pytest.mark.parametrize(
    "tag_id, match", [("0", "bad code"), ("4096", "outside"), ("-3", "outside")]
)
def test_render_bad_id_exit_2_and_no_file(tmp_path, capsys, tag_id, match):
    out = tmp_path / "bad.png"
    assert main(["render", tag_id, "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0]
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_detect_bad_files_continue_and_exit_nonzero(tmp_path, capsys):
    good = tmp_path / "good.png"
    img, _ = codec.synth.scene(np.random.default_rng(0), "rctag", 42, 1.0, 0.0)
    cv2.imwrite(str(good), img)
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"not an image at all")
    missing = tmp_path / "missing.png"
    capsys.readouterr()
    rc = main(["detect", str(missing), str(junk), str(good), "--json"])
    cap = capsys.readouterr()
    assert rc == 2
    outs = [json.loads(x) for x in cap.out.strip().splitlines()]
    assert [o["image"] for o in outs] == [str(good)]
    assert [d["tag_id"] for d in outs[0]["detections"]] == [42]
    err = cap.err.strip().splitlines()
    assert any(str(missing) in e and "no such" in e for e in err)
    assert any(str(junk) in e and "not a readable image" in e for e in err)
    assert "Traceback" not in cap.err


def test_detect_text_output_and_apriltag(tmp_path, capsys):
    img, _ = codec.synth.scene(np.random.default_rng(1), "apriltag36h11", 5, 1.0, 10.0)
    p = tmp_path / "a.png"
    cv2.imwrite(str(p), img)
    capsys.readouterr()
    assert main(["detect", str(p), "--family", "apriltag36h11"]) == 0
    assert "apriltag36h11 5 corners" in capsys.readouterr().out
    assert main(["detect", str(p)]) == 0
    assert "no tags" in capsys.readouterr().out


def test_codes_json(capsys):
    assert main(["codes", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["valid"] == 3876 and out["bad"] == 220
    assert out["min_distance_histogram"] == {"0": 8, "4": 212, "6": 3876}
    assert 0 in out["bad_ids"]
    assert main(["codes"]) == 0
    assert "3876 valid, 220 bad" in capsys.readouterr().out


def test_sheet_pdf_and_png(tmp_path, capsys):
    pdf = tmp_path / "s.pdf"
    assert main(["sheet", "42", "123", "-o", str(pdf)]) == 0
    data = pdf.read_bytes()
    assert data.startswith(b"%PDF") and data.count(b"/Type /Page") >= 2
    png = tmp_path / "s.png"
    assert main(["sheet", "42", "123", "-o", str(png)]) == 0
    pages = sorted(tmp_path.glob("s_*.png"))
    assert [p.name for p in pages] == ["s_0042.png", "s_0123.png"]
    page = cv2.imread(str(pages[0]), cv2.IMREAD_GRAYSCALE)
    assert page.shape == (3300, 2550)  # letter at 300 dpi
    # the printed tag is found again, ~15.5 cm = 1831 px wide
    small = cv2.resize(page, None, fx=0.25, fy=0.25, interpolation=cv2.INTER_AREA)
    (d,) = codec.Detector().detect(small)
    assert d.tag_id == 42 and abs(np.linalg.norm(d.corners[1] - d.corners[0]) * 4 - 1831) < 12
    assert main(["sheet", "42", "0", "-o", str(tmp_path / "x.pdf")]) == 2  # bad code: no file
    assert not (tmp_path / "x.pdf").exists()


def test_synth_tune_visibility(tmp_path, capsys):
    folder = tmp_path / "set"
    make_labelled_set(
        folder, [0.8, 2.0, 6.0], [0, 30, 70], per_cell=2, seed=1, harsh=0.5, n_empty=2
    )
    assert len(load_labels(folder)) == 20
    plot = tmp_path / "vis.png"
    assert main(["visibility", str(folder), "--rate", "0.5", "--plot", str(plot), "--json"]) == 0
    est = json.loads(capsys.readouterr().out)
    assert plot.exists()
    assert est["r_m"] == 0.8 and est["R_m"] in (2.0, 6.0)
    assert est["alpha_deg"] in (30.0, 70.0)
    assert est["by_distance"]["0.8"] == 1.0


def test_tune_small(tmp_path, capsys, monkeypatch):
    folder = tmp_path / "set"
    make_labelled_set(folder, [1.0, 2.5], [0, 40], per_cell=1, seed=2, harsh=0.5)
    import codec.tune as tune

    monkeypatch.setattr(tune, "SIGMAS", (0.0, 0.5))
    monkeypatch.setattr(tune, "T_WS", (0.3, 0.9))
    monkeypatch.setattr(tune, "T_CS", (0.0, 7.0))
    plot = tmp_path / "tune.png"
    monkeypatch.setattr(
        tune.tune, "__defaults__", ("image", (0.0, 0.5), (0.3, 0.9), (0.0, 7.0), True)
    )
    assert main(["tune", str(folder), "--plot", str(plot), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert set(res["best"]) == {"sigma", "t_w", "t_c"}
    assert [p["value"] for p in res["curves"]["sigma"]] == [0.0, 0.5]
    assert all(0 <= p["rate"] <= 1 for c in res["curves"].values() for p in c)
    assert plot.read_bytes().startswith(b"\x89PNG")


def test_labels_errors(tmp_path, capsys):
    folder = tmp_path / "bad"
    folder.mkdir()
    assert main(["tune", str(folder)]) == 2
    assert "labels.csv" in capsys.readouterr().err
    (folder / "labels.csv").write_text("filename,tag_id,distance_m,angle_deg\na.png,x,1,0\n")
    assert main(["visibility", str(folder)]) == 2
    err = capsys.readouterr().err.strip()
    assert "line 2: tag_id" in err and "labels.csv" in err
    (folder / "labels.csv").write_text("filename,tag_id,distance_m,angle_deg\nmissing.png,5,1,0\n")
    assert main(["visibility", str(folder)]) == 2
    assert "missing.png" in capsys.readouterr().err


def test_bench_quick_json(capsys):
    assert main(["bench", "--quick", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for fam in ("rctag", "apriltag36h11"):
        assert out[fam]["median_ms"] > 0
        assert set(out[fam]["recall_by_width"]) == {"24", "96"}
    assert out["rctag"]["false_positives"] == 0
    assert "speed_ratio_rctag_over_aruco" in out
    cf = out["modes"]["coarse-first"]
    assert set(cf["recall_by_width"]) == set(cf["default_recall_by_width"]) == {"24", "96"}
    assert cf["false_positives"] == 0 and cf["recall_by_width"]["96"] >= 0.5 > 0 < cf["median_ms"]
    assert set(out["corners"]["by_width"]) == {"24", "96"}
    assert out["corners"]["summary"]["rctag"]["corner_rms_px"] > 0
    stages = out["sets"]["stages"]["ms_per_frame"]
    assert {"blur", "canny x1", "contours x1", "quad fit", "edge refine"} <= set(stages)
    assert out["sets"]["stages"]["total_ms"] == pytest.approx(sum(stages.values()), abs=0.01)
    for fam in ("rctag", "apriltag36h11"):
        threads = out["threads"][fam]
        assert threads["1_threads_fps"] > 0 and threads["2_threads_fps"] > 0


def test_demo_in_process(tmp_path, capsys):
    out = tmp_path / "demo.png"
    assert main(["demo", "-o", str(out), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["detected"] and res["max_corner_error_px"] < 1.5
    assert cv2.imread(str(out)).shape == (480, 640, 3)
    assert main(["demo", "--id", "0"]) == 2


def test_usage_error_exit_2(capsys):
    with pytest.raises(SystemExit) as e:
        main(["render", "abc"])
    assert e.value.code == 2


def test_subprocess_smoke():
    r = subprocess.run(
        [sys.executable, "-m", "codec.cli", "demo"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert "OK: max corner error" in r.stdout
    r = subprocess.run(
        [sys.executable, "-m", "codec.cli", "--help"], cwd=ROOT, capture_output=True, text=True
    )
    assert r.returncode == 0 and "rctag demo" in r.stdout


def test_detect_huge_image_file_is_refused_before_decoding(tmp_path, capsys):
    from PIL import Image

    big = tmp_path / "big.png"
    Image.new("L", (8000, 6000)).save(big)  # 48 MP, compresses to a few kB
    assert main(["detect", str(big)]) == 2
    err = capsys.readouterr().err
    assert str(big) in err and "too large" in err


def test_detect_with_pose(tmp_path, capsys):
    img, _ = codec.synth.scene(np.random.default_rng(3), "rctag", 42, 1.0, 0.0)
    p = tmp_path / "p.png"
    cv2.imwrite(str(p), img)
    capsys.readouterr()
    assert (
        main(["detect", str(p), "--json", "--camera", "470,470,320,240", "--tag-size", "0.155"])
        == 0
    )
    (d,) = json.loads(capsys.readouterr().out)["detections"]
    assert abs(d["tvec"][2] - 1.0) < 0.05
    assert main(["detect", str(p), "--camera", "470,470"]) == 2


def test_bench_skips_the_coarse_first_row_when_the_params_have_no_coarse_scale():
    from codec import bench

    out = bench.run(
        reps=1, n_empty=1, progress=False, params={"scales": (1.0,)}, widths=(96,), angles=(0,),
        repeat=1, corners=False, sets=False,
    )  # fmt: skip
    assert "coarse_first" in out["modes"]["coarse-first"]["skipped"]
    assert "skipped" in bench.format_report(out)
