"""GMR query time, gmrnav vs the Python `gmr` package, side by side.

Runs the `gmr_time` example (release build) which times our single and
batched queries on the benchmark model (D=9, K=10, 1 input) and prints the
model, the 1000 queries, our predicted means and the timings as JSON. Then
builds the same model in `gmr` and times

  * ``gmr.GMM.predict([0], X)`` on the 1000 queries at once (mean only; gmr's
    fastest path, vectorised over queries),
  * ``gmr.GMM.predict([0], x)`` one query at a time (mean only),
  * ``gmr.GMM.condition([0], x).to_mvn()`` one query at a time (mean and
    covariance, what our single query returns),

against our single query (mean and covariance), our batch (mean and
covariance) and our mean-only batch (``Gmr::predict_mean_batch``, what
``GMM.predict`` computes),

checks that the means agree, and prints per-query times and speed-ups.

Requirements: ``pip install gmr numpy`` (the project venv has them).
Run from the repository root:

    python benches/compare/gmr_vs_gmr.py   (pip install -r py/requirements-dev.txt) [--json saved_output.json]
"""

import argparse
import json
import os
import subprocess
import sys
import time

try:
    import numpy as np
    import gmr
except ImportError as exc:  # pragma: no cover - environment problem
    sys.exit(f"missing module ({exc}): pip install gmr numpy")


def rust_results(path):
    if path:
        with open(path) as f:
            return json.load(f)
    cmd = ["cargo", "run", "--quiet", "--release", "-p", "gmrnav-benches", "--example", "gmr_time"]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def best_per_query(fn, n_queries, repeats):
    """Minimum over `repeats` runs of fn() time, divided by n_queries, in ns."""
    fn()
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best / n_queries * 1e9


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="use saved gmr_time output instead of running cargo")
    args = ap.parse_args()
    r = rust_results(args.json)

    model = gmr.GMM(n_components=r["k"], priors=np.array(r["weights"]),
                    means=np.array(r["means"]), covariances=np.array(r["covariances"]))
    x = np.array(r["queries"])[:, None]
    inp = np.array(r["input"])
    n = len(x)

    ref = model.predict(inp, x)
    ours = np.array(r["pred_means"])
    rel = np.max(np.abs(ours - ref)) / np.max(np.abs(ref))
    rel_only = np.max(np.abs(np.array(r["pred_means_only"]) - ref)) / np.max(np.abs(ref))
    mvn = model.condition(inp, x[0]).to_mvn()
    cov_rel = np.max(np.abs(np.array(r["pred_cov_first"]).reshape(mvn.covariance.shape, order="F")
                            - mvn.covariance)) / np.max(np.abs(mvn.covariance))

    batch_ns = best_per_query(lambda: model.predict(inp, x), n, 20)
    few = x[:200]
    single_ns = best_per_query(lambda: [model.predict(inp, q[None, :]) for q in few], len(few), 5)
    cond_ns = best_per_query(lambda: [model.condition(inp, q).to_mvn() for q in few], len(few), 5)

    ns = r["ns_per_query"]
    ours_single = ns["single_with_cov"]["min"]
    ours_single_d = ns["single_with_cov_and_derivative"]["min"]
    ours_batch = ns["batch_with_cov"]["min"]
    ours_mean_batch = ns["batch_mean_only"]["min"]
    ours_cpu = r.get("cpu_ns_per_query", {}).get("single_with_cov")
    rows = [
        ("gmr GMM.predict, 1000 queries batched (mean only)", batch_ns),
        ("gmr GMM.predict, one query per call (mean only)", single_ns),
        ("gmr GMM.condition(...).to_mvn(), one query (mean+cov)", cond_ns),
        ("gmrnav Gmr::predict_into, one query (mean+cov)", ours_single),
        ("gmrnav Gmr::predict_into, one query (mean+cov+dmean)", ours_single_d),
        (f"gmrnav Gmr::predict_batch, 1000 queries ({r['threads']} threads, mean+cov)", ours_batch),
        (f"gmrnav Gmr::predict_mean_batch, 1000 queries ({r['threads']} threads, mean only)",
         ours_mean_batch),
    ]
    if ours_cpu is not None:
        rows.append(("gmrnav Gmr::predict_into, one query, thread CPU time (mean+cov)", ours_cpu))
    print(f"GMR D={r['d']} K={r['k']} 1 input, {n} queries; machine: {os.cpu_count()} cpus, "
          f"load average {os.getloadavg()[0]:.1f}")
    print("times are the minimum over repeated rounds of wall time unless marked CPU time")
    print(f"agreement with gmr: mean max rel err {rel:.2e} (mean-only batch {rel_only:.2e}), "
          f"covariance (query 0) {cov_rel:.2e}")
    print(f"{'':66s} {'ns/query':>12s}")
    for name, v in rows:
        print(f"{name:66s} {v:12.1f}")
    print()
    print(f"speed-up, our single query (with cov) vs gmr batched predict (mean only): {batch_ns / ours_single:8.1f}x")
    print(f"speed-up, our single query (with cov) vs gmr single predict (mean only):  {single_ns / ours_single:8.1f}x")
    print(f"speed-up, our batch (with cov) vs gmr batched predict (mean only):        {batch_ns / ours_batch:8.1f}x")
    print(f"speed-up, our single query vs gmr condition().to_mvn() (both mean+cov):   {cond_ns / ours_single:8.1f}x")
    print(f"speed-up, our mean-only batch vs gmr batched predict (both mean only):    {batch_ns / ours_mean_batch:8.1f}x")
    if max(rel, rel_only) > 1e-9:
        sys.exit(f"means disagree with gmr (relative error {max(rel, rel_only):.2e})")


if __name__ == "__main__":
    main()
