#!/usr/bin/env bash
# Compiler launcher for tests/compile_times.sh: `time_compile.sh LOG compiler args...` runs the
# compile under /usr/bin/time and appends "cpu_s wall_s maxrss_kB source build_dir" to LOG.
log=$1
shift
src=?
prev=
for arg in "$@"; do
  if [ "$prev" = -c ]; then src=$arg; fi
  prev=$arg
done
stats=$(mktemp)
/usr/bin/time -f '%U %S %e %M' -o "$stats" "$@"
rc=$?
read -r user sys wall mem <"$stats" || true
rm -f "$stats"
awk -v u="$user" -v s="$sys" -v w="$wall" -v m="$mem" -v f="$src" -v d="$PWD" 'BEGIN {printf "%.2f %s %s %s %s\n", u + s, w, m, f, d}' >>"$log"
exit $rc
