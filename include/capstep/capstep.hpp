// capstep: header-only capture-step gait mathematics for biped robots. Umbrella header.
#pragma once

#include "capstep/status.hpp"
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
#include "capstep/ik/dls.hpp"
#include "capstep/ik/task.hpp"
#include "capstep/ik/solver.hpp"
