"""GMR against the `gmr` package on random models."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import random_params
from gmr import GMM

import gmrnav

RTOL = 1e-9


@pytest.mark.parametrize("seed", range(6))
def test_regress_equals_gmr(seed):
    rng = np.random.default_rng(seed)
    k = 1 + seed % 4
    d = 2 + seed % 4
    n_in = 1 + seed % (d - 1)
    w, means, covs = random_params(rng, k, d)
    in_dims = sorted(rng.choice(d, size=n_in, replace=False).tolist())
    out_dims = [i for i in range(d) if i not in in_dims]
    ref = GMM(n_components=k, priors=w, means=means, covariances=covs)
    ours = gmrnav.GaussianMixture.from_params(w, means, covs)
    Xq = rng.normal(scale=2.0, size=(50, n_in)) + means[0, in_dims]
    mean, cov = ours.regress(Xq, in_dims)
    assert mean.shape == (50, d - n_in) and cov.shape == (50, d - n_in, d - n_in)
    np.testing.assert_allclose(mean, ref.predict(np.array(in_dims), Xq), rtol=RTOL, atol=1e-11)
    for i in range(len(Xq)):
        cond = ref.condition(np.array(in_dims), Xq[i])
        mvn = cond.to_mvn()
        np.testing.assert_allclose(cov[i], mvn.covariance, rtol=RTOL, atol=1e-11)
        np.testing.assert_allclose(mean[i], mvn.mean, rtol=RTOL, atol=1e-11)
    # The mean alone, with explicit output dims (the vectorised mean-only
    # path: equal to gmr and to the means above to rounding).
    only = ours.regress(Xq, in_dims, out_dims, return_cov=False)
    np.testing.assert_allclose(only, ref.predict(np.array(in_dims), Xq), rtol=RTOL, atol=1e-11)
    np.testing.assert_allclose(only, mean, rtol=1e-12, atol=1e-13)


@pytest.mark.parametrize("seed", range(3))
def test_condition_equals_gmr(seed):
    rng = np.random.default_rng(100 + seed)
    w, means, covs = random_params(rng, 3, 4)
    ref = GMM(n_components=3, priors=w, means=means, covariances=covs)
    ours = gmrnav.GaussianMixture.from_params(w, means, covs)
    x = rng.normal(size=2)
    c_ours = ours.condition([0, 2], x)
    c_ref = ref.condition(np.array([0, 2]), x)
    np.testing.assert_allclose(c_ours.weights_, c_ref.priors, rtol=1e-8)
    np.testing.assert_allclose(c_ours.means_, c_ref.means, rtol=RTOL, atol=1e-11)
    np.testing.assert_allclose(c_ours.covariances_, c_ref.covariances, rtol=RTOL, atol=1e-11)


def test_regress_accepts_float32_and_one_query():
    rng = np.random.default_rng(9)
    w, means, covs = random_params(rng, 2, 3)
    gm = gmrnav.GaussianMixture.from_params(w, means, covs)
    q = np.array([0.3], dtype=np.float32)
    mean, cov = gm.regress(q, [0])
    ref_mean, _ = gm.regress(np.array([[float(q[0])]]), [0])
    assert mean.shape == (1, 2) and cov.shape == (1, 2, 2)
    np.testing.assert_array_equal(mean, ref_mean)
