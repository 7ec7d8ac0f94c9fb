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

against our fast batch path (``Gmr::predict_batch_into``: mean and
covariance, and means only, into the caller's buffers; on 2 threads and on
one), our exact batch (``Gmr::predict_batch``), our mean-only batch
(``Gmr::predict_mean_batch``, what ``GMM.predict`` computes) and our single
query (mean and covariance),

checks that the means and the covariance agree, and prints per-query times.
The headline ratios are against gmr's *batched* ``GMM.predict`` (how anyone
calls it over many queries); the one-query-per-call ratio is a footnote.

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
    fast = r["fast_ns_per_query"]
    fast_rel = np.max(np.abs(np.array(r["pred_means_fast"]) - ref)) / np.max(np.abs(ref))
    fast_cov_rel = np.max(np.abs(np.array(r["pred_cov_first_fast"]).reshape(mvn.covariance.shape)
                                 - mvn.covariance)) / np.max(np.abs(mvn.covariance))
    t = r["threads"]
    rows = [
        ("gmr GMM.predict, 1000 queries batched (mean only)", batch_ns),
        (f"gmrnav predict_batch_into, 1000 queries ({t} threads, mean+cov)",
         fast["batch_with_cov"]["median"]),
        ("gmrnav predict_batch_into, 1000 queries (1 thread, mean+cov)",
         fast["batch_with_cov_1thread"]["median"]),
        (f"gmrnav predict_batch_into, 1000 queries ({t} threads, mean only)",
         fast["batch_mean_only"]["median"]),
        ("gmrnav predict_batch_into, 1000 queries (1 thread, mean only)",
         fast["batch_mean_only_1thread"]["median"]),
        (f"gmrnav predict_mean_batch, 1000 queries ({t} threads, mean only)",
         ns["batch_mean_only"]["median"]),
        (f"gmrnav predict_batch (exact path), 1000 queries ({t} threads, mean+cov)",
         ns["batch_with_cov"]["median"]),
        ("gmrnav predict_into, one query (mean+cov)", ns["single_with_cov"]["median"]),
        ("gmrnav predict_into, one query (mean+cov+dmean)",
         ns["single_with_cov_and_derivative"]["median"]),
        ("gmr GMM.predict, one query per call (mean only)", single_ns),
        ("gmr GMM.condition(...).to_mvn(), one query (mean+cov)", cond_ns),
    ]
    print(f"GMR D={r['d']} K={r['k']} 1 input, {n} queries; machine: {os.cpu_count()} cpus, "
          f"load average {os.getloadavg()[0]:.1f}")
    print("gmr: best of 20 rounds; gmrnav: median of 60 rounds (min in the JSON), wall time")
    print(f"agreement with gmr: mean max rel err {rel:.2e} (exact batch), {fast_rel:.2e} (fast batch), "
          f"{rel_only:.2e} (mean-only batch); covariance of query 0 {cov_rel:.2e} (exact), "
          f"{fast_cov_rel:.2e} (fast)")
    print(f"{'':72s} {'ns/query':>10s} {'vs gmr batched':>15s}")
    for name, v in rows:
        print(f"{name:72s} {v:10.1f} {batch_ns / v:14.1f}x")
    print()
    print(f"HEADLINE vs gmr batched GMM.predict (mean only): our fast batch with covariance "
          f"{batch_ns / fast['batch_with_cov']['median']:.1f}x faster, our fast mean-only batch "
          f"{batch_ns / fast['batch_mean_only']['median']:.1f}x faster")
    print(f"footnote: vs gmr called one query per call, our fast batch with covariance is "
          f"{single_ns / fast['batch_with_cov']['median']:.0f}x faster and our single query "
          f"{single_ns / ns['single_with_cov']['median']:.0f}x; vs gmr condition().to_mvn() per "
          f"query (both mean+cov) {cond_ns / fast['batch_with_cov']['median']:.0f}x")
    rel = max(rel, fast_rel)
    cov_rel = max(cov_rel, fast_cov_rel)
    if cov_rel > 1e-9:
        sys.exit(f"covariance disagrees with gmr (relative error {cov_rel:.2e})")
    if max(rel, rel_only) > 1e-9:
        sys.exit(f"means disagree with gmr (relative error {max(rel, rel_only):.2e})")


if __name__ == "__main__":
    main()
