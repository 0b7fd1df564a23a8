#!/bin/sh
# The bare-metal hda_fsw image (make pil) under qemu-system-aarch64, with hda_fsw's command line, so that
# the harness starts it like the POSIX application (sil/flight/pil.py, sil.flight.link.client.FswClient):
#   scripts/pil-qemu.sh --link serial:PATH [--quiet]
# PATH is the tty (the harness's pseudo-terminal) that becomes the PL011 UART of the virt machine.
# -icount shift=0: deterministic instruction-counted time, one guest instruction per virtual nanosecond
# while the core runs (the PMU counts of the port are then instruction counts); sleep=on (the default): while
# the core waits in WFI for the link, virtual time follows real time, so the link's timeouts mean what they say.
# HDA_PIL_IMAGE overrides the image (default build/pil/hda_fsw.elf); HDA_PIL_QEMU the emulator.
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
image=${HDA_PIL_IMAGE:-$here/build/pil/hda_fsw.elf}
qemu=${HDA_PIL_QEMU:-qemu-system-aarch64}
tty=
while [ $# -gt 0 ]; do
    case "$1" in
        --link) shift; case "${1:-}" in serial:*) tty=${1#serial:} ;; *) echo "pil-qemu: only --link serial:PATH" >&2; exit 2 ;; esac ;;
        --quiet) ;;
        *) echo "pil-qemu: unknown argument '$1'" >&2; exit 2 ;;
    esac
    shift
done
[ -n "$tty" ] || { echo "usage: pil-qemu.sh --link serial:PATH [--quiet]" >&2; exit 2; }
[ -f "$image" ] || { echo "pil-qemu: $image not built (make pil)" >&2; exit 1; }
# the emulator is not under test: no sanitizer runtime preloaded into it (make test SAN=1 preloads libasan)
unset LD_PRELOAD ASAN_OPTIONS UBSAN_OPTIONS
exec "$qemu" -M virt -cpu cortex-a53 -m 256M -nodefaults -display none -monitor none -no-reboot \
    -icount shift=0,align=off,sleep=on \
    -chardev serial,id=uart0,path="$tty" -serial chardev:uart0 \
    -kernel "$image"
