# Sourced by tests/run_all.sh and examples/run_demo.sh: installs the Debian 12 packages capstep's
# build, tests, benchmarks and examples need, only those that are missing.
# The headers themselves need libeigen3-dev alone.
CAPSTEP_DEPS_CORE="cmake ninja-build g++ libeigen3-dev"
# lld links the dev and asan presets' programs (CAPSTEP_FAST_LINKER).
CAPSTEP_DEPS_TEST="catch2 librapidcheck-dev libbenchmark-dev liborocos-kdl-dev gnuplot-nox valgrind lld"

capstep_install_deps() {
  local missing=()
  local pkg
  for pkg in "$@"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
  done
  if [ ${#missing[@]} -eq 0 ]; then return 0; fi
  echo "capstep: installing ${missing[*]}" >&2
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
}
# The suite's second compiler (asan-clang preset) and the Dynamixel parser's libFuzzer target
# (examples/dynamixel/fuzz.sh); `time` for tests/compile_times.sh.
CAPSTEP_DEPS_TEST="$CAPSTEP_DEPS_TEST clang-14 libclang-rt-14-dev time"
# The headers' formatting check (.clang-format, tests/run_all.sh).
CAPSTEP_DEPS_TEST="$CAPSTEP_DEPS_TEST clang-format-14"
# The MuJoCo simulation (examples/sim, tests labelled `sim`).
CAPSTEP_DEPS_TEST="$CAPSTEP_DEPS_TEST libmujoco-dev"
# The example tools' command lines (CLI11), JSON output and scenario files (nlohmann/json) and the
# animation (giflib); examples only, include/ needs none of them.
CAPSTEP_DEPS_TEST="$CAPSTEP_DEPS_TEST libcli11-dev nlohmann-json3-dev libgif-dev"
# ARM (bench/arm/cortex-m7 and bench/arm/aarch64-tests): cross compilers, QEMU, and the arm64
# builds of the test dependencies through Debian multiarch (`dpkg --add-architecture arm64`).
CAPSTEP_DEPS_CORTEX_M="gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm"
CAPSTEP_DEPS_AARCH64="g++-aarch64-linux-gnu qemu-user librapidcheck-dev:arm64 libbenchmark-dev:arm64 liborocos-kdl-dev:arm64"
