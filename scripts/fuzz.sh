#!/usr/bin/env bash
# libFuzzer driver of `make fuzz`.
#   fuzz.sh setup                 install clang + the fuzzer runtime (Debian) when missing
#   fuzz.sh run SECONDS TARGET... run build/fuzz/fuzz_<t> for SECONDS each on a scratch copy of
#                                 tests/fuzz/corpus/<t> (+ regress/<t>); fail on any crash,
#                                 sanitizer report, timeout or out-of-memory. A crashing input is
#                                 copied to tests/fuzz/regress/<t>/ so that `make test` replays it.
# Summary (executions per target) in build/fuzz/summary.txt.
set -uo pipefail
cd "$(dirname "$0")/.."

apt_install() {
    if ! command -v apt-get >/dev/null 2>&1 || [ "$(id -u)" -ne 0 ]; then
        echo "fuzz: install $* (Debian packages) first" >&2
        exit 1
    fi
    echo "fuzz: apt-get install $*"
    if ! DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@" >/dev/null 2>&1; then
        apt-get update -qq >/dev/null 2>&1 || true
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@" >/dev/null || {
            echo "fuzz: could not install $*" >&2; exit 1; }
    fi
}

fuzzer_works() {
    local d
    d=$(mktemp -d)
    printf '#include <stdint.h>\n#include <stddef.h>\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }\n' >"$d/t.c"
    "${FUZZ_CC:-clang}" -fsanitize=fuzzer,address,undefined "$d/t.c" -o "$d/t" >/dev/null 2>&1
    local rc=$?
    rm -rf "$d"
    return $rc
}

case "${1:-}" in
setup)
    if ! command -v "${FUZZ_CC:-clang}" >/dev/null 2>&1 || ! fuzzer_works; then
        # Debian 12: clang 14; libFuzzer and the sanitizer runtimes are in libclang-rt-14-dev
        apt_install clang libclang-rt-14-dev
        fuzzer_works || { echo "fuzz: clang cannot link -fsanitize=fuzzer" >&2; exit 1; }
    fi
    ;;
run)
    secs=$2
    shift 2
    out=build/fuzz
    mkdir -p "$out"
    summary=$out/summary.txt
    : >"$summary"
    failed=0
    for t in "$@"; do
        work=$out/work/$t
        art=$out/artifacts/$t
        rm -rf "$work" "$art"
        mkdir -p "$work" "$art" "tests/fuzz/regress/$t"
        cp tests/fuzz/corpus/"$t"/* "$work"/ 2>/dev/null || true
        log=$out/$t.log
        # -timeout: one input taking over 10 s is a hang; -rss_limit_mb: a leak or blow-up
        ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
            "$out/fuzz_$t" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -max_len=8192 \
            -print_final_stats=1 -artifact_prefix="$art/" "$work" "tests/fuzz/regress/$t" >"$log" 2>&1
        rc=$?
        execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
        rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
        cov=$(grep -E '^#[0-9]+' "$log" | tail -1 | sed -n 's/.*cov: \([0-9]*\).*ft: \([0-9]*\).*/cov \1 ft \2/p')
        crashes=$(find "$art" -type f | wc -l)
        if [ $rc -ne 0 ] || [ "$crashes" -ne 0 ] || grep -qE 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:' "$log"; then
            failed=$((failed + 1))
            for a in "$art"/*; do
                [ -f "$a" ] || continue
                cp "$a" "tests/fuzz/regress/$t/$(basename "$a")"
                echo "fuzz $t: crashing input kept as tests/fuzz/regress/$t/$(basename "$a")"
            done
            grep -E -A12 'ERROR:|runtime error:|invariant failed|deadly signal|timeout' "$log" | head -40
            line="fuzz $t: FAILED (exit $rc), ${execs:-?} execs, log $log"
        else
            line="fuzz $t: ok, ${execs:-?} execs in ${secs} s (${rate:-?}/s), ${cov:-}, corpus $(find "$work" -type f | wc -l)"
        fi
        echo "$line" | tee -a "$summary"
    done
    echo "fuzz: $# targets, $failed failed" | tee -a "$summary"
    [ $failed -eq 0 ]
    ;;
*)
    echo "usage: fuzz.sh setup | run SECONDS TARGET..." >&2
    exit 2
    ;;
esac
