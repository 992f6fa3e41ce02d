// LIPM inverse time functions (thesis 3.3 and 3.4 corrected): capstep::lipm::time_to_position
// and time_to_velocity, both roots. Inputs C [1/s], x [m], x' [m/s], z [m], target (position [m]
// or velocity [m/s]); outputs status, then per root: exists, time [s], velocity [m/s] (position
// targets) or position [m] (velocity targets).
//
// Conditioning: near a branch point (discriminant D -> 0) the time is sqrt-sensitive, and where
// c1 = u0 + w0 or c2 = u0 - w0 -> 0 a root's existence flips, so the host draws again unless
// D >= 0.01 S^2 or D <= -0.01 S^2, and |c1|, |c2| >= 0.01 S (S^2: the sum of D's squared terms).
// Then float rounding moves sqrt(D) by <= eps S^2 / (2 D) ~ 50 eps relative and E = e^{Ct} by
// <= 100 eps: dt <= 1e-5 / C ~ 3e-6 s. Tolerances: 2e-5 s + 1e-5 relative for times,
// 2e-5 + 2e-5 relative for the crossing velocity / 2e-6 m + 2e-5 relative for its position.
#pragma once

#include <capstep/lipm.hpp>

#include "case_support.hpp"

namespace capstep_fw {
namespace detail {

/// Draws C, x, x', z and the target; `velocity_target` picks what the target is.
inline bool draw_inverse_time(Rng& rng, double* in, bool velocity_target) noexcept {
  const double C = std::sqrt(9.80665 / rng.uniform(0.2, 0.8));
  in[0] = C;
  in[1] = rng.uniform(-0.1, 0.1);
  in[2] = rng.uniform(-0.6, 0.6);
  in[3] = rng.uniform(-0.05, 0.05);
  in[4] = velocity_target ? rng.uniform(-0.8, 0.8) : rng.uniform(-0.15, 0.15);
  const double u0 = in[1] - in[3], w0 = in[2] / C;
  const double target = velocity_target ? in[4] / C : in[4] - in[3];
  // Position: D = u*^2 - u0^2 + w0^2.  Velocity: D = w*^2 - w0^2 + u0^2.
  const double D =
      velocity_target ? target * target - w0 * w0 + u0 * u0 : target * target - u0 * u0 + w0 * w0;
  const double S2 = target * target + u0 * u0 + w0 * w0;
  const double S = std::sqrt(S2);
  return std::fabs(D) >= 0.01 * S2 && std::fabs(u0 + w0) >= 0.01 * S && std::fabs(u0 - w0) >= 0.01 * S;
}

template <typename S>
inline void write_crossings(const capstep::lipm::Crossings<S>& c, bool velocity_target, S* out) noexcept {
  out[0] = code<S>(c.status);
  for (int k = 0; k < 2; ++k) {
    out[1 + 3 * k] = flag<S>(c.root[k].exists);
    out[2 + 3 * k] = c.root[k].time;
    out[3 + 3 * k] = velocity_target ? c.root[k].position : c.root[k].velocity;
  }
}

}  // namespace detail

struct LipmTimeToPosition {
  static constexpr const char* name = "lipm_time_to_position";
  static constexpr int inputs = 5;
  static constexpr int outputs = 7;
  static constexpr int cases = 128;
  static constexpr Tolerance tolerance[outputs] = {exact, exact,          {2e-5f, 1e-5f}, {2e-5f, 2e-5f},
                                                   exact, {2e-5f, 1e-5f}, {2e-5f, 2e-5f}};

  template <typename S>
  static void run(const S* in, S* out) noexcept {
    const auto c =
        capstep::lipm::time_to_position(in[0], capstep::lipm::PendulumState<S>{in[1], in[2]}, in[3], in[4]);
    detail::write_crossings(c, false, out);
  }

  static bool draw(Rng& rng, double* in) noexcept { return detail::draw_inverse_time(rng, in, false); }
};

struct LipmTimeToVelocity {
  static constexpr const char* name = "lipm_time_to_velocity";
  static constexpr int inputs = 5;
  static constexpr int outputs = 7;
  static constexpr int cases = 128;
  static constexpr Tolerance tolerance[outputs] = {exact, exact,          {2e-5f, 1e-5f}, {2e-6f, 2e-5f},
                                                   exact, {2e-5f, 1e-5f}, {2e-6f, 2e-5f}};

  template <typename S>
  static void run(const S* in, S* out) noexcept {
    const auto c =
        capstep::lipm::time_to_velocity(in[0], capstep::lipm::PendulumState<S>{in[1], in[2]}, in[3], in[4]);
    detail::write_crossings(c, true, out);
  }

  static bool draw(Rng& rng, double* in) noexcept { return detail::draw_inverse_time(rng, in, true); }
};

}  // namespace capstep_fw
