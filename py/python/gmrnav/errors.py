"""The exception tree of gmrnav.

Every error raised by gmrnav derives from :class:`GmrnavError`. Bad input
(wrong shape, dtype, NaN, out-of-range parameter) also derives from
:class:`ValueError`, as scikit-learn users expect; a non-numeric array also
derives from :class:`TypeError`; file problems also derive from
:class:`OSError`.
"""

from __future__ import annotations

__all__ = [
    "GmrnavError",
    "InvalidInputError",
    "ShapeError",
    "DTypeError",
    "NonFiniteError",
    "ParameterError",
    "NotFittedError",
    "FitError",
    "ModelFileError",
    "MapError",
    "FileError",
    "RecordingError",
    "PlanningError",
    "ControllerError",
    "InternalError",
]


class GmrnavError(Exception):
    """Base class of every gmrnav error."""


class InvalidInputError(GmrnavError, ValueError):
    """An argument is invalid; the message names it and says what is valid."""


class ShapeError(InvalidInputError):
    """An array has the wrong number of dimensions or the wrong size."""


class DTypeError(InvalidInputError, TypeError):
    """An array is not numeric (strings, objects, complex numbers)."""


class NonFiniteError(InvalidInputError):
    """An array contains NaN or an infinity."""


class ParameterError(InvalidInputError):
    """A parameter is outside its valid range."""


class NotFittedError(GmrnavError, AttributeError):
    """A model was used before `fit` (as scikit-learn's NotFittedError)."""


class FitError(GmrnavError, ValueError):
    """EM failed on these data: a covariance is singular, a component emptied,
    or a likelihood left the f64 range. The message says what to change."""


class ModelFileError(GmrnavError, ValueError):
    """A model file cannot be read, written or is not a valid gmrnav model."""


class MapError(GmrnavError, ValueError):
    """A map file or map name is invalid; the message names the field."""


class FileError(GmrnavError, OSError):
    """A file cannot be opened, read or written (the message has the path)."""


class RecordingError(GmrnavError, OSError):
    """An MCAP recording cannot be written or read back."""


class PlanningError(GmrnavError, ValueError):
    """The demonstrator cannot plan: the start or goal is blocked, or no path exists."""


class ControllerError(GmrnavError, RuntimeError):
    """A controller was used out of order (e.g. before a reset)."""


class InternalError(GmrnavError, RuntimeError):
    """A bug in gmrnav (a Rust panic caught at the boundary); please report it."""
