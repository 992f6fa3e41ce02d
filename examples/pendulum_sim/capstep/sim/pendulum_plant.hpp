// The simulated plant of the capture-step model: two uncoupled linear inverted pendulums
// (sagittal, lateral) over a point foot with a ZMP offset, integrated with classical RK4 (an
// oracle independent of lipm's closed forms), with instantaneous support exchange.
#pragma once

#include <Eigen/Core>

#include "capstep/lipm.hpp"

namespace capstep {
namespace sim {

/// One RK4 step of x'' = C^2 (x - zmp) over h [s], both axes, ZMP held (world frame).
template <typename Scalar>
[[nodiscard]] inline lipm::PlanarState<Scalar> rk4_step(Scalar C, const lipm::PlanarState<Scalar>& s,
                                                        const Eigen::Matrix<Scalar, 2, 1>& zmp,
                                                        Scalar h) noexcept {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  const Scalar C2 = C * C;
  auto acc = [&](const Vec2& x) -> Vec2 { return C2 * (x - zmp); };
  const Vec2 k1x = s.velocity, k1v = acc(s.position);
  const Vec2 k2x = s.velocity + Scalar(0.5) * h * k1v, k2v = acc(s.position + Scalar(0.5) * h * k1x);
  const Vec2 k3x = s.velocity + Scalar(0.5) * h * k2v, k3v = acc(s.position + Scalar(0.5) * h * k2x);
  const Vec2 k4x = s.velocity + h * k3v, k4v = acc(s.position + h * k3x);
  return {s.position + h / Scalar(6) * (k1x + Scalar(2) * k2x + Scalar(2) * k3x + k4x),
          s.velocity + h / Scalar(6) * (k1v + Scalar(2) * k2v + Scalar(2) * k3v + k4v)};
}

/// RK4 over `duration` [s] in steps of at most `h` [s] (the last one shorter).
template <typename Scalar>
[[nodiscard]] inline lipm::PlanarState<Scalar> rk4_integrate(Scalar C, lipm::PlanarState<Scalar> s,
                                                             const Eigen::Matrix<Scalar, 2, 1>& zmp,
                                                             Scalar duration, Scalar h) noexcept {
  Scalar t = Scalar(0);
  while (t < duration) {
    const Scalar step = duration - t < h ? duration - t : h;
    s = rk4_step(C, s, zmp, step);
    t += step;
  }
  return s;
}

/// The plant: CoM state and support foot in the world frame, ZMP offset from the support foot.
template <typename Scalar>
struct PendulumPlant {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  Scalar C = Scalar(1);                                       ///< [1/s]
  lipm::PlanarState<Scalar> com{Vec2::Zero(), Vec2::Zero()};  ///< world [m, m/s]
  Vec2 foot = Vec2::Zero();                                   ///< support foot, world [m]
  Vec2 zmp_offset = Vec2::Zero();                             ///< ZMP relative to the foot [m]

  void integrate(Scalar h) noexcept { com = rk4_step(C, com, Vec2(foot + zmp_offset), h); }
  /// Instantaneous support exchange: the swing foot lands at `step` from the support foot; the
  /// ZMP goes to the new foot's centre until the controller says otherwise.
  void exchange(const Vec2& step) noexcept {
    foot += step;
    zmp_offset.setZero();
  }
  lipm::PlanarState<Scalar> com_in_support() const noexcept { return {com.position - foot, com.velocity}; }
};

}  // namespace sim
}  // namespace capstep
