#!/usr/bin/env bash
# The main demo, on a fresh Debian 12 machine: installs what is missing, builds, runs.
set -euo pipefail
cd "$(dirname "$0")/.."
source tests/deps.sh
# shellcheck disable=SC2086
capstep_install_deps $CAPSTEP_DEPS_CORE $CAPSTEP_DEPS_TEST
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)"
./build/release/examples/capstep_01_lipm_basics "$@"
