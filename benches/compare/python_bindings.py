#!/usr/bin/env python3
"""The Python package side by side with scikit-learn, gmr and the Rust code.

    pip install ./py            # or a wheel built with `maturin build --release`
    python benches/compare/python_bindings.py [--profile release] [--n 20000 --d 4 --k 5]

Three figures, measured in one run on the same data:

1. `fit`: EM time per iteration, gmrnav.GaussianMixture vs
   sklearn.mixture.GaussianMixture from the same initial mixture with
   tol = 0, per iteration = (t(1 + iters) - t(1)) / iters, best of repeats
   (set-up and validation cancel out), and the same quantity from the Rust
   example `em_time` on the same data (binding overhead of a batched call).
2. `regress` over 1000 queries on the GMR benchmark model (D = 9, K = 10,
   one input) vs gmr.GMM.predict, and vs the Rust example `gmr_time`'s
   batch (binding overhead; it must stay under 2x). The predicted means are
   checked against Rust's and gmr's.
3. The ratios, printed as a table and as one JSON line.

The Rust examples are built with `--profile PROFILE`; for a fair overhead
figure install the wheel built with the same profile (`maturin build
--profile PROFILE`).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import tempfile
import time
import warnings

import numpy as np

import gmrnav

ROOT = pathlib.Path(__file__).resolve().parents[2]


def best(f, repeats):
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return min(ts)


def cargo_example(profile, name, *args):
    out = subprocess.run(
        ["cargo", "run", "--quiet", "--profile", profile, "-p", "gmrnav-benches", "--example", name, "--", *args],
        cwd=ROOT, check=True, capture_output=True, text=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def bench_fit(a, tmp):
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.mixture import GaussianMixture as SkGMM

    rng = np.random.default_rng(a.seed)
    centers = 3.0 * rng.normal(size=(a.k, a.d))
    x = centers[np.arange(a.n) % a.k] + rng.normal(size=(a.n, a.d))
    w0 = np.full(a.k, 1.0 / a.k)
    m0 = centers + 0.5 * rng.normal(size=centers.shape)
    c0 = np.array([np.eye(a.d)] * a.k)

    def ours(m):
        return gmrnav.GaussianMixture(a.k, tol=0.0, max_iter=m, weights_init=w0, means_init=m0,
                                      covariances_init=c0).fit(x)

    def sk(m):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            return SkGMM(a.k, tol=0.0, max_iter=m, weights_init=w0, means_init=m0,
                         precisions_init=np.linalg.inv(c0)).fit(x)

    res = {}
    for label, f in [("gmrnav (Python)", ours), ("scikit-learn", sk)]:
        t1 = best(lambda: f(1), a.repeats)
        tn = best(lambda: f(1 + a.iters), a.repeats)
        res[label] = {"per_iter_s": (tn - t1) / a.iters, "fit_1_iter_s": t1,
                      "lower_bound": float(f(1 + a.iters).lower_bound_)}
    data_path, init_path = os.path.join(tmp, "data.bin"), os.path.join(tmp, "init.json")
    x.astype("<f8").tofile(data_path)
    gmrnav.GaussianMixture.from_params(w0, m0, c0).save(init_path)
    r = cargo_example(a.profile, "em_time", data_path, init_path, str(a.iters), str(a.repeats))
    res["gmrnav (Rust)"] = {"per_iter_s": r["per_iter_s"], "fit_1_iter_s": r["fit_1_iter_s"],
                            "lower_bound": r["lower_bound"]}
    return res


def bench_regress(a):
    from gmr import GMM

    r = cargo_example(a.profile, "gmr_time")
    w, m, c = np.array(r["weights"]), np.array(r["means"]), np.array(r["covariances"])
    q = np.array(r["queries"]).reshape(-1, 1)
    n = len(q)
    ours = gmrnav.GaussianMixture.from_params(w, m, c)
    ref = GMM(n_components=len(w), priors=w, means=m, covariances=c)
    mean, cov = ours.regress(q, [0])
    np.testing.assert_allclose(mean, np.array(r["pred_means"]), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(mean, ref.predict(np.array([0]), q), rtol=1e-9, atol=1e-9)
    rounds = max(a.repeats, 20)
    t_cov = best(lambda: ours.regress(q, [0]), rounds)
    t_mean = best(lambda: ours.regress(q, [0], return_cov=False), rounds)
    t_gmr = best(lambda: ref.predict(np.array([0]), q), max(3, rounds // 4))
    return {
        "n_queries": n,
        "gmrnav (Python) regress, mean+cov": t_cov / n * 1e9,
        "gmrnav (Python) regress, mean only": t_mean / n * 1e9,
        "gmr GMM.predict (mean only)": t_gmr / n * 1e9,
        "gmrnav (Rust) predict_batch, mean+cov": r["ns_per_query"]["batch_with_cov"]["min"],
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default="release")
    ap.add_argument("--n", type=int, default=20_000)
    ap.add_argument("--d", type=int, default=4)
    ap.add_argument("--k", type=int, default=5)
    ap.add_argument("--iters", type=int, default=10)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        fit = bench_fit(a, tmp)
    reg = bench_regress(a)

    print(f"fit: EM per iteration, (N, D, K) = ({a.n}, {a.d}, {a.k}), full, {a.iters} iterations, "
          f"best of {a.repeats}, Rust examples built with --profile {a.profile}")
    base = fit["gmrnav (Rust)"]["per_iter_s"]
    for label, r in fit.items():
        print(f"  {label:28s} {1e3 * r['per_iter_s']:9.3f} ms/iter  {r['per_iter_s'] / base:6.2f}x Rust"
              f"  lower bound {r['lower_bound']:.12f}")
    print(f"regress: {reg['n_queries']} queries, D = 9, K = 10, 1 input (ns per query)")
    rust = reg["gmrnav (Rust) predict_batch, mean+cov"]
    for label, v in reg.items():
        if label != "n_queries":
            print(f"  {label:40s} {v:10.1f} ns  {v / rust:6.2f}x Rust batch")
    overhead = {
        "fit": fit["gmrnav (Python)"]["per_iter_s"] / base,
        "fit_1_iter_total": fit["gmrnav (Python)"]["fit_1_iter_s"] / fit["gmrnav (Rust)"]["fit_1_iter_s"],
        "regress_1000": reg["gmrnav (Python) regress, mean+cov"] / rust,
    }
    print("binding overhead (Python / Rust, batched calls; target < 2x): "
          + ", ".join(f"{k} {v:.2f}x" for k, v in overhead.items()))
    print(json.dumps({"fit": fit, "regress_ns_per_query": reg, "overhead": overhead}))


if __name__ == "__main__":
    main()
