"""Heavy calls run without the GIL: threads may call them at the same time
and get exactly the sequential results (no deadlock, no shared state)."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
from conftest import mixture_data

import gmrnav
from gmrnav.control import Demonstrator, run_episode
from gmrnav.sim import World


def _fit(seed):
    return gmrnav.GaussianMixture(3, random_state=seed).fit(mixture_data(seed=seed)).means_


def _episode(seed):
    world = World.from_map("task2")
    return run_episode(world, Demonstrator(world), 20.0, seed=seed)["pose"]


def test_parallel_calls_equal_sequential_ones():
    seeds = [0, 1, 2, 3]
    seq_fit = [_fit(s) for s in seeds]
    seq_ep = [_episode(s) for s in seeds[:2]]
    with ThreadPoolExecutor(4) as pool:
        par_fit = list(pool.map(_fit, seeds))
        par_ep = list(pool.map(_episode, seeds[:2]))
    for a, b in zip(seq_fit, par_fit):
        np.testing.assert_array_equal(a, b)
    for a, b in zip(seq_ep, par_ep):
        np.testing.assert_array_equal(a, b)


def test_one_world_shared_by_threads_stays_consistent():
    world = World.from_map("task1")
    world.reset(seed=0)
    with ThreadPoolExecutor(4) as pool:
        list(pool.map(lambda _: world.step(0.2, 0.0), range(40)))
    # 40 steps of 0.05 s happened, one at a time.
    assert abs(world.time - 2.0) < 1e-9
