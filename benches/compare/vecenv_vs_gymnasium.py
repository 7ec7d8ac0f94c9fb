#!/usr/bin/env python3
"""gmrnav.gym.VectorEnv side by side with Gymnasium's SyncVectorEnv and
AsyncVectorEnv over the single env, in one run.

    maturin build --release -m py/Cargo.toml && pip install target/wheels/*.whl gymnasium
    python benches/compare/vecenv_vs_gymnasium.py [--sizes 1 16 64] [--steps 40] [--repeats 3]

For each N: the three vector envs are made with `gymnasium.make_vec(
"gmrnav/Task1-v0", num_envs=N, vectorization_mode=...)` ("vector_entry_point"
is gmrnav's; "sync" and "async" wrap N `gymnasium.make` envs, each with
Gymnasium's default wrappers), reset with seed 0, stepped 5 times to warm
up, then `--steps` times with the same uniformly random actions from the
action space (seeded), so every env crosses collisions and autoresets alike.
The figure is environment steps per second (N x steps / wall time), the
best of `--repeats`. The ratios are against SyncVectorEnv. Printed as a
table and as one JSON line.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import gymnasium
import numpy as np

import gmrnav.gym  # noqa: F401  (registers the ids)

MODES = ("vector_entry_point", "sync", "async")
LABEL = {"vector_entry_point": "gmrnav VectorEnv", "sync": "SyncVectorEnv", "async": "AsyncVectorEnv"}


def steps_per_second(env_id, mode, n, steps, repeats, seed, kwargs):
    env = gymnasium.make_vec(env_id, num_envs=n, vectorization_mode=mode, **kwargs)
    try:
        rng = np.random.default_rng(seed)
        space = env.single_action_space
        actions = rng.uniform(space.low, space.high, size=(steps + 5, n, 2)).astype(np.float32)
        best = float("inf")
        for _ in range(repeats):
            env.reset(seed=seed)
            for a in actions[:5]:
                env.step(a)
            t = time.perf_counter()
            for a in actions[5:]:
                env.step(a)
            best = min(best, time.perf_counter() - t)
        return n * steps / best
    finally:
        env.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", default="gmrnav/Task1-v0")
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 16, 64])
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sensor", default="kinect", choices=["kinect", "lidar360"])
    a = ap.parse_args()
    kwargs = {"sensor": a.sensor}
    rows = []
    for n in a.sizes:
        row = {"n": n}
        for mode in MODES:
            row[mode] = steps_per_second(a.env, mode, n, a.steps, a.repeats, a.seed, kwargs)
        rows.append(row)
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    print(f"{a.env}, sensor {a.sensor}, {a.steps} steps x best of {a.repeats}, {cores} cores")
    head = f"{'N':>4} | " + " | ".join(f"{LABEL[m]:>16}" for m in MODES) + " | vs Sync | vs Async"
    print(head)
    print("-" * len(head))
    for r in rows:
        cells = " | ".join(f"{r[m]:>12.0f} /s " for m in MODES)
        vs_sync = r["vector_entry_point"] / r["sync"]
        vs_async = r["vector_entry_point"] / r["async"]
        print(f"{r['n']:>4} | {cells} | {vs_sync:>6.1f}x | {vs_async:>7.1f}x")
    print(json.dumps({"env": a.env, "sensor": a.sensor, "cores": cores, "steps": a.steps, "rows": rows}))


if __name__ == "__main__":
    main()
