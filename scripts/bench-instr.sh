#!/usr/bin/env bash
# Instruction counts under callgrind (deterministic, unlike the timings of a shared machine).
#
#   bench-instr.sh --replay BIN --lunar LUNAR.hdarec --gantry GANTRY.hdarec [--out DIR] [--frames N]
#                  [BENCH_BIN...]
#
# 1. The replay of recorded frames (bench/bench_replay.c --instr, recordings of `python -m sil
#    record`): callgrind collects only inside each library call and dumps each call on its own;
#    bench/cg_calls.py reads the dumps and prints
#      bench push_frame_instr_mean|p99|max <n> instr   (LUNAR: the 30 Hz lunar stream)
#      bench push_frame_instr_max_gantry <n> instr     (GANTRY)
#      bench finish_dem_instr <n> instr, bench run_haa_instr <n> instr   (LUNAR)
#      bench push_frame_instr_mean|p99|max_parts4, push_frame_instr_total_mean_parts4,
#        push_frame_instr_serial_mean_parts4, push_frame_instr_max_gantry_parts4   (the frames split
#        over 4 parts, bench_replay --parts 4: each frame's critical path, all parts' instructions,
#        the serial part)
#      bench finish_dem_instr_parts4 <n> instr   (LUNAR: the DEM finish split over 4 parts, its
#        critical path: the serial steps + the slowest part of each round)
#      bench run_haa_instr_parts4 <n> instr   (LUNAR: hda_run_haa in the 4-part replay; it runs on one
#        core, so this equals run_haa_instr until the HAA is split)
#      bench ctx_bytes <n> B
#    and writes DIR/<recording>.instr.csv (per frame: instructions of push_frame and of its stage
#    functions) and DIR/<recording>.stages.txt (the costliest functions under each call).
#    --frames N (make: BENCH_FRAMES=N): replay only the first N frames of each recording.
# 2. Each other BENCH_BIN (bench_haa) in its short mode (any argument): for each function of
#    interest in its profile, the inclusive instructions per call, `bench <name>_instr <n> instr`
#    (run_step1 / run_step4: one hda_haa_run at step 1 / 4 on the synthetic DEM; hda_haa_run).
set -euo pipefail
command -v valgrind >/dev/null || { echo "bench-instr: valgrind not installed (scripts/setup.sh --bench)" >&2; exit 1; }
here=$(cd "$(dirname "$0")/.." && pwd)
replay= lunar= gantry= outdir=out/bench frames=
bins=()
while [ $# -gt 0 ]; do
    case "$1" in
        --replay) replay=$2; shift 2 ;;
        --lunar) lunar=$2; shift 2 ;;
        --gantry) gantry=$2; shift 2 ;;
        --out) outdir=$2; shift 2 ;;
        --frames) frames=$2; shift 2 ;;
        *) bins+=("$1"); shift ;;
    esac
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$outdir"
py=python3

# one replay under callgrind: $1 recording, $2 suffix, $3 names to keep (comma-separated, empty = all),
# $4 parts the frames are split over (bench_replay --parts; the figures are then the critical path)
replay_instr() {
    local rec=$1 suffix=$2 only=$3 parts=${4:-1} name d t0 t1
    name=$(basename "$rec" .hdarec)
    if [ "$parts" -gt 1 ]; then
        name="$name.parts$parts"
    fi
    d="$tmp/$name"
    mkdir -p "$d"
    t0=$(date +%s)
    valgrind --tool=callgrind --collect-atstart=no --compress-strings=no --compress-pos=no \
        --callgrind-out-file="$d/cg.out" "$replay" --instr --parts "$parts" ${frames:+--frames "$frames"} "$rec" \
        >"$d/stdout" 2>"$d/log" ||
        { cat "$d/log" >&2; echo "bench-instr: replay of $rec failed" >&2; exit 1; }
    t1=$(date +%s)
    echo "bench-instr: $name: callgrind replay $((t1 - t0)) s" >&2
    grep -h '^bench_replay:' "$d/log" >&2 || true
    "$py" "$here/bench/cg_calls.py" --suffix "$suffix" --only "$only" --csv "$outdir/$name.instr.csv" \
        --stages "$outdir/$name.stages.txt" --src "$here" "$d"/cg.out.* ||
        { echo "bench-instr: parsing the dumps of $rec failed" >&2; exit 1; }
    cp "$d/stdout" "$tmp/$name.ctx"
}

if [ -n "$replay" ]; then
    [ -n "$lunar" ] && [ -n "$gantry" ] || { echo "bench-instr: --replay needs --lunar and --gantry" >&2; exit 1; }
    replay_instr "$lunar" "" "push_frame_instr_mean,push_frame_instr_p99,push_frame_instr_max,finish_dem_instr,run_haa_instr"
    replay_instr "$gantry" "_gantry" "push_frame_instr_max"
    # the same frames split over 4 parts (a GR740's cores): the critical path of each frame
    replay_instr "$lunar" "_parts4" \
        "push_frame_instr_mean,push_frame_instr_p99,push_frame_instr_max,push_frame_instr_total_mean,push_frame_instr_serial_mean,finish_dem_instr,run_haa_instr" 4
    replay_instr "$gantry" "_gantry_parts4" "push_frame_instr_max" 4
    grep -h '^bench ctx_bytes ' "$tmp/$(basename "$lunar" .hdarec).ctx"
fi

FUNCS="run_step1:haa_run_step1 run_step4:haa_run_step4 hda_haa_run:haa_run"
for b in "${bins[@]}"; do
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
