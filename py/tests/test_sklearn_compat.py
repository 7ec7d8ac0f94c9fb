"""scikit-learn compatibility of gmrnav.GaussianMixture: partial
initialisation as scikit-learn's, its estimator checks, clone, pickling,
Pipeline, GridSearchCV, warm_start and n_features_in_."""

from __future__ import annotations

import pickle
import warnings

import numpy as np
import pytest
from conftest import mixture_data, quiet_sklearn_fit
from sklearn.base import clone
from sklearn.cluster import KMeans
from sklearn.metrics import adjusted_rand_score
from sklearn.mixture._gaussian_mixture import _estimate_gaussian_parameters
from sklearn.mixture import GaussianMixture as SkGMM
from sklearn.model_selection import GridSearchCV, KFold
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.estimator_checks import parametrize_with_checks

import gmrnav
from gmrnav import errors
from gmrnav.mixture import _resp_kmeans

# Three well-separated clusters: k-means finds the same partition from any
# seed, so gmrnav's and scikit-learn's k-means (different generators) give
# the same initial responsibilities.
X = mixture_data(n_per=150, seed=4)
MEANS0 = np.array([[0.5, 0.2, 0.1], [3.5, 1.2, -0.8], [-1.5, 4.5, 1.5]])


def _sk_precisions(covs, diag):
    return 1.0 / covs if diag else np.linalg.inv(covs)


def _partial(which, cov_type):
    """Init arguments for the parts named in `which` (for gmrnav, sklearn)."""
    diag = cov_type == "diag"
    w0 = np.array([0.2, 0.3, 0.5])
    covs0 = np.array([np.eye(3) * s for s in (0.8, 1.0, 1.2)])
    if diag:
        covs0 = np.array([np.diag(c) for c in covs0])
    ours, sk = {}, {}
    if "w" in which:
        ours["weights_init"] = sk["weights_init"] = w0
    if "m" in which:
        ours["means_init"] = sk["means_init"] = MEANS0
    if "p" in which:
        ours["precisions_init"] = sk["precisions_init"] = _sk_precisions(covs0, diag)
    return ours, sk


@pytest.mark.parametrize("cov_type", ["full", "diag"])
@pytest.mark.parametrize("which", ["m", "w", "p", "wm", "mp", "wp"])
def test_partial_init_one_step_equals_sklearn(which, cov_type):
    """One EM step from a partial init equals scikit-learn's from the full
    init that its formulas (`_estimate_gaussian_parameters`) give for the
    missing parts: masses n_k/n, covariances about the responsibilities'
    own means, reg_covar on the diagonal. The responsibilities: the closest
    given mean when means_init is given, else gmrnav's k-means clusters."""
    diag = cov_type == "diag"
    ours_kw, sk_kw = _partial(which, cov_type)
    if "m" in which:
        labels = ((X[:, None, :] - MEANS0[None]) ** 2).sum(axis=2).argmin(axis=1)
        resp = np.eye(3)[labels]
    else:
        resp = _resp_kmeans(X, 3, np.random.default_rng([0, 0]))
    nk, means, covs = _estimate_gaussian_parameters(X, resp, 1e-6, cov_type)
    full = {"weights_init": nk / len(X), "means_init": means,
            "precisions_init": _sk_precisions(covs, diag), **sk_kw}
    sk = quiet_sklearn_fit(
        SkGMM(3, covariance_type=cov_type, max_iter=1, tol=0.0, random_state=0, **full), X
    )
    ours = gmrnav.GaussianMixture(
        3, covariance_type=cov_type, max_iter=1, tol=0.0, random_state=0, **ours_kw
    ).fit(X)
    np.testing.assert_allclose(ours.weights_, sk.weights_, rtol=1e-9)
    np.testing.assert_allclose(ours.means_, sk.means_, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ours.covariances_, sk.covariances_, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ours.lower_bound_, sk.lower_bound_, rtol=1e-9)


def test_kmeans_init_clusters_as_sklearn():
    """The clustering that fills missing parts is scikit-learn's k-means
    partition on separated data (cluster numbering aside)."""
    ours = _resp_kmeans(X, 3, np.random.default_rng([0, 0])).argmax(axis=1)
    theirs = KMeans(3, n_init=1, random_state=0).fit(X).labels_
    assert adjusted_rand_score(ours, theirs) == 1.0


@pytest.mark.parametrize("cov_type", ["full", "diag"])
def test_means_init_only_fit_equals_sklearn(cov_type):
    """The issue's call, `GaussianMixture(k, means_init=M)`, against
    scikit-learn's own fit (its k-means start) run to convergence.

    The two starts differ (scikit-learn pairs means_init[j] with k-means
    cluster j), so the runs meet only at the fixed point. tol = 1e-15 stops
    each when the mean log-likelihood no longer changes beyond rounding
    (~1e-16 of it). The log-likelihood is stationary at the optimum, so a
    change ε in it means parameters about √ε away: both stop within ~1e-8
    of the fixed point (measured: 1.1e-8 at most), and 1e-7 leaves a margin.
    The bounds themselves agree to rounding."""
    sk = SkGMM(3, covariance_type=cov_type, means_init=MEANS0, tol=1e-15, max_iter=1000,
               random_state=0).fit(X)
    ours = gmrnav.GaussianMixture(3, covariance_type=cov_type, means_init=MEANS0, tol=1e-15,
                                  max_iter=1000, random_state=0).fit(X)
    assert ours.converged_ and sk.converged_
    np.testing.assert_allclose(ours.weights_, sk.weights_, rtol=0, atol=1e-7)
    np.testing.assert_allclose(ours.means_, sk.means_, rtol=0, atol=1e-7)
    np.testing.assert_allclose(ours.covariances_, sk.covariances_, rtol=0, atol=1e-7)
    np.testing.assert_allclose(ours.lower_bound_, sk.lower_bound_, rtol=1e-12)


def test_partial_init_restarts_and_methods():
    """n_init restarts draw different clusterings and keep the best bound;
    kbins and random fill the missing parts too; the seed fixes the result."""
    one = gmrnav.GaussianMixture(3, means_init=MEANS0, init_params="random", n_init=1,
                                 random_state=1, max_iter=1, tol=0.0).fit(X)
    three = gmrnav.GaussianMixture(3, means_init=MEANS0, init_params="random", n_init=3,
                                   random_state=1, max_iter=1, tol=0.0).fit(X)
    assert three.lower_bound_ >= one.lower_bound_
    again = gmrnav.GaussianMixture(3, means_init=MEANS0, init_params="random", n_init=3,
                                   random_state=1, max_iter=1, tol=0.0).fit(X)
    np.testing.assert_array_equal(again.covariances_, three.covariances_)
    kb = gmrnav.GaussianMixture(3, weights_init=[0.2, 0.3, 0.5], init_params="kbins",
                                kbins_column=1).fit(X)
    assert kb.converged_


def test_precisions_and_covariances_init_conflict():
    c = np.array([np.eye(3)] * 3)
    with pytest.raises(errors.ParameterError, match="give only one of them") as e:
        gmrnav.GaussianMixture(3, precisions_init=c, covariances_init=c).fit(X)
    assert isinstance(e.value, ValueError)
    bad = c.copy()
    bad[1] = -np.eye(3)
    with pytest.raises(errors.ParameterError, match=r"precisions_init\[1\] is not symmetric"):
        gmrnav.GaussianMixture(3, precisions_init=bad).fit(X)
    with pytest.raises(errors.ShapeError, match=r"precisions_init must have shape \(3, 3, 3\)"):
        gmrnav.GaussianMixture(3, precisions_init=c[:2]).fit(X)


def test_precisions_init_equals_covariances_init():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(3, 3, 3))
    covs = a @ a.transpose(0, 2, 1) + np.eye(3)
    kw = dict(weights_init=[0.3, 0.3, 0.4], means_init=MEANS0, max_iter=3, tol=0.0)
    p = gmrnav.GaussianMixture(3, precisions_init=np.linalg.inv(covs), **kw).fit(X)
    c = gmrnav.GaussianMixture(3, covariances_init=covs, **kw).fit(X)
    np.testing.assert_allclose(p.covariances_, c.covariances_, rtol=1e-9)


# --- scikit-learn's estimator checks ------------------------------------


# scikit-learn warns that the estimator does not inherit BaseEstimator:
# deliberately so (scikit-learn is not a dependency of gmrnav); the
# protocol is implemented instead, and these checks are what verify it.
with warnings.catch_warnings():
    warnings.filterwarnings("ignore", "Estimator GaussianMixture does not inherit", UserWarning)
    _ESTIMATOR_CHECKS = parametrize_with_checks([gmrnav.GaussianMixture()])


@_ESTIMATOR_CHECKS
def test_sklearn_estimator_checks(estimator, check):
    check(estimator)


# --- protocol -------------------------------------------------------------


def test_clone_get_set_params():
    gm = gmrnav.GaussianMixture(3, tol=1e-5, means_init=MEANS0, warm_start=True)
    c = clone(gm)
    assert c is not gm and type(c) is type(gm)
    for name, value in gm.get_params().items():
        np.testing.assert_array_equal(c.get_params()[name], value)
    c.set_params(n_components=2, means_init=None)
    assert c.n_components == 2 and c.means_init is None and gm.n_components == 3
    assert not hasattr(c, "n_features_in_")
    with pytest.raises(errors.ParameterError, match="unknown parameter 'n_comp'"):
        c.set_params(n_comp=2)


def test_pickle_round_trip():
    gm = gmrnav.GaussianMixture(3, random_state=0).fit(X)
    back = pickle.loads(pickle.dumps(gm))
    np.testing.assert_array_equal(back.score_samples(X), gm.score_samples(X))
    np.testing.assert_array_equal(back.covariances_, gm.covariances_)
    assert back.n_features_in_ == 3 and back.converged_ == gm.converged_
    assert back.get_params() == {**gm.get_params()}
    unfitted = pickle.loads(pickle.dumps(gmrnav.GaussianMixture(2)))
    with pytest.raises(errors.NotFittedError):
        unfitted.score(X)


def test_pipeline_and_grid_search():
    pipe = Pipeline([("scale", StandardScaler()), ("gmm", gmrnav.GaussianMixture(random_state=0))])
    pipe.fit(X)
    assert np.isfinite(pipe.score(X))
    assert pipe.predict(X).shape == (len(X),)
    # score = mean held-out log-likelihood: 3 components (the truth) wins.
    # Shuffled folds: X is stored cluster by cluster.
    cv = KFold(3, shuffle=True, random_state=0)
    search = GridSearchCV(pipe, {"gmm__n_components": [1, 2, 3]}, cv=cv).fit(X)
    assert search.best_params_ == {"gmm__n_components": 3}
    assert search.best_estimator_.named_steps["gmm"].n_features_in_ == 3


def test_warm_start_continues_from_previous_solution():
    """Two warm fits of 5 iterations equal one of 10: the second starts
    where the first stopped, as scikit-learn's warm_start."""
    warm = gmrnav.GaussianMixture(3, max_iter=5, tol=0.0, random_state=2, warm_start=True)
    warm.fit(X)
    first = warm.means_.copy()
    warm.fit(X)
    assert not np.array_equal(warm.means_, first)
    cold = gmrnav.GaussianMixture(3, max_iter=10, tol=0.0, random_state=2).fit(X)
    np.testing.assert_allclose(warm.means_, cold.means_, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(warm.covariances_, cold.covariances_, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(warm.weights_, cold.weights_, rtol=1e-12)
    # Without warm_start a second fit starts afresh: same as the first.
    again = gmrnav.GaussianMixture(3, max_iter=5, tol=0.0, random_state=2)
    np.testing.assert_array_equal(again.fit(X).means_, again.fit(X).means_)
    with pytest.raises(errors.ShapeError, match="warm_start: X has 2 features"):
        warm.fit(X[:, :2])


def test_n_features_in_and_width_message():
    gm = gmrnav.GaussianMixture(2, random_state=0).fit(X)
    assert gm.n_features_in_ == 3
    with pytest.raises(errors.ShapeError, match="X has 2 features, but GaussianMixture is expecting 3"):
        gm.predict(X[:, :2])


def test_condition_accepts_scalar_vector_and_row():
    gm = gmrnav.GaussianMixture(2, random_state=0).fit(X)
    ref = gm.condition([0, 2], [0.5, 1.0])
    row = gm.condition([0, 2], np.array([[0.5, 1.0]]))
    np.testing.assert_array_equal(row.means_, ref.means_)
    np.testing.assert_array_equal(row.covariances_, ref.covariances_)
    scalar = gm.condition([1], 0.5)
    np.testing.assert_array_equal(scalar.means_, gm.condition([1], [0.5]).means_)
    np.testing.assert_array_equal(scalar.means_, gm.condition([1], [[0.5]]).means_)
    with pytest.raises(errors.ShapeError, match=r"x must be a 1-D array, got a 2-D array of shape \(2, 2\)"):
        gm.condition([0, 2], np.zeros((2, 2)))


def test_not_fitted_error_is_sklearns_once_sklearn_is_loaded():
    """scikit-learn is imported by this module, so its tools (which catch
    sklearn.exceptions.NotFittedError) see gmrnav's error as theirs."""
    from sklearn.exceptions import NotFittedError as SkNotFitted

    with pytest.raises(SkNotFitted, match="not fitted yet") as e:
        gmrnav.GaussianMixture(2).predict(X)
    assert isinstance(e.value, errors.NotFittedError) and isinstance(e.value, AttributeError)


def test_means_init_far_from_the_data_is_refused():
    far = MEANS0.copy()
    far[2] = [100.0, 100.0, 100.0]
    with pytest.raises(errors.ParameterError, match=r"means_init\[2\] is the closest mean to no sample"):
        gmrnav.GaussianMixture(3, means_init=far).fit(X)
