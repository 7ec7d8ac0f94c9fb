"""What drives the robot (the control crate): the demonstrator, the GMR
tracking policy, training, and closed-loop episodes — the same objects the
`demo`, `train` and `track` binaries use."""

from __future__ import annotations

from ._gmrnav import Controller, Demonstrator, TrackingPolicy, run_episode, train_policy

__all__ = ["Controller", "Demonstrator", "TrackingPolicy", "run_episode", "train_policy"]
