// LIPM one-axis propagation (thesis 3.1, 3.2 with the ZMP offset): capstep::lipm::propagate.
// Inputs C [1/s], x [m], x' [m/s], z [m], dt [s]; outputs x, x', status.
// Tolerance: |x - z| <= 0.15 m, |x'/C| <= 0.2 m and cosh/sinh(C dt) <= 4.2 (C dt <= 2.1) bound
// every term by ~1.5 m (x' by ~10 m/s); a few float roundings of those give <= 4e-7 m (3e-6 m/s),
// so 2e-6 m and 2e-5 m/s leave a 5x margin and still catch any real error.
#pragma once

#include <capstep/lipm.hpp>

#include "case_support.hpp"

namespace capstep_fw {

struct LipmPropagate {
  static constexpr const char* name = "lipm_propagate";
  static constexpr int inputs = 5;
  static constexpr int outputs = 3;
  static constexpr int cases = 128;
  static constexpr Tolerance tolerance[outputs] = {{2e-6f, 1e-6f}, {2e-5f, 1e-6f}, exact};

  template <typename S>
  static void run(const S* in, S* out) noexcept {
    const auto r =
        capstep::lipm::propagate(in[0], capstep::lipm::PendulumState<S>{in[1], in[2]}, in[3], in[4]);
    out[0] = r.state.position;
    out[1] = r.state.velocity;
    out[2] = code<S>(r.status);
  }

  static bool draw(Rng& rng, double* in) noexcept {
    in[0] = std::sqrt(9.80665 / rng.uniform(0.2, 0.8));  // C for a 0.2 .. 0.8 m CoM height
    in[1] = rng.uniform(-0.1, 0.1);
    in[2] = rng.uniform(-0.6, 0.6);
    in[3] = rng.uniform(-0.05, 0.05);
    in[4] = rng.uniform(-0.3, 0.3);
    return true;
  }
};

}  // namespace capstep_fw
