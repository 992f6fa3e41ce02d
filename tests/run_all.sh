#!/usr/bin/env bash
# The whole test run, on a fresh Debian 12 machine: installs what is missing, then
#  1. builds everything (dev preset: GCC, Debug, Eigen's asserts on) and runs every ctest case,
#  2. builds every target in the release preset (GCC, -O3, what users build and benchmarks use),
#  3. builds and runs the suite again with clang under AddressSanitizer + UndefinedBehaviorSanitizer,
#     (warnings are errors in all three: CAPSTEP_WARNINGS_AS_ERRORS),
#     and (part of 1) compiles every public header alone with -fno-exceptions -fno-rtti,
#  4. fuzzes the Dynamixel packet parser with libFuzzer (clang) for a bounded time,
#  5. installs the package and builds a downstream find_package(capstep) project against it.
# Before all: the C++ sources are formatted as .clang-format says (clang-format 14).
set -euo pipefail
SECONDS=0
cd "$(dirname "$0")/.."
source tests/deps.sh
# shellcheck disable=SC2086
capstep_install_deps $CAPSTEP_DEPS_CORE $CAPSTEP_DEPS_TEST

jobs=$(nproc)
step() { printf '\n=== capstep: %s (at %d s) ===\n' "$*" "$SECONDS"; }

step "format of include/, tests/, bench/, examples/ (.clang-format)"
find include tests bench examples \( -name '*.hpp' -o -name '*.cpp' -o -name '*.inl' \) -print0 |
  xargs -0 clang-format-14 --dry-run -Werror

step "build (dev)"
cmake --preset dev >/dev/null
cmake --build --preset dev -j "$jobs"
step "tests (dev)"
ctest --preset dev -j "$jobs"

step "build (release, every target)"
cmake --preset release -DCAPSTEP_WARNINGS_AS_ERRORS=ON >/dev/null
cmake --build --preset release -j "$jobs"

step "build (clang, asan+ubsan)"
cmake --preset asan-clang >/dev/null
cmake --build --preset asan-clang -j "$jobs"
step "tests (clang, asan+ubsan)"
ctest --preset asan-clang -j "$jobs"

step "optional dependencies: configure without KDL, Google Benchmark, RapidCheck and MuJoCo, run the LIPM tests"
optional=build/optional-deps
cmake -S . -B "$optional" -G Ninja -DCAPSTEP_WARNINGS_AS_ERRORS=ON -DCMAKE_DISABLE_FIND_PACKAGE_orocos_kdl=ON \
  -DCMAKE_DISABLE_FIND_PACKAGE_benchmark=ON -DCMAKE_DISABLE_FIND_PACKAGE_rapidcheck=ON \
  -DCAPSTEP_MUJOCO_LIBRARY=CAPSTEP_MUJOCO_LIBRARY-NOTFOUND \
  >"$optional.log"
grep '^-- capstep:' "$optional.log" || true
for skipped in "Google Benchmark not found" "orocos KDL not found" "RapidCheck not found"; do
  grep -q "$skipped" "$optional.log" || { echo "optional dependencies: no message '$skipped'" >&2; exit 1; }
done
cmake --build "$optional" -j "$jobs" --target test_lipm
ctest --test-dir "$optional" -R '^test_lipm' -j "$jobs" --no-tests=error --output-on-failure | tail -3

step "fuzz: Dynamixel parser (libFuzzer, ${CAPSTEP_FUZZ_SECONDS:-60} s)"
bash examples/dynamixel/fuzz.sh "${CAPSTEP_FUZZ_SECONDS:-60}"

step "install + downstream find_package(capstep) with -fno-exceptions -fno-rtti -Werror"
prefix=$(mktemp -d)
trap 'rm -rf "$prefix"' EXIT
cmake --install build/dev --prefix "$prefix/usr" >/dev/null
cmake -S tests/downstream -B "$prefix/downstream" -G Ninja -DCMAKE_PREFIX_PATH="$prefix/usr" >/dev/null
cmake --build "$prefix/downstream"
"$prefix/downstream/capstep_downstream"

step "all passed in ${SECONDS} s"
