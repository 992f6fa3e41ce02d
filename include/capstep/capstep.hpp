// capstep: header-only capture-step gait mathematics for biped robots. Umbrella header.
#pragma once

#include "capstep/status.hpp"
#include "capstep/scalar.hpp"
#include "capstep/lipm.hpp"
#include "capstep/cart_table.hpp"
#include "capstep/curves.hpp"
#include "capstep/capture_step/params.hpp"
#include "capstep/capture_step/reference.hpp"
#include "capstep/capture_step/balance.hpp"
#include "capstep/capture_step/observer.hpp"
#include "capstep/capture_step/controller.hpp"
#include "capstep/gait/command.hpp"
#include "capstep/gait/state_machine.hpp"
#include "capstep/gait/servo_correction.hpp"
#include "capstep/gait/motion.hpp"
#include "capstep/gait/walker.hpp"
