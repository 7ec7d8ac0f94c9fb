"""Heavy calls run without the GIL: another Python thread keeps running
while they do, threads may call them at the same time and get exactly the
sequential results (no deadlock, no shared state)."""

from __future__ import annotations

import math
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Callable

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


# How long a probed call should last: its middle half (75 ms at least, if a
# rerun is twice as fast) then outlasts scheduling delays of milliseconds.
_CALL_S = 0.3


def _ticks_in_middle(call: Callable[[], object]) -> tuple[float, int]:
    """Runs `call` here while a second Python thread wakes every millisecond
    and notes the time. Returns the call's duration and how many notes fall
    in the middle half of it.

    A thread needs the GIL to run any Python code, so while `call` holds the
    GIL the second thread cannot note anything: at most it slips in just
    before or after the call, which the middle half leaves out. This is a
    yes/no observation, not a speed-up, so it does not depend on how many
    cores are free: a loaded machine delays the wake-ups by milliseconds,
    the middle half lasts far longer (see `_CALL_S`)."""
    notes: list[float] = []
    stop = threading.Event()

    def note() -> None:
        while not stop.is_set():
            notes.append(time.perf_counter())
            time.sleep(1e-3)

    probe = threading.Thread(target=note)
    probe.start()
    while not notes:
        time.sleep(1e-3)
    t0 = time.perf_counter()
    call()
    t1 = time.perf_counter()
    stop.set()
    probe.join()
    quarter = (t1 - t0) / 4
    return t1 - t0, sum(t0 + quarter <= t <= t1 - quarter for t in notes)


def _long_enough(make: Callable[[int], Callable[[], object]]) -> Callable[[], object]:
    """`make(scale)` for a `scale` whose call lasts at least `_CALL_S`; each
    try scales by what the last one lacked (x2 to x16)."""
    scale = 1
    while True:
        call = make(scale)
        t0 = time.perf_counter()
        call()
        took = time.perf_counter() - t0
        if took >= _CALL_S or scale >= 1 << 10:
            return call
        scale *= min(16, max(2, math.ceil(1.5 * _CALL_S / took)))


def _assert_gil_released(call: Callable[[], object]) -> None:
    duration, ticks = _ticks_in_middle(call)
    assert duration >= _CALL_S / 2, f"the call took only {duration:.3f} s: too short to observe"
    assert ticks > 0, f"no Python thread ran during a {duration:.2f} s call: the GIL was held"


def test_probe_sees_a_call_that_holds_the_gil():
    # Summing a range runs in C with the GIL held throughout (no bytecode,
    # so no switch), so this is what `_assert_gil_released` must reject.
    duration, ticks = _ticks_in_middle(_long_enough(lambda s: lambda: sum(range(1_000_000 * s))))
    assert duration >= _CALL_S / 2, f"the call took only {duration:.3f} s: too short to observe"
    assert ticks == 0, f"{ticks} notes while the GIL was held: the probe cannot tell"


def test_fit_and_episode_release_the_gil():
    # One call through each binding module that does heavy work: gmm.rs
    # (EM) and control.rs (an episode steps sim2d's world).
    def fit(scale: int):
        x = mixture_data(n_per=2000 * scale)
        return lambda: gmrnav.GaussianMixture(3, tol=0.0, max_iter=50, random_state=0).fit(x)

    _assert_gil_released(_long_enough(fit))

    def episode(scale: int):
        # An episode lasts some 40 ms; finer physics makes it longer.
        world = World.from_map("task2", physics_hz=100.0 * scale)
        demonstrator = Demonstrator(world)
        return lambda: run_episode(world, demonstrator, 60.0, seed=0)

    _assert_gil_released(_long_enough(episode))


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
