"""Demonstrations → training → the GMR tracking policy, from Python."""

from __future__ import annotations

import numpy as np
import pytest

from gmrnav import errors
from gmrnav.control import Demonstrator, TrackingPolicy, run_episode, train_policy
from gmrnav.sim import World


@pytest.fixture(scope="module")
def task1_model(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    (root / "demos").mkdir()
    world = World.from_map("task1")
    demo = Demonstrator(world)
    for k in range(8):
        world.record(root / "demos" / f"demo_{k:03d}.mcap")
        ep = run_episode(world, demo, 60.0, seed=k)
        world.finish_recording()
        assert ep["outcome"] == "reached"
    path = root / "policy.json"
    table = train_policy(root, path, k=6)
    return path, table


def test_policy_reaches_the_goal(task1_model):
    path, table = task1_model
    assert set(table) == {"x", "theta", "d_ro", "d_rg"} or len(table) == 4
    assert all(v["k"] == 6 for v in table.values())
    world = World.from_map("task1")
    policy = TrackingPolicy(path, goal=world.goal, world=world)
    assert policy.name == "paper" and policy.map_name == "task1"
    np.testing.assert_array_equal(policy.goal, world.goal)
    assert policy.mean_duration > 0
    ep = run_episode(world, policy, 60.0, seed=100)
    assert ep["outcome"] == "reached", ep
    assert ep["collisions"] == 0


def test_policy_errors(task1_model, tmp_path):
    path, _ = task1_model
    with pytest.raises(errors.ParameterError, match="is not the goal"):
        TrackingPolicy(path, goal=[1.0, 1.0])
    with pytest.raises(errors.GmrnavError, match="missing.json"):
        TrackingPolicy(tmp_path / "missing.json")
    with pytest.raises(errors.GmrnavError, match="task1|map"):
        TrackingPolicy(path, world=World.from_map("task2"))
    with pytest.raises(errors.ParameterError, match="k is 0"):
        train_policy(tmp_path, tmp_path / "p.json", k=0)
    with pytest.raises(errors.GmrnavError, match=str(tmp_path.name)):
        train_policy(tmp_path, tmp_path / "p.json", k=2)


def test_policy_acts_in_the_gym_env(task1_model):
    import gmrnav.gym as gg

    path, _ = task1_model
    env = gg.NavEnv("task1")
    obs, _ = env.reset(seed=100)
    agent = gg.ControllerAgent(TrackingPolicy(path), env)
    for _ in range(1200):
        obs, r, term, trunc, info = env.step(agent.act(obs))
        if term or trunc:
            break
    # The same run as run_episode's (seed 100 draws the same start).
    assert term and info["reached"] and info["contact_count"] == 0
