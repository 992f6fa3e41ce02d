#!/usr/bin/env bash
# The walk table on the three simulation models, with the parameters the library derives from each
# model's description (capstep::gait::derive_walker_params): every command 30 s, and with
# `--seeds N` also 60 s with sensor noise for seeds 1..N. Builds capstep_sim (release) if needed.
#   bash examples/sim/walk_table.sh [--seeds N]
set -euo pipefail
cd "$(dirname "$0")/../.."
sim=build/release/examples/sim/capstep_sim
if [ ! -x "$sim" ]; then
  cmake --preset release >/dev/null
  cmake --build --preset release --target capstep_sim
fi
models=examples/sim/models
status=0
"$sim" --walk-table "$@" 2>/dev/null || status=1
"$sim" --walk-table "$@" --model "$models/other_humanoid.xml" --leg-joints LeftHipYaw LeftHipRoll LeftHipPitch \
  LeftKnee LeftAnklePitch LeftAnkleRoll RightHipYaw RightHipRoll RightHipPitch RightKnee RightAnklePitch \
  RightAnkleRoll 2>/dev/null || status=1
"$sim" --walk-table "$@" --model "$models/maker_convention.xml" --leg-joints l_hip_yaw l_hip_roll l_hip_pitch \
  l_knee l_ank_pitch l_ank_roll r_hip_yaw r_hip_roll r_hip_pitch r_knee r_ank_pitch r_ank_roll 2>/dev/null || status=1
exit $status
