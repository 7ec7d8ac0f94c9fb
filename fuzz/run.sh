#!/usr/bin/env bash
# Fuzzes one target for SECONDS with AFL++, then minimises what it found
# into fuzz/corpus/TARGET (the committed corpus the replay test runs).
#   fuzz/run.sh TARGET SECONDS [BUDGET_BYTES]   (after `cargo afl build --release` in fuzz/)
# Runs one fuzzer at a time, niced: the machine is shared. AFL++'s output
# stays in $FUZZ_OUT/TARGET (default /tmp/gmrnav-fuzz/TARGET): fuzzer_stats,
# plot_data, and crashes/ and hangs/ with the inputs that failed.
set -euo pipefail
cd "$(dirname "$0")"
target=$1
secs=$2
budget=${3:-250000}
out=${FUZZ_OUT:-/tmp/gmrnav-fuzz}/$target
bin=target/release/$target
[ -x "$bin" ] || { echo "no $bin: run 'cargo afl build --release' in fuzz/ first" >&2; exit 2; }
export AFL_SKIP_CPUFREQ=1 AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES=1 AFL_NO_UI=1
dict=()
[ -f "dict/$target.dict" ] && dict=(-x "dict/$target.dict")
rm -rf "$out"
mkdir -p "$(dirname "$out")"
if [ "$secs" -gt 0 ]; then
    nice -n 10 cargo afl fuzz -i "corpus/$target" -o "$out" -V "$secs" "${dict[@]}" "$bin" \
        > "$out.log" 2>&1 || { tail -30 "$out.log" >&2; exit 1; }
    grep -E '^(execs_done|execs_per_sec|run_time|corpus_count|edges_found|total_edges|bitmap_cvg|saved_crashes|saved_hangs)\b' \
        "$out/default/fuzzer_stats"
    queue=$out/default/queue
else
    # SECONDS = 0: only re-minimise the committed corpus (e.g. after a fix).
    queue=$out.queue
    mkdir -p "$queue"
    cp corpus/"$target"/* "$queue/"
fi
# AFL++'s own afl-cmin (the awk one shipped with cargo-afl's AFL++ build):
# `cargo afl cmin` runs afl-cmin.py, which here found "0 unique tuples" for
# the persistent-mode targets and kept nothing.
afl_bin=$(dirname "$(find ~/.local/share/afl.rs -path '*afl/bin/afl-cmin.awk' | sort | tail -1)")
min="$out.min"
rm -rf "$min"
AFL_PATH=$afl_bin PATH=$afl_bin:$PATH nice -n 10 "$afl_bin/afl-cmin.awk" -i "$queue" -o "$min" -- "$bin" \
    > "$out.cmin.log" 2>&1 || { tail -30 "$out.cmin.log" >&2; exit 1; }
tail -2 "$out.cmin.log"
# Then at most BUDGET bytes of it, the most edges per byte first.
small="$out.small"
rm -rf "$small"
AFL_PATH=$afl_bin nice -n 10 python3 budget.py "$min" "$small" "$bin" "$budget"
# Reproducers of fixed crashes (crash-*, hang-*) stay whatever cmin thinks.
kept="$out.kept"
rm -rf "$kept"
mkdir -p "$kept"
find "corpus/$target" -maxdepth 1 \( -name 'crash-*' -o -name 'hang-*' \) -exec cp {} "$kept/" \;
rm -rf "corpus/$target"
mkdir -p "corpus/$target"
cp -a "$kept/." "corpus/$target/"
for f in "$small"/*; do
    # AFL++'s queue names (id:000012,src:...,op:havoc) hold colons; keep the
    # seed's own name, or the id.
    name=$(basename "$f" | sed -E 's/.*,orig:(.+)$/\1/; s/^id:([0-9]+),.*/\1/')
    cp "$f" "corpus/$target/$name"
done
echo "corpus/$target: $(ls "corpus/$target" | wc -l) files, $(du -sk --apparent-size "corpus/$target" | cut -f1) KB"
ls "$out/default/crashes" "$out/default/hangs" 2>/dev/null | grep -v README || true
