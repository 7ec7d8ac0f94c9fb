"""Shared helpers of the gmrnav test suite (run against the installed wheel)."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

# An empty 5 m x 4 m room: walls at x = 0, 5 and y = 0, 4.
ROOM = {
    "name": "room",
    "size": [5.0, 4.0],
    "obstacles": [],
    "goal": [4.0, 2.0],
    "start": {"x": [1.0, 1.0], "y": [2.0, 2.0], "theta": [0.0, 0.0]},
}


@pytest.fixture
def room_json() -> str:
    return json.dumps(ROOM)


def mixture_data(n_per: int = 200, seed: int = 0):
    """Samples of a known 3-component mixture in 3-D."""
    rng = np.random.default_rng(seed)
    means = np.array([[0.0, 0.0, 0.0], [4.0, 1.0, -1.0], [-2.0, 5.0, 2.0]])
    parts = []
    for k, m in enumerate(means):
        a = rng.normal(size=(3, 3)) * 0.5
        cov = a @ a.T + 0.3 * np.eye(3)
        parts.append(rng.multivariate_normal(m, cov, size=n_per + 37 * k))
    return np.vstack(parts)


def random_params(rng, k: int, d: int, diag: bool = False):
    w = rng.uniform(0.2, 1.0, size=k)
    w /= w.sum()
    means = rng.normal(scale=3.0, size=(k, d))
    covs = []
    for _ in range(k):
        if diag:
            covs.append(np.diag(rng.uniform(0.3, 2.0, size=d)))
        else:
            a = rng.normal(size=(d, d))
            covs.append(a @ a.T + 0.5 * np.eye(d))
    return w, means, np.array(covs)


def quiet_sklearn_fit(model, X):
    """Fits a scikit-learn model, silencing its ConvergenceWarning (a
    deliberate max_iter=1 fit) so `pytest -W error` does not fail on it."""
    from sklearn.exceptions import ConvergenceWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        return model.fit(X)
