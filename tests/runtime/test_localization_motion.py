"""Motion model moments (eq. 3.3 with our noise law) and its partition invariance."""

import math

import numpy as np
import pytest

from placement.occupancy import OccupancyMap
from placement.site import Site
from runtime.localization import make_filter

N = 100_000
Q = {"lin_var_per_m": 4e-3, "ang_var_per_rad": 2e-3, "drift_var_per_m": 2e-3}


def open_site():
    occ = OccupancyMap.from_free_mask(np.ones((100, 100), bool), 0.1)
    return Site("open", occ, np.array([[1.0, 5.0]]), (1.0, 5.0, 0.0))


def fresh(extra=None, seed=0):
    cfg = {"base": "dead-reckoning", "n_particles": N, **Q, **(extra or {})}
    flt = make_filter(cfg, open_site(), [], seed=seed)
    flt.reset(pose=(1.0, 5.0, 0.0), cov=np.zeros((3, 3)))
    return flt


def moments(flt):
    p = flt.estimate().particles.copy()
    p[:, 2] = (p[:, 2] + math.pi) % (2 * math.pi) - math.pi
    return p.mean(axis=0), np.cov(p.T)


def test_straight_move_moments_match_the_law():
    d = 2.0
    flt = fresh()
    flt.predict(d, 0.0)
    mean, cov = moments(flt)
    k = Q["drift_var_per_m"]
    assert mean[0] == pytest.approx(1.0 + d, abs=5e-3)
    assert mean[1] == pytest.approx(5.0, abs=5e-3)
    # along-track q_l d; heading random walk: Var θ = k d, Var y = k d³/3, Cov(y, θ) = k d²/2
    assert cov[0, 0] == pytest.approx(Q["lin_var_per_m"] * d, rel=0.03)
    assert cov[2, 2] == pytest.approx(k * d, rel=0.03)
    assert cov[1, 1] == pytest.approx(k * d**3 / 3, rel=0.03)
    assert cov[1, 2] == pytest.approx(k * d**2 / 2, rel=0.03)
    assert abs(cov[0, 1]) < 0.05 * math.sqrt(cov[0, 0] * cov[1, 1])


def test_turn_moments_and_angle_source_noise():
    a = math.pi / 2
    for source, scale in (("gyro", 1.0), ("create", 10.0)):
        flt = fresh()
        flt.predict(0.0, a, angle_source=source)
        mean, cov = moments(flt)
        assert mean[2] == pytest.approx(a, abs=2e-3)
        assert cov[2, 2] == pytest.approx(Q["ang_var_per_rad"] * a * scale, rel=0.03)
        assert cov[0, 0] < 1e-20 and cov[1, 1] < 1e-20  # a turn in place does not move
    flt = fresh()
    flt.predict(0.0, a, noise_scale=4.0)
    assert moments(flt)[1][2, 2] == pytest.approx(4 * Q["ang_var_per_rad"] * a, rel=0.03)


def test_partition_invariance_of_a_long_move():
    one = fresh(seed=1)
    one.predict(3.0, 0.0)
    many = fresh(seed=2)
    for _ in range(10):
        many.predict(0.3, 0.0)
    m1, c1 = moments(one)
    m2, c2 = moments(many)
    np.testing.assert_allclose(m1, m2, atol=5e-3)
    np.testing.assert_allclose(np.diag(c1), np.diag(c2), rtol=0.04)
    assert c1[1, 2] == pytest.approx(c2[1, 2], rel=0.04)


def test_turn_then_move_versus_move_then_turn():
    # turn-move: drive along the new heading; move-turn (eq. 3.3 as printed): along the old one
    tm = fresh({"motion_order": "turn-move"})
    tm.predict(1.0, math.pi / 2)
    mt = fresh({"motion_order": "move-turn"})
    mt.predict(1.0, math.pi / 2)
    (m_tm, _), (m_mt, _) = moments(tm), moments(mt)
    assert m_tm[:2] == pytest.approx([1.0, 6.0], abs=0.01)
    assert m_mt[:2] == pytest.approx([2.0, 5.0], abs=0.01)
    assert m_tm[2] == pytest.approx(math.pi / 2, abs=0.01)
    assert m_mt[2] == pytest.approx(math.pi / 2, abs=0.01)


def test_default_noise_roughly_matches_table_e1():
    """No markers, 8 m of travel (≈ 3 waypoints): about 0.3 m RMS error (thesis Table E.1)."""
    flt = make_filter({"base": "dead-reckoning", "n_particles": 50_000}, open_site(), [])
    flt.reset(pose=(1.0, 5.0, 0.0), cov=np.zeros((3, 3)))
    for _ in range(8):
        flt.predict(1.0, 0.0)
    assert 0.2 < flt.estimate().spread < 0.4
