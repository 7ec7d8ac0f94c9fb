"""The simulator from Python: scans, walls, recording."""

from __future__ import annotations

import math

import numpy as np
import pytest
from mcap.reader import make_reader

from gmrnav.sim import World, read_run


def test_scan_matches_known_wall_distance(room_json):
    world = World.from_json(room_json)
    obs = world.reset(pose=[2.0, 2.0, 0.0])
    scan = obs.scan
    assert scan.ranges.shape == (len(scan),)
    angles = scan.angle_min + scan.angle_increment * np.arange(len(scan))
    np.testing.assert_allclose(scan.angles, angles)
    # Facing the wall x = 5 from x = 2: a beam at angle a meets it at 3 / cos(a),
    # unless it reaches a side wall (y = 0 or 4) first.
    expected = np.minimum(3.0 / np.cos(angles), 2.0 / np.abs(np.sin(angles) + 1e-300))
    expected = np.where(expected <= scan.range_max, expected, np.inf)
    np.testing.assert_allclose(scan.ranges, expected, rtol=1e-9)
    mid = len(scan) // 2
    assert scan.ranges[mid] == pytest.approx(3.0 / math.cos(angles[mid]), rel=1e-9)
    np.testing.assert_allclose(obs.closest_point, [5.0, 2.0], atol=3.0 * abs(scan.angle_increment))
    np.testing.assert_array_equal(obs.pose, [2.0, 2.0, 0.0])
    assert world.distance_to_obstacles([2.0, 2.0]) == pytest.approx(2.0)


def test_driving_into_a_wall_collides_and_stops(room_json):
    world = World.from_json(room_json)
    world.reset(pose=[3.5, 2.0, 0.0])
    hit = None
    for i in range(200):
        obs = world.step(0.5, 0.0)
        if obs.collided:
            hit = obs
            break
    assert hit is not None, "the robot never touched the wall at x = 5"
    assert hit.contact_count >= 1
    # The body stops at the wall: its centre is one radius from it.
    for _ in range(20):
        obs = world.step(0.5, 0.0)
    assert obs.pose[0] <= 5.0 - world.robot_radius + 1e-3
    assert obs.pose[0] > 5.0 - world.robot_radius - 0.05
    assert obs.odom.twist.shape == (2,)


def test_recorded_file_reads_back(tmp_path, room_json):
    world = World.from_json(room_json)
    obs = [world.reset(pose=[1.0, 2.0, 0.0], seed=3)]
    path = tmp_path / "run.mcap"
    world.record(path)
    assert world.recording
    cmds = [(0.2 + 0.01 * i, 0.3 * math.sin(i / 5)) for i in range(30)]
    for v, w in cmds:
        obs.append(world.step(v, w))
    out = world.finish_recording()
    assert str(out) == str(path) and path.exists() and not world.recording
    run = read_run(path)
    assert len(run) == 30 and run.map_name == "room"
    np.testing.assert_array_equal(run.t, [o.t for o in obs[:30]])
    np.testing.assert_array_equal(run.pose, np.array([o.pose for o in obs[:30]]))
    np.testing.assert_array_equal(run.cmd, np.array(cmds))
    np.testing.assert_array_equal(run.odom_pose[-1], obs[29].odom.pose)
    np.testing.assert_array_equal(run.ranges[-1], obs[29].scan.ranges)
    np.testing.assert_array_equal(run.goal, [4.0, 2.0])
    seen = [o.closest_point is not None for o in obs[:30]]
    np.testing.assert_array_equal(run.has_closest_point, seen)
    assert not seen[0] and seen[-1]  # the far wall (4 m) comes into range
    np.testing.assert_array_equal(run.closest_point[-1], obs[29].closest_point)
    assert np.isnan(run.closest_point[0]).all()
    # The file is a valid MCAP for an independent reader.
    with open(path, "rb") as f:
        topics = {ch.topic for ch in make_reader(f).get_summary().channels.values()}
    assert topics, "no channels in the recording"


def test_builtin_maps_and_determinism():
    a = World.from_map("task1")
    b = World.from_map("task1")
    oa, ob = a.reset(seed=5), b.reset(seed=5)
    np.testing.assert_array_equal(oa.pose, ob.pose)
    for _ in range(40):
        oa, ob = a.step(0.4, 0.2), b.step(0.4, 0.2)
    np.testing.assert_array_equal(oa.pose, ob.pose)
    np.testing.assert_array_equal(oa.scan.ranges, ob.scan.ranges)
    assert a.map_name == "task1" and a.goal.shape == (2,)
    assert World.from_map("task2", sensor="lidar360").observation.scan is not None
