"""The demonstrator and closed-loop episodes from Python."""

from __future__ import annotations

import numpy as np

from gmrnav.control import Demonstrator, run_episode
from gmrnav.sim import World, read_run


def test_demonstrator_reaches_the_goal_and_records(tmp_path):
    world = World.from_map("task1")
    demo = Demonstrator(world)
    assert demo.name == "demonstrator"
    path = tmp_path / "demo.mcap"
    world.record(path)
    ep = run_episode(world, demo, 60.0, seed=2)
    world.finish_recording()
    assert ep["outcome"] == "reached", ep["outcome"]
    assert ep["reached"] and ep["collisions"] == 0
    assert ep["final_goal_distance"] <= 0.10
    n = len(ep["t"])
    assert ep["pose"].shape == (n, 3) and ep["cmd"].shape == (n, 2)
    assert ep["min_clearance"] > 0.0
    run = read_run(path)
    assert len(run) == n
    np.testing.assert_array_equal(run.pose, ep["pose"])
    np.testing.assert_array_equal(run.cmd, ep["cmd"])


def test_episode_is_deterministic_and_times_out():
    world = World.from_map("task2")
    a = run_episode(world, Demonstrator(world), 3.0, start=[1.0, 1.0, 0.0], seed=1)
    b = run_episode(world, Demonstrator(world), 3.0, start=[1.0, 1.0, 0.0], seed=1)
    assert a["outcome"] == "timed_out" and not a["reached"]
    np.testing.assert_array_equal(a["pose"], b["pose"])
    assert a["time"] >= 3.0 - 1e-9
