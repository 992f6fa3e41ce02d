// Linear inverted pendulum (LIPM): closed-form propagation with a ZMP offset, inverse time
// functions, orbital energy, capture point, apex helpers. Thesis 2.1.2, 3.1-3.7. Include this
// header; it includes the LIPM's parts, one concept each:
//
//   lipm/pendulum.hpp       the pendulum ODE and its solution, states, C (3.7)
//   lipm/hyperbolic.hpp     saturating cosh/sinh, tanh/sech (lipm::detail)
//   lipm/propagate.hpp      propagate(), PropagationCache (3.1, 3.2)
//   lipm/inverse_time.hpp   time_to_position() (3.3), time_to_velocity() (3.4 corrected),
//                           earliest_crossing(), velocity_apex(), position_apex()
//   lipm/capture_point.hpp  orbital_energy(), capture_point(), capture_point_velocity()
#pragma once

#include "capstep/lipm/pendulum.hpp"
#include "capstep/lipm/hyperbolic.hpp"
#include "capstep/lipm/propagate.hpp"
#include "capstep/lipm/inverse_time.hpp"
#include "capstep/lipm/capture_point.hpp"
