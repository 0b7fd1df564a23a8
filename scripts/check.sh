#!/usr/bin/env bash
# make check: static checks of the flight library.
#   1. no malloc-family and no stdio symbol in the numeric core of libhda.a (nm);
#   2. every public header compiles alone with -std=c99 -pedantic -Werror;
#   3. cppcheck reports nothing on fsw/.
#   usage: check.sh LIBA "CORE_SRCS" HEADER...
set -euo pipefail
liba=$1; core_srcs=$2; shift 2
cc=${CC:-gcc}
nm_bin=${NM:-nm}
fail=0

core_objs=""
for s in $core_srcs; do core_objs="$core_objs $(basename "${s%.c}.o")"; done
bad_re='^(malloc|calloc|realloc|free|printf|fprintf|sprintf|snprintf|vprintf|vfprintf|vsnprintf|puts|fputs|putchar|fopen|fclose|fread|fwrite|fflush|getchar|scanf|fscanf|perror|stdout|stderr|stdin)$'
while read -r obj sym; do
    case " $core_objs " in *" $obj "*) ;; *) continue ;; esac
    if [[ "$sym" =~ $bad_re ]]; then
        echo "check: $obj (numeric core) references $sym"; fail=1
    fi
done < <("$nm_bin" -u "$liba" | awk '/^[^ ]+\.o:$/ {obj=substr($1,1,length($1)-1); next} NF>=2 {print obj, $2} NF==1 && $1!="" {print obj, $1}')
# the whole library must not allocate either
if "$nm_bin" -u "$liba" | grep -qwE 'malloc|calloc|realloc|free'; then
    echo "check: libhda.a references the malloc family"; fail=1
fi
[ $fail -eq 0 ] && echo "check: nm: no malloc-family or stdio symbol in the numeric core ($(echo $core_objs | wc -w) objects)"

tmp=$(mktemp -d)
n=0
for h in "$@"; do
    n=$((n + 1))
    printf '#include "%s"\n#include "%s"\nint hda_check_dummy_(void);\nint hda_check_dummy_(void) { return 0; }\n' \
        "hda/$(basename "$h")" "hda/$(basename "$h")" > "$tmp/h.c"
    if ! "$cc" -std=c99 -pedantic -Wall -Wextra -Werror -Ifsw/include -c "$tmp/h.c" -o "$tmp/h.o"; then
        echo "check: header $h does not compile on its own (or twice)"; fail=1
    fi
done
rm -rf "$tmp"
[ $fail -eq 0 ] && echo "check: headers: $n public headers compile alone and twice"

if ! command -v cppcheck >/dev/null 2>&1; then
    echo "check: installing cppcheck"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq cppcheck >/dev/null 2>&1 || {
        apt-get update -qq >/dev/null 2>&1; DEBIAN_FRONTEND=noninteractive apt-get install -y -qq cppcheck >/dev/null; }
fi
out=$(cppcheck --quiet --std=c99 --enable=warning,portability,performance --inline-suppr \
      --error-exitcode=1 -Ifsw/include -Ifsw/src fsw 2>&1) || { echo "$out"; echo "check: cppcheck reported"; fail=1; }
[ -n "$out" ] && { echo "$out"; fail=1; }
[ $fail -eq 0 ] && echo "check: cppcheck clean"
exit $fail
