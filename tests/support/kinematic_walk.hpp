// The walker on a kinematic robot (perfect servos: each cycle's targets are the next cycle's
// readings): what the tests of bodies modelled from their axes check, that it stands with the
// derived parameters and that the numeric leg IK reaches both sole poses every cycle walking in
// place, without a heap allocation.
#pragma once

#include <cstddef>

#include "alloc_counter.hpp"

#include "capstep/gait/walker.hpp"

namespace capstep_test {

struct InPlaceWalk {
  int exchanges = 0;                            ///< support exchanges
  capstep::Status worst = capstep::Status::ok;  ///< the last non-ok walker status, ok if none
  std::size_t allocations = 0;                  ///< heap allocations during the cycles
};

/// A walker on perfect servos, after `standing_cycles` updates standing (`out` the last).
struct KinematicWalker {
  capstep::gait::Walkerd walker;
  capstep::gait::WalkerInput<double> in{};
  capstep::gait::WalkerOutput<double> out{};

  /// `params` without the gravity feed-forward: perfect servos do not sag, targets are poses.
  static capstep::gait::WalkerParamsd perfect_servos(capstep::gait::WalkerParamsd params) {
    params.gravity_feedforward = false;
    return params;
  }
  KinematicWalker(const capstep::gait::BodyModel<double>& body, const capstep::gait::WalkerParamsd& params,
                  int standing_cycles = 30)
      : walker(body, perfect_servos(params)) {
    for (int k = 0; k < standing_cycles; ++k) update();
  }
  void update() {
    out = walker.update(in);
    in.joint_position = out.joint_target;
  }
  /// `cycles` updates walking in place.
  InPlaceWalk walk_in_place(int cycles = 300) {
    InPlaceWalk run;
    in.walk_in_place = true;
    run.allocations = count_allocations([&] {
      for (int k = 0; k < cycles; ++k) {
        update();
        if (out.status != capstep::Status::ok) run.worst = out.status;
        run.exchanges += out.exchanged ? 1 : 0;
      }
    });
    return run;
  }
};

}  // namespace capstep_test
