#!/usr/bin/env bash
# The main demo, on a fresh Debian 12 machine: installs what is missing, builds, runs.
#   1. the README's LIPM snippet (examples/01_lipm_basics);
#   2. capstep's walker in MuJoCo (capstep_sim): the DARwIn-OP-class model walks forward at
#      0.2 m/s for 20 s; prints the metrics as JSON and writes the plot and the animation.
# Extra arguments go to capstep_sim (e.g. --vyaw 0.4, --push 10:0:5:0.1).
set -euo pipefail
cd "$(dirname "$0")/.."
source tests/deps.sh
# shellcheck disable=SC2086
capstep_install_deps $CAPSTEP_DEPS_CORE $CAPSTEP_DEPS_TEST
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target capstep_01_lipm_basics capstep_sim
./build/release/examples/capstep_01_lipm_basics
out=build/demo
mkdir -p "$out"
./build/release/examples/sim/capstep_sim --vx 0.2 --duration 20 --json --plot "$out/walk.png" --gif "$out/walk.gif" "$@"
echo "capstep demo: wrote $out/walk.png (CoM, ZMP, footsteps, joint tracking) and $out/walk.gif (side and front views)" >&2
