#!/usr/bin/env bash
# Host set-up for `make test` / `make demo`: idempotent, quick when done.
#  - CMocka (Debian libcmocka-dev) when its header is missing;
#  - the Python virtual environment .venv from the pinned sil/requirements.txt;
#  - with --bench: also valgrind (callgrind and <valgrind/callgrind.h>, for make bench-instr);
#  - the processor-in-the-loop tools (issue 18: gcc-aarch64-linux-gnu, picolibc-aarch64-linux-gnu,
#    qemu-system-arm): with --pil they are required (make pil / demo-pil); otherwise they are installed when
#    possible and their absence is only reported (the PIL test then skips).
set -euo pipefail
cd "$(dirname "$0")/.."

apt_install() {
    if ! command -v apt-get >/dev/null 2>&1; then
        echo "setup: apt-get not found; install these packages by other means: $*" >&2
        exit 1
    fi
    if [ "$(id -u)" -ne 0 ]; then
        echo "setup: need root to apt-get install $* (run as root or install them first)" >&2
        exit 1
    fi
    echo "setup: apt-get install $*"
    if ! DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@" >/dev/null 2>&1; then
        apt-get update -qq >/dev/null 2>&1 || true
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@" >/dev/null || {
            echo "setup: could not install $* through apt-get" >&2; exit 1; }
    fi
}

need_pkgs=()
[ -f /usr/include/cmocka.h ] || need_pkgs+=(libcmocka-dev)
command -v python3 >/dev/null 2>&1 || need_pkgs+=(python3 python3-venv)
# the cobs package is built from source: it needs the interpreter's C headers
if command -v python3 >/dev/null 2>&1 &&
   [ ! -f "$(python3 -c 'import sysconfig; print(sysconfig.get_paths()["include"])')/Python.h" ]; then
    need_pkgs+=(python3-dev)
fi
if [ "${1:-}" = "--bench" ]; then
    { command -v valgrind >/dev/null 2>&1 && [ -f /usr/include/valgrind/callgrind.h ]; } || need_pkgs+=(valgrind)
fi
[ ${#need_pkgs[@]} -eq 0 ] || apt_install "${need_pkgs[@]}"

pil_pkgs=()
command -v aarch64-linux-gnu-gcc >/dev/null 2>&1 || pil_pkgs+=(gcc-aarch64-linux-gnu)
[ -f /usr/lib/picolibc/aarch64-linux-gnu/picolibc.specs ] || pil_pkgs+=(picolibc-aarch64-linux-gnu)
command -v qemu-system-aarch64 >/dev/null 2>&1 || pil_pkgs+=(qemu-system-arm)
if [ ${#pil_pkgs[@]} -gt 0 ]; then
    if [ "${1:-}" = "--pil" ]; then
        apt_install "${pil_pkgs[@]}"
    elif ! (apt_install "${pil_pkgs[@]}") >&2; then
        echo "setup: processor-in-the-loop tools not installed (${pil_pkgs[*]}): the PIL test will be skipped" >&2
    fi
fi

stamp=.venv/.requirements.stamp
if [ ! -x .venv/bin/python ] || [ ! -f "$stamp" ] || ! cmp -s sil/requirements.txt "$stamp"; then
    echo "setup: creating .venv from sil/requirements.txt"
    python3 -m venv .venv || { apt_install python3-venv; python3 -m venv .venv; }
    .venv/bin/python -m pip install -q --disable-pip-version-check -r sil/requirements.txt
    cp sil/requirements.txt "$stamp"
fi
