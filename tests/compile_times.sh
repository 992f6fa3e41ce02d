#!/usr/bin/env bash
# Compile time and peak memory of every translation unit, largest first.
#   bash tests/compile_times.sh [preset] [target...]     (preset: dev (default), asan, release)
# Configures a clean build in build/compile-times/<preset> from the preset, with a compiler
# launcher that runs each compile under /usr/bin/time, builds (all, or the named targets) and
# prints CPU seconds (user + sys), wall seconds and peak resident memory per unit.
set -euo pipefail
cd "$(dirname "$0")/.."
preset=${1:-dev}
shift || true
command -v /usr/bin/time >/dev/null || { echo "compile_times: needs /usr/bin/time (Debian package 'time')" >&2; exit 2; }
dir=build/compile-times/$preset
log=$PWD/$dir/compile_times.log
rm -rf "$dir"
mkdir -p "$dir"
: >"$log"
cmake --preset "$preset" -B "$dir" \
  -DCMAKE_CXX_COMPILER_LAUNCHER="$PWD/tests/tools/time_compile.sh;$log" >/dev/null
SECONDS=0
cmake --build "$dir" -j "$(nproc)" ${1:+--target "$@"} >/dev/null
wall=$SECONDS
printf '%-8s %-8s %-8s  %s\n' "cpu[s]" "wall[s]" "mem[MB]" "translation unit ($preset)"
sed "s|$PWD/||" "$log" | sort -k1,1 -g -r | awk '{printf "%-8.1f %-8.1f %-8.0f  %s\n", $1, $2, $3 / 1024, $4}'
awk -v wall="$wall" '{cpu += $1; if ($3 > mem) mem = $3} END {
  printf "total: %d units, %.0f CPU-s, peak %.0f MB, build wall %d s on %s cores\n", NR, cpu, mem / 1024, wall, "'"$(nproc)"'"}' "$log"
