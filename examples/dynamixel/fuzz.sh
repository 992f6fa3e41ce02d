#!/usr/bin/env bash
# Builds the Dynamixel parser's libFuzzer target with clang (-fsanitize=fuzzer,address,undefined)
# and runs it for a bounded time (FUZZ_SECONDS, default 60), seeded with the e-manual vectors.
# Prints the executions, time and crashes; exits non-zero if it found one (the crashing input is
# kept in $out/crash-*, replay: $out/fuzz_dxl_parser $out/crash-...).
#   bash examples/dynamixel/fuzz.sh [seconds]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
seconds="${1:-${FUZZ_SECONDS:-60}}"
out="${FUZZ_OUT:-$root/build/fuzz}"
cxx="${FUZZ_CXX:-$(command -v clang++ || command -v clang++-14 || true)}"
if [ -z "$cxx" ]; then
  echo "fuzz.sh: clang++ not found (Debian: apt-get install clang libclang-rt-14-dev)" >&2
  exit 2
fi
mkdir -p "$out/corpus"
"$cxx" -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
  -I"$here/include" -I"$root/include" -I"$here/tests" \
  "$here/tests/fuzz_parser.cpp" -o "$out/fuzz_dxl_parser"
# Seeds: each e-manual vector, for both parser modes (byte 0 chooses protocol/chunking).
n=0
while IFS='|' read -r proto _ hex; do
  proto="$(echo "$proto" | tr -d ' ')"
  case "$proto" in 1|2) ;; *) continue ;; esac
  for mode in 00 02 04 17; do
    if [ "$proto" = 1 ]; then mode=$(printf '%02X' $((0x$mode | 1))); fi
    escaped=$(printf '%s %s' "$mode" "$hex" | tr -s ' ' '\n' | grep . | sed 's/^/\\x/' | tr -d '\n')
    printf "$escaped" > "$out/corpus/seed_$n"
    n=$((n + 1))
  done
done < "$here/tests/vectors.txt"
log="$out/fuzz.log"
set +e
(cd "$out" && ./fuzz_dxl_parser -max_total_time="$seconds" -print_final_stats=1 \
   -max_len=2048 corpus > "$log" 2>&1)
rc=$?
set -e
runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
crashes=$(find "$out" -maxdepth 1 \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' \) | wc -l)
echo "fuzz_dxl_parser: ${runs} executions in ${seconds} s, corpus $(ls "$out/corpus" | wc -l) inputs, ${crashes} crash/leak/timeout inputs, exit ${rc}"
if [ "$rc" -ne 0 ]; then tail -40 "$log" >&2; exit 1; fi
