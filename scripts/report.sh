#!/usr/bin/env bash
# make report: flight-readiness report of the flight library and hda_fsw.
#   1. static memory: size(1) of every object of libhda.a and of hda_fsw, sizeof of the
#      context and its parts, the largest static objects of hda_fsw;
#   2. worst-case stack of hda_fsw from -fstack-usage + -fcallgraph-info=su (build/stack):
#      FAILS on any recursion in the call graph or a worst case above STACK_LIMIT (64 KiB);
#   3. cppcheck on fsw/ (FAILS on any finding);
#   4. clang-tidy on fsw/src (FAILS on any finding; checks in TIDY_CHECKS below);
#   5. line and branch coverage of fsw/src from the unit tests, the fuzz corpus replay and
#      pytest, built with --coverage in build/cov (gcovr; FAILS under COV_MIN_LINES %).
# Output: build/report/report.txt (+ build/report/coverage/index.html). REPORT_SKIP="cov tidy"
# skips sections (for quick runs).
set -uo pipefail
cd "$(dirname "$0")/.."
out=build/report
mkdir -p "$out"
txt=$out/report.txt
: >"$txt"
STACK_LIMIT=${STACK_LIMIT:-65536}
COV_MIN_LINES=${COV_MIN_LINES:-90}
skip=" ${REPORT_SKIP:-} "
fail=0
say() { echo "$@" | tee -a "$txt"; }
section() { say ""; say "== $*"; }
run() { "$@" 2>&1 | tee -a "$txt"; return "${PIPESTATUS[0]}"; }
need_apt() { # command package
    command -v "$1" >/dev/null 2>&1 && return 0
    echo "report: apt-get install $2"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$2" >/dev/null 2>&1 || {
        apt-get update -qq >/dev/null 2>&1; DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$2" >/dev/null; }
}

say "hda flight-readiness report ($(git rev-parse --short HEAD 2>/dev/null), $(date -u +%Y-%m-%dT%H:%MZ), $(gcc --version | head -1))"

# ------------------------------------------------------------------ 1. memory
section "1. static memory (default capacities, build/host, -O2)"
make -s --no-print-directory lib app >/dev/null || { say "report: build failed"; exit 1; }
say "size(1) of every object of libhda.a (bytes):"
run size -t build/host/libhda.a | sed 's|(ex build/host/libhda.a)||'
say ""
say "size(1) of the flight application:"
run size build/host/hda_fsw
say ""
say "largest static objects of hda_fsw (nm -S, bytes):"
nm -S --size-sort build/host/hda_fsw | awk '$3 ~ /^[bBdD]$/' | tail -6 | while read -r _ sz ty name; do
    printf '%12d  %s %s\n' "$((16#$sz))" "$ty" "$name"; done | tee -a "$txt"
cat >"$out/sizes.c" <<'C'
#include <stdio.h>
#include "hda/hda.h"
int main(void)
{
    printf("%-28s %12zu\n", "sizeof(hda_ctx_t)", sizeof(hda_ctx_t));
    printf("%-28s %12zu\n", "  hda_sensor_t sensor", sizeof(hda_sensor_t));
    printf("%-28s %12zu\n", "  hda_sr_t sr", sizeof(hda_sr_t));
    printf("%-28s %12zu\n", "  hda_reg_t reg", sizeof(hda_reg_t));
    printf("%-28s %12zu\n", "  hda_haa_work_t haa", sizeof(hda_haa_work_t));
    printf("%-28s %12zu\n", "  class_map + safe_map", 2u * (size_t)HDA_DEM_MAX_CELLS);
    printf("%-28s %12zu\n", "sizeof(hda_config_t)", sizeof(hda_config_t));
    printf("%-28s %12zu\n", "sizeof(hda_frame_result_t)", sizeof(hda_frame_result_t));
    printf("%-28s %12zu\n", "sizeof(hda_haa_result_t)", sizeof(hda_haa_result_t));
    printf("capacities: FPA %dx%d, DEM %dx%d, HAA radius %d cells, %d sites\n", HDA_FPA_MAX_COLS, HDA_FPA_MAX_ROWS,
           HDA_DEM_MAX_COLS, HDA_DEM_MAX_ROWS, HDA_HAA_MAX_RADIUS_CELLS, HDA_MAX_SITES);
    return 0;
}
C
gcc -std=c99 -Ifsw/include "$out/sizes.c" -o "$out/sizes" && run "$out/sizes"

# ------------------------------------------------------------------ 2. stack
section "2. worst-case stack of hda_fsw (gcc -O2 -fstack-usage -fcallgraph-info=su, build/stack)"
rm -rf build/stack
if make -s --no-print-directory O=build/stack CFLAGS="-O2 -g -fstack-usage -fcallgraph-info=su" lib app >/dev/null; then
    run python3 scripts/stack_report.py --limit "$STACK_LIMIT" $(find build/stack -name '*.ci' | sort) || fail=1
else
    say "report: stack build failed"; fail=1
fi

# ------------------------------------------------------------------ 3. cppcheck
section "3. cppcheck on fsw/"
need_apt cppcheck cppcheck
# Suppressed, with reasons:
#  - variableScope: declarations at the top of the block are the code's style;
#  - badBitmaskCheck in fsw.c: HDA_VERSION_MAJOR << 16 | HDA_VERSION_MINOR with a major of 0.
CPPCHECK_SUPP="--suppress=missingIncludeSystem --suppress=variableScope --suppress=badBitmaskCheck:fsw/src/app/fsw.c"
say "$(cppcheck --version): --enable=warning,style,performance,portability --std=c99 $CPPCHECK_SUPP"
if cpp_out=$(cppcheck --quiet --std=c99 --enable=warning,style,performance,portability --inline-suppr \
        $CPPCHECK_SUPP --error-exitcode=1 -Ifsw/include -Ifsw/src fsw 2>&1) && [ -z "$cpp_out" ]; then
    say "cppcheck: clean ($(find fsw -name '*.[ch]' | wc -l) files)"
else
    say "$cpp_out"; say "cppcheck: FINDINGS"; fail=1
fi

# ------------------------------------------------------------------ 4. clang-tidy
# bugprone-*, cert-*, clang-analyzer-*, minus checks that only restate the coding style:
#  - bugprone-easily-swappable-parameters: (rows, cols), (x, y) pairs are the API's shape;
#  - clang-analyzer-security.insecureAPI.DeprecatedOrUnsafeBufferHandling: memcpy/memset
#    with computed sizes are the C99 way (Annex K *_s functions are not available);
#  - cert-err33-c: unchecked fprintf/snprintf in the port layer's diagnostics;
#  - bugprone-reserved-identifier / cert-dcl37-c / cert-dcl51-cpp: the port layer defines
#    the feature macro _POSIX_C_SOURCE, which is what it is for;
#  - bugprone-implicit-widening-of-multiplication-result: products of the capacities and of
#    configured sizes, compile-time checked to fit 32 bits (hda_limits.h), then used as size_t;
#  - bugprone-branch-clone: lookup switches (format -> bytes, map -> bytes) with equal values.
TIDY_CHECKS='-*,bugprone-*,cert-*,clang-analyzer-*,-bugprone-easily-swappable-parameters,-clang-analyzer-security.insecureAPI.DeprecatedOrUnsafeBufferHandling,-cert-err33-c,-bugprone-reserved-identifier,-cert-dcl37-c,-cert-dcl51-cpp,-bugprone-implicit-widening-of-multiplication-result,-bugprone-branch-clone'
# Justified findings (file:line: check), each a false positive explained here:
#  - planes.c add_rows_fast: the analyzer cannot relate span (2 m + 1) to w->m, so it takes
#    slot[span - 1 - k] as possibly unset; haa_planes sets slot[0 .. span-1] before each call.
TIDY_JUSTIFIED='fsw/src/haa/planes.c:[0-9]+:[0-9]+: (warning|error): Array subscript is undefined \[clang-analyzer-core.uninitialized.ArraySubscript'
if [[ "$skip" != *" tidy "* ]]; then
    section "4. clang-tidy on fsw/src"
    need_apt clang-tidy clang-tidy
    say "$(clang-tidy --version | grep -i version | head -1); checks: $TIDY_CHECKS"
    tidy_fail=0
    for f in $(find fsw/src -name '*.c' | sort); do
        t_out=$(clang-tidy --quiet --checks="$TIDY_CHECKS" --warnings-as-errors='*' "$f" -- -std=c99 \
                -Ifsw/include -Ifsw/src 2>&1 | grep -v '^[0-9]* warnings\? generated\.$')
        rc=$?
        if echo "$t_out" | grep -E 'warning:|error:' | grep -qvE "$TIDY_JUSTIFIED"; then
            echo "$t_out" | tee -a "$txt"; tidy_fail=1
        elif echo "$t_out" | grep -qE "$TIDY_JUSTIFIED"; then
            echo "$t_out" | grep -E "$TIDY_JUSTIFIED" | sed 's/^/justified (see report.sh): /' | tee -a "$txt"
        fi
    done
    if [ $tidy_fail -eq 0 ]; then say "clang-tidy: clean ($(find fsw/src -name '*.c' | wc -l) files)"; else say "clang-tidy: FINDINGS"; fail=1; fi
fi

# ------------------------------------------------------------------ 5. coverage
if [[ "$skip" != *" cov "* ]]; then
    section "5. coverage of fsw/src (gcc -O0 --coverage, build/cov: unit tests + fuzz corpus replay + pytest)"
    .venv/bin/python -m pip install -q --disable-pip-version-check -r tests/requirements-report.txt || fail=1
    find build/cov -name '*.gcda' -delete 2>/dev/null
    if make -s --no-print-directory O=build/cov CFLAGS="-O0 -g" SANFLAGS=--coverage all >/dev/null; then
        find build/cov -name '*.gcda' -delete
        scripts/run-unit-tests.sh $(find build/cov/tests -maxdepth 1 -type f -executable -name 'test_*' | sort) | tail -1 | tee -a "$txt"
        make -s --no-print-directory O=build/cov CFLAGS="-O0 -g" SANFLAGS=--coverage fuzz-replay | tail -1 | tee -a "$txt"
        HDA_LIB=$PWD/build/cov/libhda.so HDA_FSW=$PWD/build/cov/hda_fsw MAKEFLAGS= .venv/bin/python -m pytest -q \
            tests/python -p no:cacheprovider 2>&1 | tail -1 | tee -a "$txt"
        mkdir -p "$out/coverage"
        .venv/bin/gcovr -r . --object-directory build/cov --filter 'fsw/src/' --gcov-ignore-parse-errors=negative_hits.warn_once_per_file \
            --merge-mode-functions=separate --txt "$out/coverage.txt" --html-details "$out/coverage/index.html" \
            --print-summary --fail-under-line "$COV_MIN_LINES" build/cov 2>&1 | tee -a "$txt"
        [ "${PIPESTATUS[0]}" -eq 0 ] || { say "coverage: below ${COV_MIN_LINES}% of lines (or gcovr failed)"; fail=1; }
        say "per file: $out/coverage.txt"
        grep -E '^fsw/' "$out/coverage.txt" | tee -a "$txt" >/dev/null
    else
        say "report: coverage build failed"; fail=1
    fi
fi

section "result"
if [ $fail -eq 0 ]; then say "report: all checks passed"; else say "report: FAILED (see above)"; fi
say "full report: $txt"
exit $fail
