"""save/load, select_n_components and the estimator protocol."""

from __future__ import annotations

import json

import numpy as np
from conftest import mixture_data

import gmrnav


def test_save_load_roundtrip(tmp_path):
    X = mixture_data(n_per=60)
    gm = gmrnav.GaussianMixture(3, random_state=2, tol=1e-5).fit(X)
    path = tmp_path / "model.json"
    gm.save(path, metadata={"variables": ["t", "x", "y"]})
    doc = json.loads(path.read_text())
    assert doc["format"] == "gmrnav-gmm" and doc["version"] == 1
    back = gmrnav.GaussianMixture.load(path)
    np.testing.assert_array_equal(back.weights_, gm.weights_)
    np.testing.assert_array_equal(back.means_, gm.means_)
    np.testing.assert_array_equal(back.covariances_, gm.covariances_)
    np.testing.assert_array_equal(back.score_samples(X), gm.score_samples(X))
    assert back.converged_ == gm.converged_ and back.n_iter_ == gm.n_iter_
    assert back.tol == 1e-5 and back.random_state == 2
    assert back.metadata_ == {"variables": ["t", "x", "y"]}
    np.testing.assert_array_equal(back.log_likelihood_trace_, gm.log_likelihood_trace_)


def test_select_n_components_table():
    X = mixture_data(n_per=60, seed=4)
    groups = np.array(["demo%d" % (i % 5) for i in range(len(X))])
    table, k = gmrnav.select_n_components(X, [1, 2, 3], groups, n_folds=3, random_state=0)
    np.testing.assert_array_equal(table["k"], [1, 2, 3])
    assert table["bic"].shape == (3,) and table["cv_loglik"].shape == (3,)
    assert k == int(table["k"][np.argmax(table["cv_loglik"])])
    # BIC is the one of a plain fit on all data with the same parameters.
    gm = gmrnav.GaussianMixture(2, random_state=0).fit(X)
    assert table["bic"][1] == gm.bic(X)
    again, k2 = gmrnav.select_n_components(X, [1, 2, 3], groups, n_folds=3, random_state=0)
    np.testing.assert_array_equal(again["cv_loglik"], table["cv_loglik"]) and k2 == k


def test_estimator_protocol():
    gm = gmrnav.GaussianMixture(2, covariance_type="diag", random_state=1)
    assert gm.get_params()["covariance_type"] == "diag"
    gm.set_params(n_components=3)
    assert "n_components=3" in repr(gm)
    X = mixture_data(n_per=50)
    labels = gm.fit_predict(X)
    assert labels.shape == (len(X),) and gm.covariances_.shape == (3, 3)
    assert gm.predict_proba(X).shape == (len(X), 3)
