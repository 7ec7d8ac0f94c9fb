"""DTW and trajectory helpers against brute force, scipy and numpy."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.signal import savgol_filter

import gmrnav
from gmrnav import preprocess


def brute_dtw(a, b):
    n, m = len(a), len(b)
    D = np.full((n + 1, m + 1), np.inf)
    D[0, 0] = 0.0
    for i, j in itertools.product(range(1, n + 1), range(1, m + 1)):
        D[i, j] = abs(a[i - 1] - b[j - 1]) + min(D[i - 1, j], D[i, j - 1], D[i - 1, j - 1])
    return D[n, m]


def test_dtw_distance_path_and_correlation():
    rng = np.random.default_rng(0)
    a = np.sin(np.linspace(0, 3, 40)) + 0.05 * rng.normal(size=40)
    b = np.sin(np.linspace(0, 3, 55) ** 1.1)
    dist, path, corr = gmrnav.dtw(a, b)
    assert dist == pytest.approx(brute_dtw(a, b), rel=1e-12)
    assert path.shape[1] == 2 and tuple(path[0]) == (0, 0) and tuple(path[-1]) == (39, 54)
    assert np.all(np.diff(path, axis=0) >= 0)
    cost = sum(abs(a[i] - b[j]) for i, j in path)
    assert cost == pytest.approx(dist, rel=1e-12)
    assert corr == pytest.approx(np.corrcoef(a[path[:, 0]], b[path[:, 1]])[0, 1], rel=1e-9)
    # A band at least the length difference still finds a path.
    d_band, _, _ = gmrnav.dtw(a, b, band=20)
    assert d_band >= dist - 1e-12


def test_dtw_multivariate():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(20, 2))
    dist, path, corrs = gmrnav.dtw(a, a)
    assert dist == 0.0 and len(corrs) == 2
    np.testing.assert_array_equal(path, np.column_stack([np.arange(20)] * 2))


def test_savgol_equals_scipy_and_moving_average():
    rng = np.random.default_rng(2)
    x = np.cumsum(rng.normal(size=(80, 2)), axis=0)
    np.testing.assert_allclose(
        preprocess.savitzky_golay(x, 9, 3), savgol_filter(x, 9, 3, axis=0, mode="interp"),
        rtol=1e-9, atol=1e-9,
    )
    y = preprocess.filter(x[:, 0], 5, method="moving_average")
    assert y.shape == (80,)
    np.testing.assert_allclose(y[10], x[8:13, 0].mean(), rtol=1e-12)


def test_unwrap_resample_trim():
    ang = np.angle(np.exp(1j * np.linspace(0, 12, 50)))
    np.testing.assert_allclose(preprocess.unwrap(ang), np.unwrap(ang), atol=1e-12)
    t = np.sort(np.random.default_rng(3).uniform(0, 10, size=30))
    v = np.column_stack([t**2, np.sin(t)])
    tn, vn = preprocess.resample(t, v, 17)
    assert tn[0] == t[0] and tn[-1] == t[-1] and vn.shape == (17, 2)
    np.testing.assert_allclose(vn[:, 1], np.interp(tn, t, v[:, 1]), rtol=1e-12)
    tt = np.arange(10.0)
    pos = np.array([[0, 0]] * 3 + [[i, 0] for i in range(1, 5)] + [[4, 0]] * 3, dtype=float)
    s = preprocess.trim_still(tt, pos)
    assert (s.start, s.stop) == (2, 7)
    t2, p2 = preprocess.trim(tt, pos)
    np.testing.assert_array_equal(p2, pos[2:7])
