#!/usr/bin/env bash
# Instruction counts of the benchmarks under callgrind (deterministic, unlike
# the timings of a shared machine). Each bench runs in its short mode (any
# argument) and for each function of interest found in its profile prints
#   bench <name>_instr <inclusive instructions per call> instr
#   usage: bench-instr.sh BENCH_BIN...
# Functions: run_step1 / run_step4 (bench_haa: one hda_haa_run at step 1 / 4),
# hda_haa_run, hda_push_frame, hda_finish_dem.
set -euo pipefail
command -v valgrind >/dev/null || { echo "bench-instr: valgrind not installed" >&2; exit 1; }
FUNCS="run_step1:haa_run_step1 run_step4:haa_run_step4 hda_haa_run:haa_run hda_push_frame:push_frame hda_finish_dem:finish_dem"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for b in "$@"; do
    name=$(basename "$b")
    out="$tmp/$name.cg"
    valgrind --tool=callgrind --callgrind-out-file="$out" "$b" short >"$tmp/$name.log" 2>&1 ||
        { cat "$tmp/$name.log" >&2; echo "bench-instr: $name failed" >&2; exit 1; }
    # caller tree: "< caller (Nx)" lines then "* file:func" with the inclusive cost
    callgrind_annotate --tree=caller --inclusive=yes --threshold=100 "$out" 2>/dev/null >"$tmp/$name.txt"
    for pair in $FUNCS; do
        fn=${pair%%:*}
        label=${pair##*:}
        awk -v fn="$fn" -v label="$label" '
            /^ *[0-9,]+ .*< / { c = $0; sub(/.*\(/, "", c); sub(/x\).*/, "", c); calls += c; next }
            /^ *[0-9,]+ .*\* / {
                f = $0; sub(/ \[.*/, "", f); sub(/.*:/, "", f)
                if (f == fn && calls > 0) { v = $1; gsub(",", "", v); tot += v; n += calls }
                calls = 0; next
            }
            /^$/ { calls = 0 }
            END { if (n > 0) printf "bench %s_instr %.0f instr\n", label, tot / n }
        ' "$tmp/$name.txt"
    done
done
