"""gmrnav's EM and queries against scikit-learn on the same parameters."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import mixture_data, quiet_sklearn_fit, random_params
from sklearn.mixture import GaussianMixture as SkGMM

import gmrnav

RTOL = 1e-9


def _init(X, k, rng, diag):
    """Initial parameters around data points (well inside the data)."""
    idx = rng.choice(len(X), size=k, replace=False)
    w = np.full(k, 1.0 / k)
    means = X[idx] + 0.1
    var = X.var(axis=0)
    covs = np.array([np.diag(var * (0.5 + 0.25 * j)) for j in range(k)])
    return w, means, covs


@pytest.mark.parametrize("cov_type", ["full", "diag"])
@pytest.mark.parametrize("k", [1, 2, 4])
def test_one_em_step_equals_sklearn(cov_type, k):
    rng = np.random.default_rng(10 + k)
    X = mixture_data(seed=k)
    w, means, covs = _init(X, k, rng, cov_type == "diag")
    if cov_type == "full":
        prec = np.linalg.inv(covs)
        ours_covs = covs
    else:
        prec = 1.0 / np.array([np.diag(c) for c in covs])
        ours_covs = np.array([np.diag(c) for c in covs])  # (K, D) as sklearn
    sk = quiet_sklearn_fit(
        SkGMM(k, covariance_type=cov_type, max_iter=1, tol=0.0, reg_covar=1e-6,
              weights_init=w, means_init=means, precisions_init=prec, random_state=0),
        X,
    )
    ours = gmrnav.GaussianMixture(
        k, covariance_type=cov_type, max_iter=1, tol=0.0, reg_covar=1e-6,
        weights_init=w, means_init=means, covariances_init=ours_covs,
    ).fit(X)
    np.testing.assert_allclose(ours.weights_, sk.weights_, rtol=RTOL)
    np.testing.assert_allclose(ours.means_, sk.means_, rtol=RTOL, atol=1e-12)
    np.testing.assert_allclose(ours.covariances_, sk.covariances_, rtol=RTOL, atol=1e-12)
    assert ours.covariances_.shape == sk.covariances_.shape
    assert ours.n_iter_ == 1
    # sklearn's lower bound of that iteration is the mean log-likelihood of
    # the initial parameters, as ours.
    np.testing.assert_allclose(ours.lower_bound_, sk.lower_bound_, rtol=RTOL)


@pytest.mark.parametrize("cov_type", ["full", "diag"])
def test_queries_equal_sklearn_on_same_parameters(cov_type):
    X = mixture_data(seed=3)
    sk = SkGMM(3, covariance_type=cov_type, random_state=0).fit(X)
    ours = gmrnav.GaussianMixture.from_params(
        sk.weights_, sk.means_, sk.covariances_, covariance_type=cov_type
    )
    Q = np.random.default_rng(1).normal(scale=3.0, size=(300, 3))
    np.testing.assert_allclose(ours.score_samples(Q), sk.score_samples(Q), rtol=RTOL)
    np.testing.assert_allclose(ours.score(Q), sk.score(Q), rtol=RTOL)
    np.testing.assert_allclose(ours.predict_proba(Q), sk.predict_proba(Q), rtol=1e-7, atol=1e-12)
    np.testing.assert_array_equal(ours.predict(Q), sk.predict(Q))
    np.testing.assert_allclose(ours.bic(X), sk.bic(X), rtol=RTOL)
    np.testing.assert_allclose(ours.aic(X), sk.aic(X), rtol=RTOL)


@pytest.mark.parametrize("cov_type", ["full", "diag"])
def test_fit_quality_within_1e3_per_sample_of_sklearn(cov_type):
    X = mixture_data(n_per=300, seed=7)
    rng = np.random.default_rng(5)
    w, means, covs = _init(X, 3, rng, cov_type == "diag")
    prec = np.linalg.inv(covs) if cov_type == "full" else 1.0 / np.array([np.diag(c) for c in covs])
    sk = SkGMM(3, covariance_type=cov_type, tol=1e-6, max_iter=500,
               weights_init=w, means_init=means, precisions_init=prec).fit(X)
    ours = gmrnav.GaussianMixture(
        3, covariance_type=cov_type, tol=1e-6, max_iter=500,
        weights_init=w, means_init=means, covariances_init=covs,
    ).fit(X)
    assert ours.converged_
    assert abs(ours.score(X) - sk.score(X)) < 1e-3
    # The trace never decreases (EM's monotonicity).
    assert np.all(np.diff(ours.log_likelihood_trace_) >= -1e-9)


def test_kmeans_fit_is_as_good_as_sklearn_and_deterministic():
    X = mixture_data(seed=11)
    ours = gmrnav.GaussianMixture(3, random_state=4, n_init=2).fit(X)
    again = gmrnav.GaussianMixture(3, random_state=4, n_init=2).fit(X)
    sk = SkGMM(3, random_state=0, n_init=2).fit(X)
    assert ours.score(X) > sk.score(X) - 1e-3
    np.testing.assert_array_equal(ours.means_, again.means_)
    np.testing.assert_array_equal(ours.covariances_, again.covariances_)


def test_sample_is_seeded_and_follows_the_model():
    rng = np.random.default_rng(2)
    w, m, c = random_params(rng, 2, 2)
    gm = gmrnav.GaussianMixture.from_params(w, m, c)
    x1, l1 = gm.sample(4000, random_state=3)
    x2, l2 = gm.sample(4000, random_state=3)
    np.testing.assert_array_equal(x1, x2)
    np.testing.assert_array_equal(l1, l2)
    assert x1.shape == (4000, 2) and l1.shape == (4000,)
    for k in range(2):
        np.testing.assert_allclose(x1[l1 == k].mean(axis=0), m[k], atol=0.15)
