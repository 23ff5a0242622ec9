"""Calibration of the rendered cameras against the thesis (§3.3.4) and the fast sensor model."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from placement.detection_table import DEFAULT_PATH, DetectionTable
from plumbing.errors import InputError
from runtime.sim.calibrate import THESIS, CalibrationConfig, calibrate, estimate_sector

TOL = 0.20  # the tolerance on α, r and R


def _within(est, key):
    return abs(est - THESIS[key]) <= TOL * THESIS[key]


def test_estimator_recovers_a_known_sector():
    d = np.round(np.arange(0.3, 6.01, 0.1), 2)
    a = np.arange(-80.0, 81.0, 5.0)
    D, A = np.meshgrid(d, a, indexing="ij")
    rate = ((D >= 1.0) & (D <= 4.0) & (np.abs(A) <= 35.0)).astype(float)
    e = estimate_sector(d, a, rate, p=0.5, alpha_coverage=0.9)
    # the crossing of a 0→1 step is interpolated half-way between grid distances
    assert e.r == pytest.approx(0.95, abs=1e-9)
    r_max = e.R
    assert r_max == pytest.approx(4.05, abs=1e-9)
    assert 35.0 <= e.alpha_deg <= 40.0
    # a region that narrows with distance: alpha is what holds over 90% of [r, R]
    rate2 = ((D >= 1.0) & (D <= 4.0) & (np.abs(A) <= 80.0 - 15.0 * D)).astype(float)
    e2 = estimate_sector(d, a, rate2, p=0.5, alpha_coverage=0.9)
    assert e2.alpha_deg < e2.median_half_width
    assert e2.alpha_deg == pytest.approx(80.0 - 15.0 * 3.7, abs=5.0)


def test_committed_table_matches_the_thesis_within_tolerance():
    """The table from the full `robot-sim calibrate` run: α, r, R within 20% of the thesis."""
    t = DetectionTable.load(DEFAULT_PATH)
    assert set(t.models) == {"MLC3000", "LC310"}
    assert t.distances[0] <= 0.3 and t.distances[-1] >= 6.0
    assert t.angles_deg[0] <= -80 and t.angles_deg[-1] >= 80
    combined = t.prob.mean(axis=0)
    cfg = CalibrationConfig()
    e = estimate_sector(t.distances, t.angles_deg, combined, cfg.p, cfg.alpha_coverage)
    print(f"table estimate: alpha={e.alpha_deg:.1f} r={e.r:.2f} R={e.R:.2f}")
    assert _within(e.alpha_deg, "alpha_deg"), e
    assert _within(e.r, "r"), e
    assert _within(e.R, "R"), e
    assert t.meta["estimate"]["alpha_deg"] == pytest.approx(e.alpha_deg, abs=0.01)
    # each model on its own is a webcam, not the union: the cameras differ, as in fig. 3.16
    i_mlc, i_lc = t.model_index("MLC3000"), t.model_index("LC310")
    assert not np.array_equal(t.prob[i_mlc], t.prob[i_lc])


def test_live_calibration_on_axis_range_within_tolerance():
    """A reduced live run (on-axis only): rendered frames + the real detector give r and R."""
    cfg = CalibrationConfig(
        distances=(0.5, 0.6, 0.7, 0.8, 0.9, 1.5, 3.5, 3.75, 4.0, 4.25, 4.5, 4.75, 5.0),
        angles_deg=(0,),
        frames=2,
        seed=1,
    )
    res = calibrate(cfg)
    e = res.estimate()
    print(f"live on-axis: r={e.r:.2f} R={e.R:.2f}")
    assert _within(e.r, "r"), e
    assert _within(e.R, "R"), e
    for m in cfg.models:
        rate = res.rates[m][:, 0]
        assert rate[0] == 0.0  # 0.5 m: the tag's top is out of the vertical field of view
        assert rate[5] == 1.0  # 1.5 m: always read
        assert rate[-1] == 0.0  # 5 m: too few pixels


def test_table_probability_is_vectorised_interpolated_and_zero_outside():
    d = np.array([1.0, 2.0, 3.0])
    a = np.array([-40.0, 0.0, 40.0])
    p = np.zeros((1, 3, 3))
    p[0, :, 1] = [1.0, 0.5, 0.0]
    t = DetectionTable(("CAM",), d, a, p)
    assert t.probability("CAM", 1.5, 0.0) == pytest.approx(0.75)
    assert t.probability("CAM", 2.0, math.radians(20.0)) == pytest.approx(0.25)
    q = t.probability("CAM", np.array([[1.0, 2.5], [0.5, 7.0]]), 0.0)
    assert q.shape == (2, 2)
    assert q[0, 0] == pytest.approx(1.0) and q[0, 1] == pytest.approx(0.25)
    assert q[1, 0] == 0.0 and q[1, 1] == 0.0  # outside the measured distances
    assert t.probability("CAM", 1.0, math.radians(60)) == 0.0
    rng = np.random.default_rng(0)
    s = t.sample(rng, "CAM", np.full(20000, 1.5), np.zeros(20000))
    assert s.dtype == bool and s.mean() == pytest.approx(0.75, abs=0.02)
    with pytest.raises(InputError):
        t.probability("C920", 1.0, 0.0)


def test_table_save_load_roundtrip_and_bad_files(tmp_path):
    t = DetectionTable(("A", "B"), [1.0, 2.0], [-10.0, 10.0], np.full((2, 2, 2), 0.5), {"k": 1})
    path = t.save(tmp_path / "t.npz")
    u = DetectionTable.load(path)
    assert u.models == ("A", "B") and u.meta == {"k": 1}
    assert np.array_equal(u.prob, t.prob)
    with pytest.raises(InputError, match="not found"):
        DetectionTable.load(tmp_path / "missing.npz")
    # an object array needs pickle: refused
    bad = tmp_path / "pickled.npz"
    np.savez(
        bad,
        models=np.array([{"x": 1}], dtype=object),
        distances=[1.0],
        angles_deg=[0.0],
        prob=np.zeros((1, 1, 1)),
    )
    with pytest.raises(InputError):
        DetectionTable.load(bad)
    wrong = tmp_path / "wrong.npz"
    np.savez(
        wrong,
        models=np.array(["A"]),
        distances=[1.0, 2.0],
        angles_deg=[0.0, 1.0],
        prob=np.zeros((1, 3, 2)),
        meta=np.array("{}"),
    )
    with pytest.raises(InputError, match="shape"):
        DetectionTable.load(wrong)
    out_of_range = tmp_path / "range.npz"
    np.savez(
        out_of_range,
        models=np.array(["A"]),
        distances=[1.0, 2.0],
        angles_deg=[0.0, 1.0],
        prob=np.full((1, 2, 2), 1.5),
        meta=np.array("{}"),
    )
    with pytest.raises(InputError, match=r"\[0, 1\]"):
        DetectionTable.load(out_of_range)


def test_calibrate_cli_json_plot_and_bad_input(tmp_path, capsys):
    from runtime.cli.sim import main

    table = tmp_path / "table.npz"
    plot = tmp_path / "cal.png"
    rc = main(
        [
            "calibrate",
            "--quick",
            "--frames",
            "1",
            "--json",
            "--table",
            str(table),
            "--plot",
            str(plot),
        ]
    )
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["estimate"]) == {"alpha_deg", "r", "R"}
    assert out["thesis"] == THESIS
    assert set(out["rates"]) == {"MLC3000", "LC310"}
    assert plot.stat().st_size > 1000
    assert DetectionTable.load(table).prob.shape[0] == 2
    for bad in (["--frames", "0"], ["--p", "1.5"], ["--plot", "x.jpg"]):
        rc = main(["calibrate", "--quick", "--no-save", *bad])
        assert rc == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1


def test_rig_probability_needs_the_marker_in_a_field_of_view():
    from runtime.camera_models import thesis_rig

    t = DetectionTable.load()
    rig = thesis_rig()
    # marker 2 m straight ahead of the robot, facing it: camera 0 sees it head-on
    ahead = np.array([[2.0, 0.0, math.pi]])
    assert t.rig_probability(rig, (0.0, 0.0, 0.0), ahead)[0] > 0.9
    # 36° to the left: in the blind spot between cameras 0 and 1 (fields of view <= 60°)
    b = math.radians(36.0)
    blind = np.array([[2.0 * math.cos(b), 2.0 * math.sin(b), math.pi + b]])
    assert t.rig_probability(rig, (0.0, 0.0, 0.0), blind)[0] == 0.0
    # the thesis's observation turn of 36° brings it into camera 0's view
    assert t.rig_probability(rig, (0.0, 0.0, b), blind)[0] > 0.9
    # facing away from the robot: never read
    away = np.array([[2.0, 0.0, 0.0]])
    assert t.rig_probability(rig, (0.0, 0.0, 0.0), away)[0] == 0.0


def test_interpolated_probabilities_stay_in_0_1():
    # bilinear weights of four 1.0 corners can sum to 1 + 1 ulp; a probability must not
    t = DetectionTable.load(DEFAULT_PATH)
    rng = np.random.default_rng(0)
    for name in t.models:
        d = rng.uniform(t.distances[0], t.distances[-1], 20000)
        a = np.radians(rng.uniform(t.angles_deg[0], t.angles_deg[-1], 20000))
        p = t.probability(name, d, a)
        assert p.min() >= 0.0 and p.max() <= 1.0, name


def test_validate_fits_fresh_renders(capsys):
    """``robot-sim calibrate --validate``: the figures docs/fast-engine.md quotes, on a small
    sample (seed 7 drew a point where the table's interpolation rounded past 1, and the
    validation ended in a traceback)."""
    from runtime.cli.sim import main

    assert main(["calibrate", "--validate", "20", "--frames", "5", "--seed", "7", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    pooled = out["pooled"]
    assert pooled["points"] == 40 and out["frames"] == 5
    # the table predicts fresh frames better than knowing only the overall read rate, and
    # within what 5 Bernoulli frames per point alone scatter, plus a margin for 40 points
    assert pooled["brier"] < pooled["brier_no_skill"]
    assert pooled["mae"] <= pooled["mae_from_sampling_alone"] + 0.1
