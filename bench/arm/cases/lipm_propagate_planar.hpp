// LIPM sagittal + lateral propagation with one C (thesis 2.1.3, 3.1, 3.2):
// capstep::lipm::propagate(C, PlanarState, zmp, dt). Inputs C, x, y, x', y', z_x, z_y, dt;
// outputs x, y, x', y', status. Tolerances as lipm_propagate (same per-axis bounds).
#pragma once

#include <capstep/lipm.hpp>

#include "case_support.hpp"

namespace capstep_fw {

struct LipmPropagatePlanar {
  static constexpr const char* name = "lipm_propagate_planar";
  static constexpr int inputs = 8;
  static constexpr int outputs = 5;
  static constexpr int cases = 128;
  static constexpr Tolerance tolerance[outputs] = {
      {2e-6f, 1e-6f}, {2e-6f, 1e-6f}, {2e-5f, 1e-6f}, {2e-5f, 1e-6f}, exact};

  template <typename S>
  static void run(const S* in, S* out) noexcept {
    using V = Eigen::Matrix<S, 2, 1>;
    const capstep::lipm::PlanarState<S> state{V(in[1], in[2]), V(in[3], in[4])};
    const auto r = capstep::lipm::propagate(in[0], state, V(in[5], in[6]), in[7]);
    out[0] = r.state.position.x();
    out[1] = r.state.position.y();
    out[2] = r.state.velocity.x();
    out[3] = r.state.velocity.y();
    out[4] = code<S>(r.status);
  }

  static bool draw(Rng& rng, double* in) noexcept {
    in[0] = std::sqrt(9.80665 / rng.uniform(0.2, 0.8));
    in[1] = rng.uniform(-0.1, 0.1);
    in[2] = rng.uniform(-0.1, 0.1);
    in[3] = rng.uniform(-0.6, 0.6);
    in[4] = rng.uniform(-0.6, 0.6);
    in[5] = rng.uniform(-0.05, 0.05);
    in[6] = rng.uniform(-0.05, 0.05);
    in[7] = rng.uniform(-0.3, 0.3);
    return true;
  }
};

}  // namespace capstep_fw
