"""The scikit-learn-style Gaussian mixture estimator (EM, GMR, model file)."""

from __future__ import annotations

import json
import os
import sys
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np

from . import _gmrnav
from .errors import DTypeError, NotFittedError, ParameterError, ShapeError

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


def _data(X: Any) -> Any:
    """X checked for what scikit-learn's tools pass and expect to hear about
    in its words (sparse, complex, 1-D, zero columns or rows); numbers in
    an object array become float64. Everything else (dtype, NaN with its
    row and column, ragged lists) is checked by the Rust side."""
    if type(X).__module__.startswith("scipy.sparse"):
        raise DTypeError(
            f"X is a scipy.sparse {type(X).__name__}; sparse input is not supported: "
            "convert it with X.toarray()"
        )
    try:
        a = np.asarray(X)
    except (TypeError, ValueError):
        return X
    if a.dtype.kind == "c":
        raise DTypeError(
            f"Complex data not supported: X has dtype {a.dtype}; it must hold real numbers"
        )
    if a.dtype.kind == "O":
        # Numbers stored as objects are accepted, as scikit-learn does.
        for i, v in enumerate(a.flat):
            if isinstance(v, (bool, np.bool_)) or not isinstance(
                v, (int, float, np.integer, np.floating)
            ):
                where = np.unravel_index(i, a.shape) if a.ndim else ()
                raise DTypeError(
                    f"X has dtype object and element {tuple(int(j) for j in where)} is a "
                    f"{type(v).__name__}; every argument must be a real number, not a string "
                    "or other object: convert X to a number dtype"
                )
        X = a.astype(np.float64)
        a = X
    if a.ndim == 1:
        raise ShapeError(
            f"X must be a 2-D array, got a 1-D array of shape {a.shape}. Reshape your data "
            "with X.reshape(-1, 1) for one feature or X.reshape(1, -1) for one sample"
        )
    if a.ndim == 2 and a.shape[0] > 0 and a.shape[1] == 0:
        raise ShapeError(f"X has 0 feature(s) (shape={a.shape}) while a minimum of 1 is required.")
    return X


_SKLEARN_NOT_FITTED: Dict[type, type] = {}


def _with_sklearn_base(base: type) -> type:
    """gmrnav's NotFittedError that is also scikit-learn's (built once)."""
    if base not in _SKLEARN_NOT_FITTED:
        _SKLEARN_NOT_FITTED[base] = type(
            "NotFittedError",
            (NotFittedError, base),
            {"__module__": "gmrnav.errors", "__doc__": NotFittedError.__doc__},
        )
    return _SKLEARN_NOT_FITTED[base]


def _not_fitted(message: str) -> NotFittedError:
    """A NotFittedError; when scikit-learn is already imported, also an
    instance of its NotFittedError, which its tools catch. gmrnav never
    imports scikit-learn itself (it takes seconds and is not a dependency)."""
    sk = sys.modules.get("sklearn.exceptions")
    base = getattr(sk, "NotFittedError", None)
    if isinstance(base, type) and issubclass(base, Exception):
        return _with_sklearn_base(base)(message)  # type: ignore[no-any-return]
    return NotFittedError(message)


def _resp_kmeans(X: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """Hard labels from k-means++ seeding refined by Lloyd's iterations, as
    one-hot responsibilities (n, k); every cluster keeps at least one sample."""
    n = X.shape[0]
    centers = [X[rng.integers(n)]]
    best = ((X - centers[0]) ** 2).sum(axis=1)
    while len(centers) < k:
        total = best.sum()
        if total > 0.0 and np.isfinite(total):
            idx = int(np.searchsorted(np.cumsum(best), rng.random() * total, side="right"))
            idx = min(idx, n - 1)
        else:
            # All samples coincide with chosen centres: any one will do.
            idx = int(rng.integers(n))
        centers.append(X[idx])
        best = np.minimum(best, ((X - X[idx]) ** 2).sum(axis=1))
    c = np.array(centers, dtype=float)
    labels = np.full(n, -1)
    for _ in range(100):
        d2 = ((X[:, None, :] - c[None, :, :]) ** 2).sum(axis=2)
        new = d2.argmin(axis=1)
        dist = d2[np.arange(n), new]
        counts = np.bincount(new, minlength=k)
        for j in np.flatnonzero(counts == 0):
            # An empty cluster takes the farthest sample of a cluster that
            # can spare one, so every component starts with data.
            spare = np.flatnonzero(counts[new] > 1)
            if spare.size:
                i = spare[np.argmax(dist[spare])]
                counts[new[i]] -= 1
                new[i] = j
                counts[j] = 1
                dist[i] = 0.0
        changed = not np.array_equal(new, labels)
        labels = new
        for c_idx in range(k):
            if counts[c_idx]:
                c[c_idx] = X[labels == c_idx].mean(axis=0)
        if not changed:
            break
    resp = np.zeros((n, k))
    resp[np.arange(n), labels] = 1.0
    return resp


def _resp_kbins(X: np.ndarray, k: int, column: int) -> np.ndarray:
    """One-hot responsibilities of K equal-width bins of one column."""
    if not 0 <= column < X.shape[1]:
        raise ParameterError(
            f"kbins_column is {column}; it must index a column of X (0..{X.shape[1] - 1})"
        )
    col = X[:, column]
    lo, hi = col.min(), col.max()
    width = (hi - lo) / k
    labels = (
        np.minimum(((col - lo) / width).astype(np.int64), k - 1)
        if width > 0
        else np.zeros(len(col), dtype=np.int64)
    )
    counts = np.bincount(labels, minlength=k)
    if (counts == 0).any():
        raise ParameterError(
            f"init_params='kbins': bin {int(np.argmin(counts))} of {k} equal-width bins of "
            f"column {column} (range {lo}..{hi}) holds no sample; use fewer components or another init"
        )
    resp = np.zeros((len(col), k))
    resp[np.arange(len(col)), labels] = 1.0
    return resp


def _params_from_resp(
    X: np.ndarray, resp: np.ndarray, reg_covar: float, diag: bool
) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """scikit-learn's `_estimate_gaussian_parameters`: masses n_k (+10 eps),
    means, and covariances about those means with `reg_covar` on the
    diagonal ((K, D) diagonals when `diag`)."""
    nk = resp.sum(axis=0) + 10 * np.finfo(float).eps
    means = resp.T @ X / nk[:, None]
    k, d = means.shape
    if diag:
        avg_x2 = resp.T @ (X * X) / nk[:, None]
        covs = avg_x2 - means**2 + reg_covar
    else:
        covs = np.empty((k, d, d))
        for j in range(k):
            diff = X - means[j]
            covs[j] = (resp[:, j] * diff.T) @ diff / nk[j]
            covs[j].flat[:: d + 1] += reg_covar
    return nk, means, covs


def _precisions_to_covariances(prec: Any, k: int, d: int, diag: bool) -> np.ndarray:
    """precisions_init (K, D, D), or (K, D) for diag, inverted after a check
    that each is symmetric positive definite (as scikit-learn requires)."""
    p = np.asarray(prec, dtype=float)
    want = (k, d) if diag else (k, d, d)
    if p.shape != want:
        raise ShapeError(f"precisions_init must have shape {want}, got {p.shape}")
    if not np.isfinite(p).all():
        raise ParameterError("precisions_init contains NaN or an infinity")
    if diag:
        if (p <= 0).any():
            raise ParameterError("precisions_init must be positive (diagonal precisions)")
        return 1.0 / p
    for j in range(k):
        if not np.allclose(p[j], p[j].T) or np.linalg.eigvalsh(p[j]).min() <= 0:
            raise ParameterError(
                f"precisions_init[{j}] is not symmetric positive definite"
            )
    return np.linalg.inv(p)


class GaussianMixture:
    """A Gaussian mixture fitted by EM, with scikit-learn's conventions.

    Data are arrays of shape (n_samples, n_features); fitted attributes end
    with an underscore. `covariances_` is (K, D, D) for "full" and the
    diagonals (K, D) for "diag", as in scikit-learn. The same
    `random_state` gives a bit-identical model; None means seed 0.

    Initialisation follows scikit-learn: `weights_init`, `means_init` and
    `precisions_init` may each be given alone; the parts not given are
    scikit-learn's estimates from responsibilities (masses n_k/n,
    covariances about the responsibilities' own means, `reg_covar` on the
    diagonal). The responsibilities are those of the `init_params` method
    (for "kmeans++" a k-means clustering from `random_state`, one per
    restart) or, when `means_init` is given, each sample's closest given
    mean, so that weight j and covariance j belong to mean j (scikit-learn
    pairs means_init[j] with k-means cluster j, numbered arbitrarily).
    `covariances_init` is gmrnav's addition (the covariances rather than
    their inverses); give it or `precisions_init`, not both.

    With `warm_start=True` each `fit` after the first starts from the
    previous solution (one run, the init parameters ignored), as in
    scikit-learn; the first EM iteration of such a fit is compared with
    −∞, not with the previous bound, so it runs at least two iterations
    when `max_iter` allows.

    The estimator implements scikit-learn's protocol (`get_params`,
    `set_params`, `clone`, tags, pickling) without depending on it.
    """

    #: The user metadata of the model file, set by `load` only.
    metadata_: Any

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
        precisions_init: Optional[Any] = None,
        covariances_init: Optional[Any] = None,
        random_state: Optional[int] = None,
        warm_start: bool = False,
    ) -> None:
        # scikit-learn's rule: __init__ only stores the parameters (clone
        # and check_estimator rely on it); they are checked at fit.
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
        self.precisions_init = precisions_init
        self.covariances_init = covariances_init
        self.random_state = random_state
        self.warm_start = warm_start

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
        "precisions_init",
        "covariances_init",
        "random_state",
        "warm_start",
    )
    _ARRAY_PARAMS = ("weights_init", "means_init", "precisions_init", "covariances_init")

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

    def __sklearn_tags__(self) -> Any:
        """scikit-learn's tags (imported only when scikit-learn asks)."""
        from sklearn.utils import (  # type: ignore[import-untyped,import-not-found,unused-ignore]
            Tags,
            TargetTags,
        )

        return Tags(estimator_type="density_estimator", target_tags=TargetTags(required=False))

    def __sklearn_is_fitted__(self) -> bool:
        return getattr(self, "_model", None) is not None

    def __getstate__(self) -> Dict[str, Any]:
        # The Rust model is stored as its parameters, which rebuild it
        # exactly (from_params keeps them bit for bit).
        state = dict(self.__dict__)
        model = state.pop("_model", None)
        if model is not None:
            state["_model_params"] = (
                model.weights,
                model.means,
                model.covariances,
                model.covariance_type,
            )
        return state

    def __setstate__(self, state: Dict[str, Any]) -> None:
        state = dict(state)
        params = state.pop("_model_params", None)
        self.__dict__.update(state)
        if params is not None:
            self._model = _gmrnav.Mixture.from_params(*params)

    def __repr__(self) -> str:
        defaults = GaussianMixture().get_params()
        changed = []
        for k in self._PARAMS:
            v = getattr(self, k)
            if k in self._ARRAY_PARAMS:
                if v is not None:
                    changed.append(f"{k}=array(...)")
            elif type(v) is not type(defaults[k]) or v != defaults[k]:
                changed.append(f"{k}={v!r}")
        return f"GaussianMixture({', '.join(changed)})"

    # --- fitting ---------------------------------------------------------
    def fit(self, X: Any, y: Any = None, groups: Any = None) -> "GaussianMixture":
        """Fits the mixture to X (n_samples, n_features) by EM; returns self.

        `y` is ignored (scikit-learn pipelines pass it). `groups` (one
        demonstration label per row, as in `select_n_components`) is only
        checked for length: EM treats the rows as one data set.
        """
        X = _data(X)
        if groups is not None:
            n = np.shape(X)[0] if np.ndim(X) >= 1 else 0
            if np.ndim(groups) != 1 or len(groups) != n:
                raise ShapeError(
                    f"groups must have one label per row of X ({n}), got shape {np.shape(groups)}"
                )
        if self.precisions_init is not None and self.covariances_init is not None:
            raise ParameterError(
                "precisions_init and covariances_init are both given; they describe the same "
                "thing (precisions are the inverse covariances): give only one of them"
            )
        k = _int(self.n_components, "n_components")
        cov_type = str(self.covariance_type)
        common = (
            k,
            cov_type,
            _float(self.tol, "tol"),
            _float(self.reg_covar, "reg_covar"),
            _int(self.max_iter, "max_iter"),
        )
        n_init = _int(self.n_init, "n_init")
        init_params = str(self.init_params)
        kbins_column = _int(self.kbins_column, "kbins_column")
        seed = _seed(self.random_state)

        def run(n: int, w: Any, m: Any, c: Any) -> Tuple[Any, ...]:
            return tuple(
                _gmrnav.fit(X, *common, n, init_params, kbins_column, w, m, c, seed)
            )

        if self.warm_start and self.__sklearn_is_fitted__():
            result = run(1, *self._warm_start_params(X, k))
        else:
            covs = self.covariances_init
            given = [self.weights_init, self.means_init, self.precisions_init, covs]
            if all(v is None for v in given):
                result = run(n_init, None, None, None)
            elif self.precisions_init is None and covs is not None and (
                self.weights_init is not None and self.means_init is not None
            ):
                result = run(n_init, self.weights_init, self.means_init, covs)
            else:
                result = self._fit_partial_init(X, run, n_init, seed)
        model, converged, n_iter, trace, lower_bound = result
        self._set_model(model)
        self.converged_ = bool(converged)
        self.n_iter_ = int(n_iter)
        self.log_likelihood_trace_ = trace
        self.lower_bound_ = float(lower_bound)
        return self

    def _warm_start_params(self, X: Any, k: int) -> Tuple[Any, Any, Any]:
        """The previous solution, checked against this fit's data and K."""
        d = np.shape(X)[1] if np.ndim(X) == 2 else None
        if d is not None and d != self.n_features_in_:
            raise ShapeError(
                f"warm_start: X has {d} features but the previous fit had "
                f"{self.n_features_in_}; set warm_start=False to fit afresh"
            )
        if k != self.weights_.shape[0] or str(self.covariance_type) != self.model_.covariance_type:
            raise ParameterError(
                "warm_start: n_components or covariance_type changed since the previous fit; "
                "set warm_start=False to fit afresh"
            )
        return self.weights_, self.means_, self.covariances_

    def _fit_partial_init(self, X: Any, run: Any, n_init: int, seed: int) -> Tuple[Any, ...]:
        """Some of weights, means and covariances (or precisions) given: the
        others come from responsibilities by scikit-learn's formulas
        (`_initialize`: masses n_k/n, covariances about the responsibilities'
        own means). Without `means_init` the responsibilities are those of
        the `init_params` method, one clustering per restart, as in
        scikit-learn. With `means_init` each sample goes to its closest
        given mean, so that weight j and covariance j describe the samples
        around mean j; scikit-learn instead pairs means_init[j] with k-means
        cluster j, whose numbering is arbitrary. The start is then
        deterministic and one run is made."""
        k = _int(self.n_components, "n_components")
        try:
            Xa = np.asarray(X)
        except (TypeError, ValueError):
            Xa = np.empty(0)
        if (
            Xa.dtype.kind not in "iuf"
            or Xa.ndim != 2
            or not (k <= Xa.shape[0] and Xa.shape[1] >= 1)
            or not np.isfinite(Xa).all()
        ):
            # Data the Rust side refuses: a fit without init raises its
            # error, which names the problem (dtype, shape, row and column).
            run(1, None, None, None)
        Xa = Xa.astype(np.float64)
        n, d = Xa.shape
        diag = str(self.covariance_type) == "diag"
        for name, value, want in (
            ("weights_init", self.weights_init, (k,)),
            ("means_init", self.means_init, (k, d)),
        ):
            if value is not None and np.shape(value) != want:
                raise ShapeError(
                    f"{name} must have shape {want} (n_components = {k}, n_features = {d}), "
                    f"got {np.shape(value)}"
                )
        covs_given = (
            _precisions_to_covariances(self.precisions_init, k, d, diag)
            if self.precisions_init is not None
            else self.covariances_init
        )
        init = str(self.init_params)
        reg = _float(self.reg_covar, "reg_covar")
        best: Optional[Tuple[Any, ...]] = None
        if self.means_init is not None:
            m0 = np.asarray(self.means_init, dtype=np.float64)
            d2 = ((Xa[:, None, :] - m0[None, :, :]) ** 2).sum(axis=2)
            labels = d2.argmin(axis=1)
            counts = np.bincount(labels, minlength=k)
            if (self.weights_init is None or covs_given is None) and (counts == 0).any():
                j = int(np.argmin(counts))
                raise ParameterError(
                    f"means_init[{j}] is the closest mean to no sample, so its weight and "
                    "covariance cannot be estimated: move it nearer the data, or give "
                    "weights_init and precisions_init (or covariances_init) too"
                )
            resp0 = np.zeros((n, k))
            resp0[np.arange(n), labels] = 1.0
            n_init = 1
        for r in range(n_init):
            # One stream per restart from the seed, as the Rust restarts.
            rng = np.random.default_rng([seed, r])
            if self.means_init is not None:
                resp = resp0
            elif init in ("kmeans++", "kmeans", "k-means++"):
                resp = _resp_kmeans(Xa, k, rng)
            elif init == "kbins":
                resp = _resp_kbins(Xa, k, _int(self.kbins_column, "kbins_column"))
            elif init == "random":
                resp = rng.uniform(size=(n, k))
                resp /= resp.sum(axis=1, keepdims=True)
            else:
                raise ParameterError(
                    f"init_params is {init!r}; it must be \"kmeans++\", \"kbins\" or \"random\""
                )
            nk, means, covs = _params_from_resp(Xa, resp, reg, diag)
            w = nk / n if self.weights_init is None else self.weights_init
            m = means if self.means_init is None else self.means_init
            c = covs if covs_given is None else covs_given
            result = run(1, w, m, c)
            if best is None or result[4] > best[4]:
                best = result
        assert best is not None  # n_init >= 1 (checked by the first run)
        return best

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
            raise _not_fitted(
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
    def _checked(self, X: Any) -> Tuple["_gmrnav.Mixture", Any]:
        """The model, after checking X's width with scikit-learn's message
        (the Rust side checks the rest: dtype, finiteness, emptiness)."""
        model = self.model_
        X = _data(X)
        if np.ndim(X) == 2 and np.shape(X)[1] != model.n_features:
            raise ShapeError(
                f"X has {np.shape(X)[1]} features, but GaussianMixture is expecting "
                f"{model.n_features} features as input"
            )
        return model, X

    def score_samples(self, X: Any) -> np.ndarray:
        """Log-density of each sample, (n_samples,)."""
        model, X = self._checked(X)
        return model.score_samples(X)

    def score(self, X: Any, y: Any = None) -> float:
        """Mean log-likelihood per sample."""
        model, X = self._checked(X)
        return model.score(X)

    def predict_proba(self, X: Any) -> np.ndarray:
        """Responsibilities, (n_samples, n_components)."""
        model, X = self._checked(X)
        return model.predict_proba(X)

    def predict(self, X: Any) -> np.ndarray:
        """Most likely component of each sample, (n_samples,)."""
        model, X = self._checked(X)
        return model.predict(X)

    def sample(self, n_samples: int = 1, random_state: Optional[int] = None) -> Tuple[np.ndarray, np.ndarray]:
        """`n_samples` draws and their component labels."""
        return tuple(  # type: ignore[return-value]
            self.model_.sample(_int(n_samples, "n_samples"), _seed(random_state))
        )

    def bic(self, X: Any) -> float:
        """Bayesian information criterion on X (lower is better)."""
        model, X = self._checked(X)
        return model.bic(X)

    def aic(self, X: Any) -> float:
        """Akaike information criterion on X (lower is better)."""
        model, X = self._checked(X)
        return model.aic(X)

    # --- GMR ---------------------------------------------------------------
    def regress(
        self,
        X_in: Any,
        in_dims: Any,
        out_dims: Any = None,
        return_cov: bool = True,
    ) -> Union[Tuple[np.ndarray, np.ndarray], np.ndarray]:
        """Gaussian mixture regression (docs/method.md §8) of the features `out_dims`
        (default: all others) given `in_dims` = each row of X_in.

        Returns (mean (n, d_out), cov (n, d_out, d_out)), or only the mean
        when `return_cov` is False; the means alone are computed by a path
        vectorised across queries, many times faster (equal to rounding).
        """
        mean, cov = self.model_.regress(X_in, in_dims, out_dims, bool(return_cov))
        # The Rust side returns cov = None exactly when return_cov is False.
        if return_cov and cov is not None:
            return mean, cov
        return mean

    def condition(self, in_dims: Any, x: Any) -> "GaussianMixture":
        """The conditional mixture over the features not in `in_dims`, given
        them = x: a scalar (one input dimension), shape (d,) or (1, d)."""
        # gmr's forms: a scalar (one input), (d,) or one row (1, d).
        if np.ndim(x) == 0:
            x = [x]
        elif np.ndim(x) == 2 and np.shape(x)[0] == 1:
            x = np.asarray(x)[0]
        model = self.model_.condition(in_dims, x)
        gm = GaussianMixture(n_components=model.n_components, covariance_type=model.covariance_type)
        gm._set_model(model)
        return gm

    # --- model file ----------------------------------------------------------
    def save(self, path: Union[str, "os.PathLike[str]"], metadata: Any = None) -> None:
        """Writes gmm-core's model file (versioned JSON) atomically. The
        estimator's parameters, fit diagnostics and `metadata` (anything
        JSON-serialisable) are stored alongside."""
        params = {k: v for k, v in self.get_params().items() if k not in self._ARRAY_PARAMS}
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
    return _gmrnav.select_n_components(
        *_selection_args(
            X,
            ks,
            groups,
            n_folds,
            random_state,
            covariance_type,
            tol,
            reg_covar,
            max_iter,
            n_init,
            init_params,
            kbins_column,
        )
    )


def _selection_args(
    X: Any,
    ks: Any,
    groups: Any,
    n_folds: Any,
    random_state: Optional[int],
    covariance_type: str,
    tol: Any,
    reg_covar: Any,
    max_iter: Any,
    n_init: Any,
    init_params: str,
    kbins_column: Any,
) -> Tuple[Any, ...]:
    """The positional arguments of `_gmrnav.select_n_components` (and of
    its tasks, `_gmrnav.selection_task`), checked and converted."""
    g = np.asarray(groups)
    if g.ndim != 1:
        raise ParameterError(f"groups must be 1-D (one label per row of X), got shape {g.shape}")
    _, labels = np.unique(g, return_inverse=True)
    try:
        ks_list = [_int(k, "ks") for k in np.asarray(ks).reshape(-1).tolist()]
    except ParameterError:
        raise ParameterError(f"ks must be a list of integers, got {ks!r}") from None
    return (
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
