"""The 2D TurtleBot simulator (sim2d): worlds, observations, recording to
MCAP and reading recordings back as numpy arrays."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Dict, Union

import numpy as np

from ._gmrnav import LaserScan, Observation, Odometry, World
from ._gmrnav import read_run as _read_run

__all__ = ["World", "Observation", "Odometry", "LaserScan", "RecordedRun", "read_run"]


@dataclass(frozen=True)
class RecordedRun:
    """A recorded run, one row per frame (n frames).

    `closest_point` is NaN where the scan saw nothing (`has_closest_point`
    False); `ranges` is (n, n_beams) with +inf where a beam had no return.
    """

    map_name: str
    map_json: str
    goal: np.ndarray
    t: np.ndarray
    pose: np.ndarray
    odom_pose: np.ndarray
    odom_twist: np.ndarray
    cmd: np.ndarray
    closest_point: np.ndarray
    has_closest_point: np.ndarray
    ranges: np.ndarray
    scan_stamp: np.ndarray
    contacts: np.ndarray
    contact_count: int
    angle_min: float = float("nan")
    angle_max: float = float("nan")
    angle_increment: float = float("nan")
    range_min: float = float("nan")
    range_max: float = float("nan")
    metadata: Dict[str, str] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.t)


def read_run(path: Union[str, "os.PathLike[str]"]) -> RecordedRun:
    """Reads a run recorded by `World.record` / `run_episode` / the `demo` binary."""
    return RecordedRun(**_read_run(os.fspath(path)))


