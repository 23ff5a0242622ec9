import numpy as np
import pytest

from runtime.replay.metrics import associate, ate_rmse, read_tum, whisker_stats, write_tum


def test_associate_pairs_nearest_within_tolerance():
    t_ref = np.array([0.0, 1.0, 2.0, 3.0])
    t_est = np.array([0.01, 0.98, 2.5, 3.04])
    i_est, i_ref = associate(t_est, t_ref, max_dt=0.05)
    assert i_est.tolist() == [0, 1, 3]
    assert i_ref.tolist() == [0, 1, 3]


def test_ate_rmse_of_constant_offset():
    ref = np.zeros((10, 2))
    est = ref + np.array([0.3, 0.4])
    assert ate_rmse(est, ref) == pytest.approx(0.5)


def test_tum_round_trip(tmp_path):
    t = np.linspace(0, 1, 5)
    x, y, th = np.sin(t), np.cos(t), np.linspace(-3, 3, 5)
    back = read_tum(write_tum(tmp_path / "a.tum", t, x, y, th))
    np.testing.assert_allclose(back[:, 1], x, atol=1e-9)
    np.testing.assert_allclose(np.cos(back[:, 3]), np.cos(th), atol=1e-9)
    np.testing.assert_allclose(np.sin(back[:, 3]), np.sin(th), atol=1e-9)


def test_whiskers_follow_appendix_c():
    # Q2 = 5.5; Q1 = median(1..5) = 3; Q3 = median(6,7,8,9,30) = 8; IQR = 5; limits -4.5 .. 15.5
    data = [1, 2, 3, 4, 5, 6, 7, 8, 9, 30]
    s = whisker_stats(data)
    assert s.median == pytest.approx(5.5)
    assert s.q1 == pytest.approx(3.0)
    assert s.q3 == pytest.approx(8.0)
    assert s.high_whisker == 9.0 and s.low_whisker == 1.0
    assert s.outliers == (30.0,)
