"""What drives the robot (the control crate): the demonstrator, the GMR
tracking policy, and closed-loop episodes — the same objects the `demo`,
`train` and `track` binaries use."""

from __future__ import annotations

from ._gmrnav import Controller, Demonstrator, run_episode

__all__ = ["Controller", "Demonstrator", "run_episode"]

try:  # TrackingPolicy lands with the control crate's policy module.
    from ._gmrnav import TrackingPolicy  # noqa: F401

    __all__.append("TrackingPolicy")
except ImportError:  # pragma: no cover - depends on the build
    pass
