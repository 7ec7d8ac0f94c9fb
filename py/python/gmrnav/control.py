"""What drives the robot (the control crate): the demonstrator, the GMR
tracking policy, training, and closed-loop episodes — the same objects the
`demo`, `train` and `track` binaries use.

Bring your own controller: `run_episode` also drives any object with
`reset(view, obs)` and `command(obs) -> (v, omega)`. It is shown what the
built-in learned policies are shown: at reset a `SensorView` (clock,
odometry, scan with ±inf kept, goal in the world frame, the robot's limits
and control period) and the first observation; at each step the
observation, the dict `gmrnav.gym` environments return (scan with +inf read
as range_max and -inf as 0, odometry pose and twist, goal in the body
frame), so a controller written for `gmrnav.gym` runs here unchanged. Each
command lasts `view.control_dt`. An exception inside it stops the episode
with a `ControllerError` that names the controller (its `name` attribute,
else its class), the method and the time; the exception is its `__cause__`.
The controller must not use the world it is driving (the world raises
`ControllerError` meanwhile).
"""

from __future__ import annotations

from typing import Any, Dict, Protocol, Tuple

import numpy as np

from ._gmrnav import Controller, Demonstrator, SensorView, TrackingPolicy, run_episode, train_policy

__all__ = [
    "Controller",
    "Demonstrator",
    "TrackingPolicy",
    "SensorView",
    "PythonController",
    "run_episode",
    "train_policy",
]


class PythonController(Protocol):
    """What `run_episode` needs of a controller written in Python."""

    def reset(self, view: SensorView, obs: Dict[str, np.ndarray]) -> Any:
        """Prepares for an episode from the first view and observation."""

    def command(self, obs: Dict[str, np.ndarray]) -> Tuple[float, float]:
        """The command (v m/s, omega rad/s) for this observation."""
