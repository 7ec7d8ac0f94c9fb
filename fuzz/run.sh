#!/usr/bin/env bash
# Fuzzes one target for SECONDS with AFL++, then minimises what it found
# into fuzz/corpus/TARGET (the committed corpus the replay test runs).
#   fuzz/run.sh TARGET SECONDS        (after `cargo afl build --release` in fuzz/)
# Runs one fuzzer at a time, niced: the machine is shared. AFL++'s output
# stays in $FUZZ_OUT/TARGET (default /tmp/gmrnav-fuzz/TARGET): fuzzer_stats,
# plot_data, and crashes/ and hangs/ with the inputs that failed.
set -euo pipefail
cd "$(dirname "$0")"
target=$1
secs=$2
out=${FUZZ_OUT:-/tmp/gmrnav-fuzz}/$target
bin=target/release/$target
[ -x "$bin" ] || { echo "no $bin: run 'cargo afl build --release' in fuzz/ first" >&2; exit 2; }
export AFL_SKIP_CPUFREQ=1 AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES=1 AFL_NO_UI=1
dict=()
[ -f "dict/$target.dict" ] && dict=(-x "dict/$target.dict")
rm -rf "$out"
mkdir -p "$(dirname "$out")"
# Inputs above 1 MiB are not the loaders' realistic size and slow AFL++ down.
nice -n 10 cargo afl fuzz -i "corpus/$target" -o "$out" -V "$secs" "${dict[@]}" "$bin" \
    > "$out.log" 2>&1 || { tail -30 "$out.log" >&2; exit 1; }
grep -E '^(execs_done|execs_per_sec|run_time|corpus_count|edges_found|total_edges|bitmap_cvg|saved_crashes|saved_hangs)\b' \
    "$out/default/fuzzer_stats"
# Minimise the queue (it holds the seeds too) into the committed corpus.
min="$out.min"
rm -rf "$min"
nice -n 10 cargo afl cmin -i "$out/default/queue" -o "$min" -- "$bin" > "$out.cmin.log" 2>&1 \
    || { tail -30 "$out.cmin.log" >&2; exit 1; }
# Reproducers of fixed crashes (crash-*, hang-*) stay whatever cmin thinks.
kept="$out.kept"
rm -rf "$kept"
mkdir -p "$kept"
find "corpus/$target" -maxdepth 1 \( -name 'crash-*' -o -name 'hang-*' \) -exec cp {} "$kept/" \;
rm -rf "corpus/$target"
mkdir -p "corpus/$target"
cp -a "$kept/." "corpus/$target/"
for f in "$min"/*; do
    # AFL++'s queue names (id:000012,src:...,op:havoc) hold colons; keep the id.
    name=$(basename "$f" | sed -E 's/.*,orig:(.+)$/\1/; s/^id:([0-9]+),.*/\1/')
    cp "$f" "corpus/$target/$name"
done
echo "corpus/$target: $(ls "corpus/$target" | wc -l) files, $(du -sk "corpus/$target" | cut -f1) KB"
ls "$out/default/crashes" "$out/default/hangs" 2>/dev/null | grep -v README || true
