#!/usr/bin/env python3
"""EM time per iteration, gmrnav vs scikit-learn, side by side.

    pip install scikit-learn==1.9.1 numpy==2.4.6 threadpoolctl
    python benches/compare/em_vs_sklearn.py [--n 100000 --d 8 --k 10 --iters 10 --repeats 3]

Both fit the same data from the same initial mixture (weights, means,
covariances; scikit-learn gets the precisions) with tol = 0, and both are
timed the same way: per iteration = (t(1 + iters) − t(1)) / iters, best of
`repeats`, so set-up, validation and scikit-learn's final labelling E-step
cancel out. scikit-learn runs twice, in subprocesses: with the environment
as it is, and with OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE unset (on some
processors this machine sets them, which slows current numpy); the BLAS
kernel each run used is printed (threadpoolctl). gmrnav runs
`cargo run --release -p gmrnav-benches --example em_time`.
"""

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]

SKLEARN_CHILD = r"""
import json, sys, time, warnings
import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.mixture import GaussianMixture
from threadpoolctl import threadpool_info
data_path, init_path, iters, repeats = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
init = json.load(open(init_path))
d = init["n_features"]
x = np.fromfile(data_path, dtype="<f8").reshape(-1, d)
covs = np.array(init["covariances"])
def run(m):
    g = GaussianMixture(n_components=init["n_components"], covariance_type="full", tol=0.0,
                        reg_covar=1e-6, max_iter=m, init_params="random",
                        weights_init=np.array(init["weights"]), means_init=np.array(init["means"]),
                        precisions_init=np.linalg.inv(covs))
    t = time.perf_counter()
    g.fit(x)
    return time.perf_counter() - t, g
warnings.simplefilter("ignore", ConvergenceWarning)
t1 = min(run(1)[0] for _ in range(repeats))
tn = min(run(1 + iters)[0] for _ in range(repeats))
g = run(1 + iters)[1]
blas = [(i.get("internal_api"), i.get("architecture"), i.get("num_threads")) for i in threadpool_info()]
print(json.dumps({"impl": "sklearn", "fit_1_iter_s": t1, "per_iter_s": (tn - t1) / iters,
                  "lower_bound": float(g.lower_bound_), "blas": blas,
                  "OPENBLAS_CORETYPE": __import__("os").environ.get("OPENBLAS_CORETYPE")}))
"""


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--d", type=int, default=8)
    ap.add_argument("--k", type=int, default=10)
    ap.add_argument("--iters", type=int, default=10)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()

    rng = np.random.default_rng(a.seed)
    centers = 3.0 * rng.normal(size=(a.k, a.d))
    x = centers[np.arange(a.n) % a.k] + rng.normal(size=(a.n, a.d))
    init = {
        "format": "gmrnav-gmm",
        "version": 1,
        "covariance_type": "full",
        "n_components": a.k,
        "n_features": a.d,
        "weights": [1.0 / a.k] * a.k,
        "means": (centers + 0.5 * rng.normal(size=centers.shape)).tolist(),
        "covariances": [np.eye(a.d).tolist()] * a.k,
    }
    with tempfile.TemporaryDirectory() as tmp:
        data_path = os.path.join(tmp, "data.bin")
        init_path = os.path.join(tmp, "init.json")
        x.astype("<f8").tofile(data_path)
        with open(init_path, "w") as f:
            json.dump(init, f)
        args = [data_path, init_path, str(a.iters), str(a.repeats)]

        results = {}
        ours = subprocess.run(
            ["cargo", "run", "--quiet", "--release", "-p", "gmrnav-benches", "--example", "em_time", "--", *args],
            cwd=ROOT, check=True, capture_output=True, text=True,
        )
        results["gmrnav"] = json.loads(ours.stdout.strip().splitlines()[-1])
        env_unset = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")}
        for label, env in [("sklearn (env as is)", dict(os.environ)), ("sklearn (OPENBLAS_* unset)", env_unset)]:
            out = subprocess.run([sys.executable, "-c", SKLEARN_CHILD, *args], env=env,
                                 check=True, capture_output=True, text=True)
            results[label] = json.loads(out.stdout.strip().splitlines()[-1])

    ours_t = results["gmrnav"]["per_iter_s"]
    print(f"EM per iteration at (N, D, K) = ({a.n}, {a.d}, {a.k}), full covariances, "
          f"{a.iters} iterations, best of {a.repeats}")
    print(f"{'implementation':30s} {'ms/iter':>10s} {'ratio':>8s}  lower bound after {1 + a.iters} iterations")
    for label, r in results.items():
        t = r["per_iter_s"]
        print(f"{label:30s} {1e3 * t:10.3f} {t / ours_t:8.1f}x  {r['lower_bound']:.12f}")
        if "blas" in r:
            print(f"{'':30s} BLAS: {r['blas']}  OPENBLAS_CORETYPE={r['OPENBLAS_CORETYPE']}")
    print(f"{'':30s} gmrnav rayon threads: {results['gmrnav']['threads']}")
    print(json.dumps(results))


if __name__ == "__main__":
    main()
