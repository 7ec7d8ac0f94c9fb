"""The scikit-learn-style Gaussian mixture estimator (EM, GMR, model file)."""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np

from . import _gmrnav
from .errors import NotFittedError, ParameterError, ShapeError

__all__ = ["GaussianMixture", "select_n_components"]

_FIT_ATTRS = ("converged_", "n_iter_", "lower_bound_", "log_likelihood_trace_")


def _seed(random_state: Any, name: str = "random_state") -> int:
    """None → 0: gmrnav is deterministic by default (unlike scikit-learn,
    where None means fresh randomness)."""
    if random_state is None:
        return 0
    if isinstance(random_state, (bool, np.bool_)) or not isinstance(
        random_state, (int, np.integer)
    ):
        raise ParameterError(
            f"{name} must be None or a non-negative integer seed, got {random_state!r}"
        )
    if not 0 <= int(random_state) < 2**64:
        raise ParameterError(f"{name} is {random_state}; it must be in [0, 2**64)")
    return int(random_state)


def _int(value: Any, name: str) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ParameterError(f"{name} must be an integer, got {value!r}")
    return int(value)


def _float(value: Any, name: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise ParameterError(f"{name} must be a number, got {value!r}")
    return float(value)


class GaussianMixture:
    """A Gaussian mixture fitted by EM, with scikit-learn's conventions.

    Data are arrays of shape (n_samples, n_features); fitted attributes end
    with an underscore. `covariances_` is (K, D, D) for "full" and the
    diagonals (K, D) for "diag", as in scikit-learn. The same
    `random_state` gives a bit-identical model; None means seed 0.
    """

    def __init__(
        self,
        n_components: int = 1,
        *,
        covariance_type: str = "full",
        tol: float = 1e-3,
        reg_covar: float = 1e-6,
        max_iter: int = 100,
        n_init: int = 1,
        init_params: str = "kmeans++",
        kbins_column: int = 0,
        weights_init: Optional[Any] = None,
        means_init: Optional[Any] = None,
        covariances_init: Optional[Any] = None,
        random_state: Optional[int] = None,
    ) -> None:
        self.n_components = n_components
        self.covariance_type = covariance_type
        self.tol = tol
        self.reg_covar = reg_covar
        self.max_iter = max_iter
        self.n_init = n_init
        self.init_params = init_params
        self.kbins_column = kbins_column
        self.weights_init = weights_init
        self.means_init = means_init
        self.covariances_init = covariances_init
        self.random_state = random_state
        self._model: Optional[_gmrnav.Mixture] = None

    # --- scikit-learn estimator protocol -------------------------------
    _PARAMS = (
        "n_components",
        "covariance_type",
        "tol",
        "reg_covar",
        "max_iter",
        "n_init",
        "init_params",
        "kbins_column",
        "weights_init",
        "means_init",
        "covariances_init",
        "random_state",
    )

    def get_params(self, deep: bool = True) -> Dict[str, Any]:
        """The constructor's parameters (scikit-learn protocol)."""
        return {k: getattr(self, k) for k in self._PARAMS}

    def set_params(self, **params: Any) -> "GaussianMixture":
        """Sets constructor parameters (scikit-learn protocol)."""
        for k, v in params.items():
            if k not in self._PARAMS:
                raise ParameterError(
                    f"unknown parameter {k!r}; valid parameters are {', '.join(self._PARAMS)}"
                )
            setattr(self, k, v)
        return self

    def __repr__(self) -> str:
        defaults = GaussianMixture().get_params()
        changed = []
        for k in self._PARAMS:
            v = getattr(self, k)
            if k in ("weights_init", "means_init", "covariances_init"):
                if v is not None:
                    changed.append(f"{k}=array(...)")
            elif type(v) is not type(defaults[k]) or v != defaults[k]:
                changed.append(f"{k}={v!r}")
        return f"GaussianMixture({', '.join(changed)})"

    # --- fitting ---------------------------------------------------------
    def fit(self, X: Any, groups: Any = None, y: Any = None) -> "GaussianMixture":
        """Fits the mixture to X (n_samples, n_features) by EM; returns self.

        `groups` (one demonstration label per row, as in
        `select_n_components`) is only checked for length: EM treats the rows
        as one data set. `y` is ignored (scikit-learn pipelines pass it).
        """
        if groups is not None:
            n = np.shape(X)[0] if np.ndim(X) >= 1 else 0
            if np.ndim(groups) != 1 or len(groups) != n:
                raise ShapeError(
                    f"groups must have one label per row of X ({n}), got shape {np.shape(groups)}"
                )
        model, converged, n_iter, trace, lower_bound = _gmrnav.fit(
            X,
            _int(self.n_components, "n_components"),
            str(self.covariance_type),
            _float(self.tol, "tol"),
            _float(self.reg_covar, "reg_covar"),
            _int(self.max_iter, "max_iter"),
            _int(self.n_init, "n_init"),
            str(self.init_params),
            _int(self.kbins_column, "kbins_column"),
            self.weights_init,
            self.means_init,
            self.covariances_init,
            _seed(self.random_state),
        )
        self._set_model(model)
        self.converged_ = bool(converged)
        self.n_iter_ = int(n_iter)
        self.log_likelihood_trace_ = trace
        self.lower_bound_ = float(lower_bound)
        return self

    def fit_predict(self, X: Any, y: Any = None) -> np.ndarray:
        """`fit(X)` then `predict(X)`."""
        return self.fit(X).predict(X)

    def _set_model(self, model: "_gmrnav.Mixture") -> None:
        self._model = model
        self.weights_ = model.weights
        self.means_ = model.means
        self.covariances_ = model.covariances
        self.n_features_in_ = model.n_features

    @property
    def model_(self) -> "_gmrnav.Mixture":
        """The fitted Rust model (raises NotFittedError before `fit`)."""
        if getattr(self, "_model", None) is None:
            raise NotFittedError(
                "this GaussianMixture is not fitted yet: call fit(X), "
                "GaussianMixture.from_params(...) or GaussianMixture.load(path) first"
            )
        return self._model  # type: ignore[return-value]

    @classmethod
    def from_params(
        cls,
        weights: Any,
        means: Any,
        covariances: Any,
        covariance_type: str = "full",
    ) -> "GaussianMixture":
        """A fitted model from its parameters: weights (K,), means (K, D),
        covariances (K, D, D) (or (K, D) diagonals for "diag")."""
        model = _gmrnav.Mixture.from_params(weights, means, covariances, str(covariance_type))
        gm = cls(n_components=model.n_components, covariance_type=model.covariance_type)
        gm._set_model(model)
        return gm

    # --- queries ---------------------------------------------------------
    def score_samples(self, X: Any) -> np.ndarray:
        """Log-density of each sample, (n_samples,)."""
        return self.model_.score_samples(X)

    def score(self, X: Any, y: Any = None) -> float:
        """Mean log-likelihood per sample."""
        return self.model_.score(X)

    def predict_proba(self, X: Any) -> np.ndarray:
        """Responsibilities, (n_samples, n_components)."""
        return self.model_.predict_proba(X)

    def predict(self, X: Any) -> np.ndarray:
        """Most likely component of each sample, (n_samples,)."""
        return self.model_.predict(X)

    def sample(self, n_samples: int = 1, random_state: Optional[int] = None) -> Tuple[np.ndarray, np.ndarray]:
        """`n_samples` draws and their component labels."""
        return tuple(  # type: ignore[return-value]
            self.model_.sample(_int(n_samples, "n_samples"), _seed(random_state))
        )

    def bic(self, X: Any) -> float:
        """Bayesian information criterion on X (lower is better)."""
        return self.model_.bic(X)

    def aic(self, X: Any) -> float:
        """Akaike information criterion on X (lower is better)."""
        return self.model_.aic(X)

    # --- GMR ---------------------------------------------------------------
    def regress(
        self,
        X_in: Any,
        in_dims: Any,
        out_dims: Any = None,
        return_cov: bool = True,
    ) -> Union[Tuple[np.ndarray, np.ndarray], np.ndarray]:
        """Gaussian mixture regression (METHOD §7) of the features `out_dims`
        (default: all others) given `in_dims` = each row of X_in.

        Returns (mean (n, d_out), cov (n, d_out, d_out)), or only the mean
        when `return_cov` is False; the means alone are computed by a path
        vectorised across queries, many times faster (equal to rounding).
        """
        mean, cov = self.model_.regress(X_in, in_dims, out_dims, bool(return_cov))
        return (mean, cov) if return_cov else mean

    def condition(self, in_dims: Any, x: Any) -> "GaussianMixture":
        """The conditional mixture over the features not in `in_dims`, given them = x."""
        model = self.model_.condition(in_dims, x)
        gm = GaussianMixture(n_components=model.n_components, covariance_type=model.covariance_type)
        gm._set_model(model)
        return gm

    # --- model file ----------------------------------------------------------
    def save(self, path: Union[str, "os.PathLike[str]"], metadata: Any = None) -> None:
        """Writes gmm-core's model file (versioned JSON) atomically. The
        estimator's parameters, fit diagnostics and `metadata` (anything
        JSON-serialisable) are stored alongside."""
        params = {k: v for k, v in self.get_params().items() if k not in ("weights_init", "means_init", "covariances_init")}
        fit = {k: getattr(self, k) for k in _FIT_ATTRS if hasattr(self, k)}
        if "log_likelihood_trace_" in fit:
            fit["log_likelihood_trace_"] = [float(v) for v in fit["log_likelihood_trace_"]]
        try:
            text = json.dumps({"gmrnav_python": {"params": params, "fit": fit}, "user": metadata})
        except TypeError as e:
            raise ParameterError(f"metadata is not JSON-serialisable: {e}") from None
        self.model_.save(os.fspath(path), text)

    @classmethod
    def load(cls, path: Union[str, "os.PathLike[str]"]) -> "GaussianMixture":
        """Reads a model file written by `save` or by the Rust crates."""
        model, meta_text = _gmrnav.Mixture.load(os.fspath(path))
        meta = json.loads(meta_text)
        saved = meta.get("gmrnav_python", {}) if isinstance(meta, dict) else {}
        params = dict(saved.get("params", {}))
        params.update(n_components=model.n_components, covariance_type=model.covariance_type)
        gm = cls(**{k: v for k, v in params.items() if k in cls._PARAMS})
        gm._set_model(model)
        for k, v in saved.get("fit", {}).items():
            if k in _FIT_ATTRS:
                setattr(gm, k, np.asarray(v) if k == "log_likelihood_trace_" else v)
        gm.metadata_ = meta.get("user") if isinstance(meta, dict) and "gmrnav_python" in meta else meta
        return gm


def select_n_components(
    X: Any,
    ks: Any,
    groups: Any,
    n_folds: int = 5,
    random_state: Optional[int] = 0,
    *,
    covariance_type: str = "full",
    tol: float = 1e-3,
    reg_covar: float = 1e-6,
    max_iter: int = 100,
    n_init: int = 1,
    init_params: str = "kmeans++",
    kbins_column: int = 0,
) -> Tuple[Dict[str, np.ndarray], int]:
    """Chooses the number of components (paper §5.1): for each k in `ks`,
    the BIC of a fit on all of X and the `n_folds`-fold cross-validated
    held-out log-likelihood per sample, with folds made of whole groups
    (`groups[i]` labels the demonstration of row i; any hashable labels).

    Returns (table, chosen_k): table is a dict of arrays `k`, `bic`,
    `cv_loglik`; chosen_k has the best `cv_loglik`.
    """
    g = np.asarray(groups)
    if g.ndim != 1:
        raise ParameterError(f"groups must be 1-D (one label per row of X), got shape {g.shape}")
    _, labels = np.unique(g, return_inverse=True)
    try:
        ks_list = [_int(k, "ks") for k in np.asarray(ks).reshape(-1).tolist()]
    except ParameterError:
        raise ParameterError(f"ks must be a list of integers, got {ks!r}") from None
    return _gmrnav.select_n_components(
        X,
        [int(v) for v in labels.reshape(-1)],
        ks_list,
        _int(n_folds, "n_folds"),
        str(covariance_type),
        _float(tol, "tol"),
        _float(reg_covar, "reg_covar"),
        _int(max_iter, "max_iter"),
        _int(n_init, "n_init"),
        str(init_params),
        _int(kbins_column, "kbins_column"),
        _seed(random_state),
    )
