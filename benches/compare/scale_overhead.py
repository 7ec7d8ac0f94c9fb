"""gmrnav.scale: the same evaluation on the local rayon path and on Ray.

    python benches/compare/scale_overhead.py --runs 1000 [--controller paper] [--batch-size 25]

Records 10 demonstrations on task1 and trains a model into --work (once),
then runs `scale.evaluate(..., cases=["in_region"], runs=N,
controllers=[CONTROLLER])` with backend="local", then on a local Ray
cluster of --cpus CPUs, and prints the wall times, `ray.init`'s, and whether
the two reports are equal (they must be).
"""

from __future__ import annotations

import argparse
import pathlib
import time

from gmrnav import scale
from gmrnav.control import train_policy


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--controller", default="paper")
    ap.add_argument("--batch-size", type=int, default=scale.DEFAULT_BATCH_SIZE)
    ap.add_argument("--cpus", type=int, default=2)
    ap.add_argument("--work", type=pathlib.Path, default=pathlib.Path("/tmp/gmrnav_scale_bench"))
    a = ap.parse_args()
    model = a.work / "model.json"
    if not model.exists():
        scale.record_demos("task1", 10, seed=0, out=a.work, vary_goal=0.0, vary_obstacle=0.0)
        train_policy(a.work, model, seed=0)
    kw = dict(cases=["in_region"], runs=a.runs, controllers=[a.controller], batch_size=a.batch_size)
    reports = {}
    for backend in ("local", "ray"):
        extra = ""
        if backend == "ray":
            import ray

            t0 = time.perf_counter()
            ray.init(num_cpus=a.cpus, include_dashboard=False, log_to_driver=False)
            extra = f"  (ray.init {time.perf_counter() - t0:.2f} s)"
        t0 = time.perf_counter()
        reports[backend] = scale.evaluate(model, "task1", backend=backend, **kw)
        st = reports[backend]["cases"][0]["controllers"][0]
        print(f"{backend:<6} {time.perf_counter() - t0:8.2f} s  {st['successes']}/{st['runs']} reached{extra}")
    print("reports equal:", reports["local"] == reports["ray"])


if __name__ == "__main__":
    main()
