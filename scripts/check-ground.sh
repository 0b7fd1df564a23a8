#!/usr/bin/env bash
# make check, part 2: the ground-only message codecs (libhda_ground.a: telecommand encoders,
# telemetry decoders) are not in the flight library nor in the flight application.
#   usage: check-ground.sh LIBA LIBG APP
set -euo pipefail
liba=$1; libg=$2; app=$3
nm_bin=${NM:-nm}
ground=$("$nm_bin" --defined-only "$libg" | awk '$2 ~ /^[TDRB]$/ {print $3}' | sort -u)
n=$(printf '%s\n' "$ground" | grep -c . || true)
if [ "$n" -eq 0 ]; then
    echo "check: ground: no symbol defined in $libg"; exit 1
fi
fail=0
for bin in "$liba" "$app"; do
    found=$(comm -12 <(printf '%s\n' "$ground") <("$nm_bin" "$bin" 2>/dev/null | awk 'NF>=3 {print $3} NF==2 {print $2}' | sort -u))
    if [ -n "$found" ]; then
        echo "check: ground: $bin defines or references ground-only codecs:"; printf '  %s\n' $found; fail=1
    fi
done
[ $fail -eq 0 ] && echo "check: ground: the $n ground-only codecs of $(basename "$libg") ($(printf '%s\n' "$ground" | tr '\n' ' ' | sed 's/ $//')) are in neither $(basename "$liba") nor $(basename "$app")"
exit $fail
