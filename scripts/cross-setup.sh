#!/usr/bin/env bash
# Cross set-up for `make cross-test`: Debian cross toolchains, qemu-user and a
# CMocka static library built from Debian's cmocka source package for each
# target (Debian ships no powerpc CMocka binary). Idempotent.
#   usage: scripts/cross-setup.sh PREFIX OUTDIR   e.g. aarch64-linux-gnu- build/aarch64
set -euo pipefail
cd "$(dirname "$0")/.."
prefix=$1
out=$2
arch=${prefix%-linux-gnu-}
qemu=qemu-$arch
[ "$arch" = powerpc ] && qemu=qemu-ppc

pkgs=()
command -v "${prefix}gcc" >/dev/null 2>&1 || pkgs+=("gcc-${prefix%-}")
command -v "$qemu" >/dev/null 2>&1 || pkgs+=(qemu-user)
if [ ${#pkgs[@]} -gt 0 ]; then
    [ "$(id -u)" -eq 0 ] || { echo "cross-setup: need root to install ${pkgs[*]}" >&2; exit 1; }
    echo "cross-setup: apt-get install ${pkgs[*]}"
    apt-get update -qq >/dev/null 2>&1 || true
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${pkgs[@]}" >/dev/null
fi

src=build/cmocka-src
if [ ! -f "$src/src/cmocka.c" ]; then
    list=/etc/apt/sources.list.d/hda-deb-src.sources
    if ! grep -rqs '^Types:.*deb-src' /etc/apt/sources.list.d/ && ! grep -qs '^deb-src' /etc/apt/sources.list; then
        [ "$(id -u)" -eq 0 ] || { echo "cross-setup: need root to add a deb-src entry" >&2; exit 1; }
        printf 'Types: deb-src\nURIs: http://deb.debian.org/debian\nSuites: bookworm\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' > "$list"
        apt-get update -qq >/dev/null 2>&1 || true
    fi
    rm -rf build/cmocka-dl && mkdir -p build/cmocka-dl
    (cd build/cmocka-dl && apt-get source -qq --download-only cmocka >/dev/null 2>&1) || {
        echo "cross-setup: could not fetch Debian's cmocka source package" >&2; exit 1; }
    mkdir -p "$src"
    orig=$(ls build/cmocka-dl/cmocka_*.orig.tar.* | grep -v '\.asc$' | head -n 1)
    tar -xf "$orig" -C "$src" --strip-components=1
fi

lib=$out/cmocka/libcmocka.a
if [ ! -f "$lib" ]; then
    mkdir -p "$out/cmocka"
    defs="-DHAVE_SIGNAL_H -DHAVE_INTTYPES_H -DHAVE_STRINGS_H -DHAVE_MALLOC_H -DHAVE_SETJMP_H
          -DHAVE_SIGLONGJMP -DHAVE_STRUCT_TIMESPEC -DHAVE_CLOCK_GETTIME -DHAVE_CLOCK_REALTIME
          -DHAVE_STRSIGNAL -DHAVE_GCC_THREAD_LOCAL_STORAGE"
    # shellcheck disable=SC2086
    cpu=""
    [ "$arch" = powerpc ] && cpu="-mcpu=750"
    # shellcheck disable=SC2086
    "${prefix}gcc" -O1 -std=gnu99 $cpu $defs -I"$src/include" -c "$src/src/cmocka.c" -o "$out/cmocka/cmocka.o"
    "${prefix}ar" rcs "$lib" "$out/cmocka/cmocka.o"
    cp "$src/include/cmocka.h" "$out/cmocka/"
fi
