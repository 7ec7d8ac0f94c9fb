"""Bring your own controller: a Python object driven by run_episode."""

from __future__ import annotations

import json

import numpy as np
import pytest

import gmrnav.gym as gg
from gmrnav import errors
from gmrnav.control import SensorView, run_episode
from gmrnav.sim import World

from conftest import ROOM


class GoToGoal:
    """Turns towards the goal (in the body frame) and drives; slows near it."""

    name = "go_to_goal"

    def __init__(self):
        self.views = []
        self.steps = 0

    def reset(self, view, obs):
        self.views.append((view, obs))
        self.max_v, self.max_omega = view.max_v, view.max_omega
        self.steps = 0

    def command(self, obs):
        self.steps += 1
        gx, gy = obs["goal"]
        d, bearing = np.hypot(gx, gy), np.arctan2(gy, gx)
        omega = np.clip(2.0 * bearing, -self.max_omega, self.max_omega)
        v = 0.0 if abs(bearing) > 0.6 else min(0.4, 0.8 * d)
        if d < 0.05:
            v = 0.0
        return v, omega


def test_a_python_controller_runs_on_two_cases(tmp_path):
    # Two cases: the room from its start, and the room with the goal moved
    # off the straight line (the controller only sees it through obs["goal"]).
    moved = dict(ROOM, goal=[3.5, 3.0])
    outcomes = []
    for m in (ROOM, moved):
        world = World.from_json(json.dumps(m))
        ctl = GoToGoal()
        ep = run_episode(world, ctl, 30.0, seed=3)
        outcomes.append(ep)
        assert ep["controller"] == "go_to_goal"
        assert ep["outcome"] == "reached", ep["outcome"]
        assert ep["final_goal_distance"] <= 0.10
        # One command per recorded step but the last (which ends the run).
        assert ctl.steps == len(ep["t"])
    assert outcomes[0]["time"] != outcomes[1]["time"]


def test_it_sees_the_sensor_view_and_the_gym_observation():
    world = World.from_map("task1")
    ctl = GoToGoal()
    run_episode(world, ctl, 0.2, start=[1.0, 3.0, 0.0], seed=0)
    view, obs = ctl.views[0]
    assert isinstance(view, SensorView)
    ref = World.from_map("task1").reset([1.0, 3.0, 0.0], seed=0)
    np.testing.assert_array_equal(view.scan.ranges, ref.scan.ranges)
    np.testing.assert_array_equal(view.odom.pose, ref.odom.pose)
    np.testing.assert_array_equal(view.goal, world.goal)
    assert view.t == 0.0 and view.control_dt == 0.05 and view.radius == pytest.approx(0.177)
    assert not hasattr(view, "pose") and not hasattr(view, "collided")
    env = gg.NavEnv("task1")
    gym_obs, _ = env.reset(seed=0, options={"start": (1.0, 3.0, 0.0)})
    assert obs.keys() == gym_obs.keys()
    for k in obs:
        np.testing.assert_array_equal(obs[k], gym_obs[k])


class Raises(GoToGoal):
    name = "flaky"

    def command(self, obs):
        if self.steps == 3:
            raise ZeroDivisionError("my bug")
        return super().command(obs)


class BadReset(GoToGoal):
    name = "bad_reset"

    def reset(self, view, obs):
        raise KeyError("no such thing")


class Garbage:
    """No `name`: the error names its class."""

    def reset(self, view, obs):
        pass

    def command(self, obs):
        return "fast"


def test_an_exception_in_it_is_a_clear_error_naming_it():
    world = World.from_map("task1")
    # The fourth command (t = 0.15 s) raises.
    msg = r"controller `flaky`: command\(\) at t = 0\.15 s raised ZeroDivisionError: my bug"
    with pytest.raises(errors.ControllerError, match=msg) as e:
        run_episode(world, Raises(), 5.0, seed=0)
    assert isinstance(e.value.__cause__, ZeroDivisionError)
    with pytest.raises(errors.ControllerError, match=r"controller `bad_reset`: reset\(\).*KeyError"):
        run_episode(world, BadReset(), 5.0, seed=0)
    with pytest.raises(errors.ControllerError, match=r"controller `Garbage`: command\(\) at t = 0\.00 s raised DTypeError"):
        run_episode(world, Garbage(), 5.0, seed=0)
    with pytest.raises(TypeError, match=r"reset\(view, obs\) and command\(obs\)"):
        run_episode(world, object(), 5.0, seed=0)
    # The world is usable afterwards.
    assert run_episode(world, GoToGoal(), 1.0, seed=0)["outcome"] == "timed_out"


class Peeks(GoToGoal):
    """Reads the ground truth from the world it drives: refused, not a deadlock."""

    def __init__(self, world):
        super().__init__()
        self.world = world

    def command(self, obs):
        return self.world.pose[:2]


def test_a_controller_using_its_world_is_refused_not_deadlocked():
    world = World.from_map("task1")
    with pytest.raises(errors.ControllerError, match=r"controller `go_to_goal`: command\(\).*in use by run_episode"):
        run_episode(world, Peeks(world), 5.0, seed=0)
    assert world.time >= 0.0  # usable again


def test_it_acts_in_the_gym_env_through_the_agent():
    env = gg.NavEnv("task1")
    obs, _ = env.reset(seed=2)
    ctl = GoToGoal()
    agent = gg.ControllerAgent(ctl, env)
    a = agent.act(obs)
    want = GoToGoal()
    want.reset(*ctl.views[0])
    np.testing.assert_allclose(a, np.array(want.command(obs), dtype=np.float32))
    with pytest.raises(errors.ControllerError, match="flaky"):
        agent = gg.ControllerAgent(Raises(), env)
        for _ in range(4):
            agent.act(obs)
