#!/usr/bin/env bash
# What a user's unit pays for the walker (issue 15: at most 10 CPU-s at -O2 with GCC 12): compiles
# tests/downstream/main.cpp (capstep/capstep.hpp, the DARwIn-OP description, Walker<double>
# updates) without CAPSTEP_EXTERN_TEMPLATES, as a unit that compiles the whole walker, with and
# without CAPSTEP_NO_NUMERIC_LEG_IK, and prints each compile's CPU seconds (user + system) and
# peak memory. Other jobs on the machine inflate CPU seconds too: compare runs made back to back.
#   bash tests/user_unit.sh [runs] [compiler] [include dir]    (defaults: 3, g++-12, include)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
cxx=${2:-g++-12}
inc=${3:-include}
eigen=${EIGEN_CFLAGS:-$(pkg-config --cflags eigen3)}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
printf '%-8s %-8s  %s\n' "cpu[s]" "mem[MB]" "unit: tests/downstream/main.cpp, $cxx -O2 -I $inc"
for variant in "" "-DCAPSTEP_NO_NUMERIC_LEG_IK"; do
  for ((r = 0; r < runs; ++r)); do
    # shellcheck disable=SC2086
    /usr/bin/time -f "%U %S %M" -o "$out/time" "$cxx" -O2 -std=c++17 -I "$inc" $eigen $variant \
      -c tests/downstream/main.cpp -o "$out/main.o"
    awk -v v="${variant:-(numeric leg IK included)}" '{printf "%-8.1f %-8.0f  %s\n", $1 + $2, $3 / 1024, v}' "$out/time"
  done
done
