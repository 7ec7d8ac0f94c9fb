"""gmrnav.gym: the Gymnasium environment and the Rust-batched vector env."""

from __future__ import annotations

import json
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import gmrnav.gym as gg
from gmrnav import errors
from gmrnav.control import Demonstrator, run_episode
from gmrnav.sim import World, read_run

from conftest import ROOM

# check_env's advice that cannot apply: the action is in the robot's units
# (the issue asks for [v, omega] within its limits) and odometry has no bound.
ADVICE = [
    r".*recommend using a symmetric and normalized space.*",
    r".*Box observation space (minimum|maximum) value is -?infinity.*",
]


@pytest.fixture
def room_path(tmp_path):
    path = tmp_path / "room_map.json"
    path.write_text(json.dumps(ROOM))
    return str(path)


def checked(env):
    with warnings.catch_warnings():
        for m in ADVICE:
            warnings.filterwarnings("ignore", message=m, category=UserWarning)
        check_env(env)


def rollout(env, seed, actions):
    obs, info = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append((obs, r, term, trunc))
        if term or trunc:
            break
    return out


def same(a, b):
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            same(a[k], b[k])
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            same(x, y)
    else:
        np.testing.assert_array_equal(a, b)


def test_registered_ids_make_checked_envs(tmp_path):
    env = gymnasium.make("gmrnav/Task1-v0")
    checked(env.unwrapped)
    assert gymnasium.make("gmrnav/Task2-v0").unwrapped.map_name == "task2"
    assert gymnasium.make("gmrnav/Map-v0", map="corridor").unwrapped.map_name == "corridor"
    path = tmp_path / "room.json"
    path.write_text(json.dumps(ROOM))
    room = gymnasium.make("gmrnav/Map-v0", map=str(path), render_mode="rgb_array")
    checked(room.unwrapped)
    with pytest.raises(errors.ParameterError, match="built-in map name"):
        gymnasium.make("gmrnav/Map-v0", map="nowhere")


def test_spaces_follow_the_robot_and_sensor(room_path):
    env = gg.NavEnv("task1")
    np.testing.assert_allclose(env.action_space.high, [0.7, np.pi], rtol=1e-6)
    np.testing.assert_array_equal(env.action_space.low, -env.action_space.high)
    scan = env.observation_space["scan"]
    assert scan.shape == (640,) and scan.high[0] == np.float32(4.0) and scan.low[0] == 0.0
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    # Facing the far corner of the 5 m x 4 m room: the middle beams see
    # nothing within 4 m, and read range_max, never inf.
    room = gg.NavEnv(room_path)
    obs, _ = room.reset(options={"start": (0.5, 0.5, np.arctan2(3.5, 4.5))})
    assert np.isfinite(obs["scan"]).all() and obs["scan"][320] == np.float32(4.0)
    lidar = gg.NavEnv("task1", sensor="lidar360")
    assert lidar.observation_space["scan"].shape == (360,)


def test_reset_draws_the_start_world_reset_draws_and_is_deterministic():
    env = gg.NavEnv("task1")
    for seed in (0, 7):
        _, info = env.reset(seed=seed)
        np.testing.assert_array_equal(info["pose"], World.from_map("task1").reset(seed=seed).pose)
    actions = [np.array([0.4, 0.3 * np.sin(k / 5)], np.float32) for k in range(60)]
    a = rollout(env, 11, actions)
    b = rollout(gg.NavEnv("task1", scan_noise=False), 11, actions)
    same(a, b)
    c = rollout(env, 12, actions)
    assert not np.array_equal(a[0]["odom_pose"], c[0]["odom_pose"])
    # Unseeded resets continue the stream: the same episodes after the same seed.
    env.reset(seed=5)
    second = env.reset()[1]["pose"]
    env.reset(seed=5)
    np.testing.assert_array_equal(env.reset()[1]["pose"], second)
    obs, info = env.reset(seed=0, options={"start": (1.0, 3.0, 0.5)})
    np.testing.assert_array_equal(info["pose"], [1.0, 3.0, 0.5])
    np.testing.assert_allclose(obs["odom_pose"], [1.0, 3.0, 0.5], rtol=1e-6)
    with pytest.raises(errors.ParameterError, match="start"):
        env.reset(options={"goal": 1})


def test_observation_is_the_sensor_side():
    env = gg.NavEnv("task1")
    obs, info = env.reset(seed=0, options={"start": (1.0, 3.0, np.pi / 2)})
    # Goal (6, 3) seen from (1, 3) facing +y: 5 m to the right.
    np.testing.assert_allclose(obs["goal"], [0.0, -5.0], atol=1e-5)
    world = World.from_map("task1")
    ref = world.reset([1.0, 3.0, np.pi / 2], seed=0).scan
    r = ref.ranges
    want = np.where(np.isposinf(r), ref.range_max, np.where(np.isneginf(r), 0.0, r))
    np.testing.assert_array_equal(obs["scan"], want.astype(np.float32))


def test_reward_terms_and_episode_end(room_path):
    # Driving straight at the room's goal: progress sums to the distance gained.
    env = gg.NavEnv(room_path, reward_time=0.0, reward_goal=0.0, max_time=2.0)
    env.reset(seed=0)
    d0 = env.unwrapped._state.info()["goal_distance"]
    total, steps = 0.0, 0
    while True:
        _, r, term, trunc, info = env.step([0.5, 0.0])
        total, steps = total + r, steps + 1
        if term or trunc:
            break
    assert trunc and not term and steps == 40 and info["t"] == pytest.approx(2.0)
    assert total == pytest.approx(d0 - info["goal_distance"], abs=1e-9)
    # A time cost of 1 per second costs dt = 0.05 per step at rest.
    env = gg.NavEnv(room_path, reward_time=1.0)
    env.reset(seed=0)
    assert env.step([0.0, 0.0])[1] == pytest.approx(-0.05, abs=1e-12)
    # Into the wall behind the start: a collision penalty and the end.
    hit = gg.NavEnv(room_path, reward_collision=-7.0, reward_time=0.0)
    hit.reset(seed=0, options={"start": (0.4, 2.0, np.pi)})
    for _ in range(100):
        _, r, term, trunc, info = hit.step([0.5, 0.0])
        if term:
            break
    assert term and info["collided"] and r < -6.0
    with pytest.raises(errors.ParameterError, match="reset"):
        hit.step([0.0, 0.0])
    go_on = gg.NavEnv(room_path, terminate_on_collision=False, max_time=3.0)
    go_on.reset(seed=0, options={"start": (0.4, 2.0, np.pi)})
    ends = [go_on.step([0.5, 0.0])[2:4] for _ in range(60)]
    assert not any(t for t, _ in ends) and ends[-1][1]
    assert go_on.unwrapped._state.info()["contact_count"] >= 1


def test_demonstrator_acts_in_the_env_as_in_run_episode():
    env = gymnasium.make("gmrnav/Task1-v0")
    obs, info = env.reset(seed=1)
    agent = gg.ControllerAgent(Demonstrator(), env)
    world = World.from_map("task1")
    ep = run_episode(world, Demonstrator(world), 60.0, seed=1)
    first = agent.act(obs)
    np.testing.assert_allclose(first, ep["cmd"][0], rtol=1e-6)
    for _ in range(2000):
        obs, r, term, trunc, info = env.step(agent.act(obs))
        if term or trunc:
            break
    assert term and info["reached"] and info["contact_count"] == 0


def test_render_and_record(tmp_path):
    env = gg.NavEnv("task1", render_mode="rgb_array", record_dir=tmp_path)
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (320, 480, 3) and img.dtype == np.uint8
    blue = (img[..., 2] == 200) & (img[..., 0] == 40)
    assert blue.sum() > 100  # the robot's disc, 0.177 m at 64 px/m
    assert (img == 90).all(axis=2).sum() > 1000  # walls and obstacles
    for _ in range(10):
        env.step([0.3, 0.0])
    env.reset()
    env.close()
    files = sorted(p.name for p in tmp_path.iterdir())
    assert files == ["episode_00000.mcap", "episode_00001.mcap"]
    run = read_run(tmp_path / "episode_00000.mcap")
    assert len(run) == 11 and run.cmd[0, 0] == 0.3
    assert gg.NavEnv("task1").render() is None


def test_make_vec_returns_the_rust_vector_env():
    v = gymnasium.make_vec("gmrnav/Task1-v0", num_envs=4, vectorization_mode="vector_entry_point")
    assert isinstance(v, gg.VectorEnv) and v.num_envs == 4
    obs, _ = v.reset(seed=0)
    assert v.observation_space.contains(obs)
    assert v.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP
    with pytest.raises(errors.ShapeError, match=r"\(4, 2\)"):
        v.step(np.zeros((3, 2)))


def test_vector_env_equals_sync_vector_env_with_next_step_autoreset():
    # A 1 s limit ends each episode after 20 steps, so the run crosses autoresets.
    kw = dict(max_time=1.0)
    n, steps = 3, 45
    rng = np.random.default_rng(0)
    actions = rng.uniform([-0.2, -1.0], [0.7, 1.0], size=(steps, n, 2)).astype(np.float32)
    sync = gymnasium.vector.SyncVectorEnv([lambda: gg.NavEnv("task1", **kw) for _ in range(n)])
    ours = gg.VectorEnv(n, "task1", **kw)
    same(sync.reset(seed=4)[0], ours.reset(seed=4)[0])
    ends = 0
    for a in actions:
        s = sync.step(a)
        o = ours.step(a)
        same(s[:4], o[:4])
        ends += int(o[3].sum())
    assert ends == 2 * n


def test_vector_env_is_bit_identical_for_any_thread_count():
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, size=(30, 6, 2)) * [0.7, 3.0]
    runs = []
    for threads in (1, 2):
        v = gg.VectorEnv(6, "task2", num_threads=threads, max_time=0.8, scan_noise=True, odom_slip=0.05)
        assert v.num_threads == threads
        out = [v.reset(seed=9)[0]]
        out += [v.step(a)[:4] for a in actions]
        runs.append(out)
    same(runs[0][0], runs[1][0])
    for a, b in zip(runs[0][1:], runs[1][1:]):
        same(a, b)
