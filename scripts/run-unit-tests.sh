#!/usr/bin/env bash
# Run every CMocka test binary given; print each one's summary; fail if any fails.
#   usage: run-unit-tests.sh [--runner "qemu-ppc"] BIN...
set -uo pipefail
runner=""
if [ "${1:-}" = "--runner" ]; then runner=$2; shift 2; fi
failed=0; total=0; bins=0
for t in "$@"; do
    bins=$((bins + 1))
    log=$(mktemp)
    # shellcheck disable=SC2086
    $runner "$t" >"$log" 2>&1
    rc=$?
    n=$(grep -E '^\[==========\] .* test\(s\) run\.' "$log" | tail -1 | sed -E 's/.* ([0-9]+) test\(s\) run\./\1/')
    total=$((total + ${n:-0}))
    if [ $rc -ne 0 ]; then
        failed=$((failed + 1))
        cat "$log"
        echo "FAIL: $t (exit $rc)"
    else
        grep -E '^\[  PASSED  \]' "$log" | sed "s|^|$(basename "$t"): |"
    fi
    rm -f "$log"
done
echo "cmocka: $bins test programs, $total tests, $failed programs failed${runner:+ (under $runner)}"
[ $failed -eq 0 ]
