// capstep: header-only capture-step gait mathematics for biped robots. Umbrella header.
//
// "Thesis" and the section and equation numbers in capstep's comments (e.g. "thesis 3.7",
// "3.22 sign fixed") refer to: Robert Schmidt, "Development of a stable robot walking algorithm
// using center-of-gravity control", Bachelor thesis in Computing in Science, Department of
// Informatics, University of Hamburg, 2015. It builds on M. Missura and S. Behnke, "Balanced
// walking with capture steps", RoboCup Symposium 2014, and "Omnidirectional capture steps for
// bipedal walking", 2013.
#pragma once

#include "capstep/side.hpp"
#include "capstep/status.hpp"
#include "capstep/velocity_command.hpp"
#include "capstep/scalar.hpp"
#include "capstep/lipm.hpp"
#include "capstep/cart_table.hpp"
#include "capstep/kinematics/transform.hpp"
#include "capstep/kinematics/tree.hpp"
#include "capstep/kinematics/forward.hpp"
#include "capstep/kinematics/jacobian.hpp"
#include "capstep/kinematics/com.hpp"
#include "capstep/kinematics/stability.hpp"
#include "capstep/leg/leg_model.hpp"
#include "capstep/leg/leg_ik.hpp"
#include "capstep/robot/description.hpp"
#include "capstep/robot/leg_geometry.hpp"
#include "capstep/ik/dls.hpp"
#include "capstep/ik/task.hpp"
#include "capstep/ik/solve_types.hpp"
#include "capstep/ik/solver.hpp"
#include "capstep/ik/solver_step.hpp"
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
#include "capstep/gait/body_model.hpp"
#include "capstep/gait/com_estimator.hpp"
#include "capstep/gait/leg_solver.hpp"
#include "capstep/gait/walker_params.hpp"
#include "capstep/gait/walker_io.hpp"
#include "capstep/gait/stride_feedback.hpp"
#include "capstep/gait/walker.hpp"
#include "capstep/gait/derive_params.hpp"
