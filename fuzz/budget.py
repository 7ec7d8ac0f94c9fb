#!/usr/bin/env python3
"""Keeps a size-bounded subset of a minimised corpus, losing as few edges as
possible: the seeds, then greedy set cover on AFL++'s edge maps (afl-showmap -e), each
step taking the file with the most new edges per byte, until the budget is
spent. Prints the edges kept out of the edges the whole corpus reaches.

    budget.py MIN_DIR OUT_DIR BINARY BUDGET_BYTES
"""
import os
import shutil
import subprocess
import sys
import tempfile

src, out, binary, budget = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
showmap = shutil.which("afl-showmap") or os.path.join(os.environ["AFL_PATH"], "afl-showmap")
files = sorted(f for f in os.listdir(src) if os.path.isfile(os.path.join(src, f)))
edges = {}
with tempfile.TemporaryDirectory() as tmp:
    trace = os.path.join(tmp, "trace")
    for f in files:
        path = os.path.join(src, f)
        with open(path, "rb") as stdin:
            subprocess.run([showmap, "-q", "-e", "-t", "2000", "-o", trace, "--", binary],
                           stdin=stdin, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with open(trace) as t:
            edges[f] = {line.split(":")[0] for line in t if line.strip()}
size = {f: os.path.getsize(os.path.join(src, f)) for f in files}
every = set().union(*edges.values()) if edges else set()
# The real files the fuzzer started from are always kept: the replay test
# then loads a real model, map, index and recording, not only mutants.
kept = [f for f in files if ",orig:" in f]
covered = set().union(*(edges[f] for f in kept)) if kept else set()
used = sum(size[f] for f in kept)
left = set(files) - set(kept)
while left:
    best = max(left, key=lambda f: (len(edges[f] - covered) / max(size[f], 1), -size[f]))
    gain = len(edges[best] - covered)
    left.discard(best)
    if gain == 0:
        break
    if used + size[best] > budget:
        continue
    kept.append(best)
    covered |= edges[best]
    used += size[best]
os.makedirs(out, exist_ok=True)
for f in kept:
    shutil.copy(os.path.join(src, f), os.path.join(out, f))
print(f"kept {len(kept)} of {len(files)} files, {used} bytes, "
      f"{len(covered)} of {len(every)} edges of the minimised corpus")
