"""gmrnav: robot obstacle avoidance learned from demonstrations.

Zhang et al. 2016: demonstrations of a simulated TurtleBot → a Gaussian
mixture (EM) → Gaussian mixture regression → a covariance-weighted
tracking controller. Every algorithm runs in Rust; this package converts
numpy arrays and raises the exceptions of `gmrnav.errors`.
"""

from __future__ import annotations

from . import control, errors, preprocess, sim
from ._gmrnav import dtw
from .errors import GmrnavError
from .mixture import GaussianMixture, select_n_components

__all__ = [
    "GaussianMixture",
    "select_n_components",
    "dtw",
    "preprocess",
    "sim",
    "control",
    "errors",
    "GmrnavError",
]
