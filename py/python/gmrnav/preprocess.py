"""Trajectory preprocessing (gmm-core's `trajectory` module) and DTW.

Series are (n,) arrays or (n, d) arrays with one row per time step; filters
work column by column and return the same shape.
"""

from __future__ import annotations

from typing import Any, Tuple

import numpy as np

from . import _gmrnav

__all__ = ["trim", "trim_still", "moving_average", "savitzky_golay", "filter", "unwrap", "resample", "dtw"]


def trim_still(t: Any, positions: Any, speed_threshold: float = 0.01) -> slice:
    """The slice of samples to keep once the still head and tail are cut:
    from the last still sample before the first segment faster than
    `speed_threshold` (m/s) to the end of the last such segment."""
    start, stop = _gmrnav.trim_still_range(t, positions, float(speed_threshold))
    return slice(start, stop)


def trim(t: Any, positions: Any, speed_threshold: float = 0.01) -> Tuple[np.ndarray, np.ndarray]:
    """(t, positions) with the still head and tail cut (see `trim_still`)."""
    s = trim_still(t, positions, speed_threshold)
    return np.asarray(t, dtype=float)[s], np.asarray(positions, dtype=float)[s]


def moving_average(x: Any, window: int) -> np.ndarray:
    """Centred moving average over an odd `window`, shrinking at the ends."""
    return _gmrnav.moving_average(x, window)


def savitzky_golay(x: Any, window: int, polyorder: int) -> np.ndarray:
    """Savitzky–Golay smoothing, equal to scipy.signal.savgol_filter(x,
    window, polyorder, axis=0, mode="interp")."""
    return _gmrnav.savitzky_golay(x, window, polyorder)


def filter(x: Any, window: int, polyorder: int = 2, method: str = "savgol") -> np.ndarray:  # noqa: A001
    """Smooths `x` with `method` "savgol" (Savitzky–Golay) or "moving_average"."""
    if method == "savgol":
        return savitzky_golay(x, window, polyorder)
    if method == "moving_average":
        return moving_average(x, window)
    from .errors import ParameterError

    raise ParameterError(f'method is {method!r}; it must be "savgol" or "moving_average"')


def unwrap(x: Any) -> np.ndarray:
    """Removes the 2π jumps of a series of angles (as numpy.unwrap)."""
    return _gmrnav.unwrap(x)


def resample(t: Any, values: Any, n_points: int = 200) -> Tuple[np.ndarray, np.ndarray]:
    """Linear resampling of `values` (rows at times `t`, strictly
    increasing) onto `n_points` uniform times from t[0] to t[-1]."""
    return tuple(_gmrnav.resample(t, values, n_points))  # type: ignore[return-value]


def dtw(a: Any, b: Any, band: Any = None):
    """Dynamic time warping; see `gmrnav.dtw`."""
    return _gmrnav.dtw(a, b, band)
