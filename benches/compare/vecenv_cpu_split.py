#!/usr/bin/env python3
"""Where a vector env's time goes: the world step against Gymnasium's
Python, per environment step, in CPU time (issue 12's bound).

    python benches/compare/vecenv_cpu_split.py [--n 64] [--steps 400]

Steps `gymnasium.make_vec("gmrnav/Task1-v0", num_envs=N, ...)` as
`vecenv_vs_gymnasium.py` does (the same seeded uniform actions, reset with
seed 0, 5 warm-up steps, best of 3) in three modes: gmrnav's VectorEnv on
one thread and on two, and SyncVectorEnv. For each it prints wall and CPU
time (`time.process_time`, all threads) per environment step.

VectorEnv on one thread does nothing but step the worlds and write the
arrays, so its CPU per env-step is the world step S; SyncVectorEnv's is
S + P, P being Gymnasium's Python per env-step. On c cores no vectoriser
beats Sync by more than (S + P) / (S / c); the script prints that bound.
"""

from __future__ import annotations

import argparse
import time

import gymnasium
import numpy as np

import gmrnav.gym  # noqa: F401  (registers the ids)


def per_env_step(mode, n, steps, **kwargs):
    env = gymnasium.make_vec("gmrnav/Task1-v0", num_envs=n, vectorization_mode=mode, sensor="kinect", **kwargs)
    try:
        rng = np.random.default_rng(0)
        space = env.single_action_space
        actions = rng.uniform(space.low, space.high, size=(steps + 5, n, 2)).astype(np.float32)
        best = (float("inf"), 0.0)
        for _ in range(3):
            env.reset(seed=0)
            for a in actions[:5]:
                env.step(a)
            t, c = time.perf_counter(), time.process_time()
            for a in actions[5:]:
                env.step(a)
            w, cpu = time.perf_counter() - t, time.process_time() - c
            if w < best[0]:
                best = (w, cpu)
        w, cpu = best
        return w / steps / n * 1e6, cpu / steps / n * 1e6
    finally:
        env.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=64)
    ap.add_argument("--steps", type=int, default=400)
    a = ap.parse_args()
    rows = {
        "VectorEnv, 1 thread": per_env_step("vector_entry_point", a.n, a.steps, num_threads=1),
        "VectorEnv, 2 threads": per_env_step("vector_entry_point", a.n, a.steps, num_threads=2),
        "SyncVectorEnv": per_env_step("sync", a.n, a.steps),
    }
    print(f"N = {a.n}, {a.steps} steps, best of 3; per environment step:")
    for name, (w, cpu) in rows.items():
        print(f"  {name:<22} wall {w:6.2f} us   CPU {cpu:6.2f} us")
    s = rows["VectorEnv, 1 thread"][1]
    p = rows["SyncVectorEnv"][1] - s
    print(f"world step S = {s:.1f} us, Gymnasium's Python P = {p:.1f} us per env-step")
    print(f"bound on 2 cores: VectorEnv / Sync <= (S + P) / (S / 2) = {(s + p) / (s / 2):.2f}x")
    print(f"measured: {rows['SyncVectorEnv'][0] / rows['VectorEnv, 2 threads'][0]:.2f}x")


if __name__ == "__main__":
    main()
