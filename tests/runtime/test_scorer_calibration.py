"""``python -m runtime.compare.scorer_calibration``: a calibration set of placements that are
not the experiment's, run on seeds it did not use, to pick a scorer's model."""

import json

import numpy as np
import pytest

from runtime.compare import scorer_calibration as sc


@pytest.fixture(scope="module")
def calibration_set():
    return sc.calibration_placements(sc.DEFAULT_REPORT)


def test_the_set_moves_the_declared_markers_of_each_base_and_adds_random_ones(calibration_set):
    from placement.placement_file import load_placement

    per_site = len(sc.BASES) * len(sc.SWAPS) * sc.COPIES + sc.RANDOM
    sites = {s for s, _, _ in calibration_set}
    assert sites == {"ecs", "aces"} and len(calibration_set) == 2 * per_site
    for site_name, label, pl in calibration_set:
        if label.startswith("random"):
            continue
        base_label = label.split("~")[0]
        base = load_placement(sc.DEFAULT_REPORT / "placements" / site_name / f"{base_label}.yaml")
        assert len(pl.markers) == len(base.markers)
        m = pl.provenance["moved"]
        # exactly m of the base's poses are gone (the rest kept, in place)
        old = {(round(x, 3), round(y, 3)) for x, y, _ in base.poses()}
        new = {(round(x, 3), round(y, 3)) for x, y, _ in pl.poses()}
        assert len(old - new) == m and len(new) == len(base.markers)
        assert len({mk.id for mk in pl.markers}) == len(pl.markers)


def test_no_calibration_placement_is_one_of_the_experiment(calibration_set):
    from placement.placement_file import load_placement

    report = {
        tuple(sorted((round(x, 3), round(y, 3)) for x, y, _ in load_placement(p).poses()))
        for p in (sc.DEFAULT_REPORT / "placements").glob("*/*.yaml")
    }
    mine = [tuple(sorted((round(x, 3), round(y, 3)) for x, y, _ in pl.poses()))
            for _, _, pl in calibration_set]  # fmt: skip
    assert not report & set(mine) and len(set(mine)) == len(mine)


def test_the_set_is_the_same_for_the_same_seed_and_not_for_another(calibration_set):
    again = sc.calibration_placements(sc.DEFAULT_REPORT)
    other = sc.calibration_placements(sc.DEFAULT_REPORT, seed=sc.GENERATION_SEED + 1)
    same = [np.array_equal(a[2].poses(), b[2].poses()) for a, b in zip(calibration_set, again)]
    diff = [np.array_equal(a[2].poses(), b[2].poses()) for a, b in zip(calibration_set, other)]
    assert all(same) and not all(diff)


def test_every_candidate_model_scores_a_better_placement_lower(calibration_set):
    """On ECS the base placements beat random ones by every ekf statistic's model."""
    from placement.placement_file import load_placement

    uniform = load_placement(sc.DEFAULT_REPORT / "placements" / "ecs" / "uniform.yaml")
    random0 = next(pl for s, lab, pl in calibration_set if s == "ecs" and lab == "random.0")
    good, bad = sc.candidate_scores(uniform), sc.candidate_scores(random0)
    assert set(good) == {lab for lab, _, _ in sc.CANDIDATES}
    for lab in good:
        if lab.startswith("ekf"):
            assert good[lab] < bad[lab], lab


def test_a_missing_base_is_one_line_and_exit_2(tmp_path, capsys):
    (tmp_path / "placements" / "ecs").mkdir(parents=True)
    assert sc.main(["--report", str(tmp_path), "--seeds", "3000-3001"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "uniform.yaml" in err and "missing" in err


@pytest.mark.parametrize("make", [False, True])
def test_a_folder_without_placements_is_one_line_and_exit_2(tmp_path, capsys, make):
    if make:
        (tmp_path / "placements").mkdir()
    assert sc.main(["--report", str(tmp_path), "--seeds", "3000"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "placements" in err


def test_a_bad_engine_is_refused_before_any_run(capsys):
    assert sc.main(["--engine", "warp", "--seeds", "3000"]) == 2
    assert "--engine" in capsys.readouterr().err


def test_the_picked_model_is_the_highest_rho_and_the_table_shows_it():
    corr = {lab: {"mean_waypoint_error_m": {"spearman": 0.1, "pearson": 0.2,
                                            "spearman_ci": [0.0, 0.3]}}
            for lab, _, _ in sc.CANDIDATES}  # fmt: skip
    corr["ekf-waypoints"]["mean_waypoint_error_m"]["spearman"] = 0.9
    corr["set"]["mean_waypoint_error_m"]["spearman"] = None  # undefined: never picked
    out = {
        "placements": {"ecs/a": {}},
        "seeds": [3000, 3001],
        "engine": "fast",
        "correlations": corr,
        "correlations_per_site": {"ecs": corr},
        "picked": sc.pick(corr),
        "rule": "r",
    }
    assert out["picked"] == "ekf-waypoints"
    text = sc.format_report(out)
    assert "picked: ekf-waypoints" in text and "+0.90" in text and "n/a" in text
    json.dumps(out)


def test_a_small_calibration_runs_scores_writes_and_picks(tmp_path, capsys, monkeypatch):
    """The whole command on one moved copy of uniform per site and two seeds."""
    from placement.placement_file import load_placement

    monkeypatch.setattr(sc, "BASES", ("uniform",))
    monkeypatch.setattr(sc, "SWAPS", (3,))
    monkeypatch.setattr(sc, "COPIES", 1)
    monkeypatch.setattr(sc, "RANDOM", 1)
    out_file = tmp_path / "cal.json"
    argv = ["--seeds", "3000-3001", "--jobs", "1", "--write", str(tmp_path / "w")]
    assert sc.main([*argv, "--json", "-o", str(out_file)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert json.loads(out_file.read_text()) == out
    keys = {"ecs/uniform~3.0", "ecs/random.0", "aces/uniform~3.0", "aces/random.0"}
    assert set(out["placements"]) == keys and out["seeds"] == [3000, 3001]
    for p in out["placements"].values():
        assert p["runs"] == 2 and set(p["scores"]) == {lab for lab, _, _ in sc.CANDIDATES}
    c = out["correlations"]["ekf-measured-waypoints"]["mean_waypoint_error_m"]
    assert c["n"] == 4 and -1.0 <= c["spearman"] <= 1.0
    assert set(out["correlations_per_site"]) == {"ecs", "aces"}
    assert out["picked"] in {lab for lab, _, _ in sc.CANDIDATES}
    assert out["report"] == "docs/experiment/two-sites" or not out["report"].startswith("/")
    # the written placements load, and run the same worlds as the ones scored
    saved = load_placement(tmp_path / "w" / "placements" / "aces" / "uniform~3.0.yaml")
    assert len(saved.markers) == 24


def test_every_marker_has_an_issuable_id(calibration_set):
    import codec

    for _, _, pl in calibration_set:
        assert all(codec.is_valid_id(m.id) for m in pl.markers)


def test_an_unwritable_write_folder_is_one_line_and_exit_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    out_file = tmp_path / "cal.json"
    argv = ["--seeds", "3000", "--write", str(blocker), "-o", str(out_file)]
    assert sc.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "cannot write" in err and str(blocker) in err
    assert not out_file.exists()
