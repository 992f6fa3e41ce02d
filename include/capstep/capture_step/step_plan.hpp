// The step the capture-step balance plans for a support exchange after T (capture_step::detail):
// the sagittal ZMP, the end-of-step state, the footstep, and the footstep against the step limits
// (thesis 3.25-3.32). Part of capture_step/balance.hpp, whose balance() chooses T.
//
// All quantities are in the support frame (params.hpp). With w = x'/C:
//  * sagittal ZMP (3.25, capture-point form): xi(T) = Z + (xi_0 - Z) e^{CT} = s_x + s_x'/C.
//  * end-of-step state (3.26-3.29) = lipm::propagate under the clamped Z for T. Departures: it is
//    relative to the foot (the thesis' 3.26/3.28 omit "+Z", i.e. give it relative to the ZMP,
//    which S = F + c' cannot use), and 3.28's c_y/C is w_y.
//  * footstep F (from the end-of-step CoM): F_x = (c_x''/C) tanh(C tau) (3.30) puts the next
//    sagittal apex tau after the exchange; F_y = lambda sqrt(c_y''^2/C^2 + alpha^2) (3.31 with
//    its bracket fixed) puts the next lateral apex at alpha. If the CoM still moves inward at the
//    exchange (forced exchange), F_y is meaningless and the foot goes to the inner step limit.
//  * S = F + c' (3.32), clamped to the step limits (footstep_clamped). Not in the thesis: when
//    S would exceed a limit, the exchange is brought forward (see balance()), so timing absorbs
//    what the clamped ZMP and the step limits cannot.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "capstep/capture_step/params.hpp"
#include "capstep/capture_step/reference.hpp"
#include "capstep/lipm/pendulum.hpp"
#include "capstep/lipm/hyperbolic.hpp"
#include "capstep/lipm/propagate.hpp"
#include "capstep/lipm/capture_point.hpp"
#include "capstep/scalar.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace capture_step {

namespace detail {

/// num / den for den <= 0, saturated to +-limit without dividing when |num/den| >= limit.
/// Returns the value and whether it saturated; num == den == 0 gives 0.
template <typename Scalar>
struct Saturated {
  Scalar value;
  bool clamped;
};
template <typename Scalar>
inline Saturated<Scalar> ratio_clamped(Scalar num, Scalar den_nonpositive, Scalar limit) noexcept {
  const Scalar mag = -den_nonpositive;  // >= 0
  if (num == Scalar(0)) return {Scalar(0), false};
  if (std::fabs(num) >= limit * mag) return {num > Scalar(0) ? -limit : limit, true};
  return {-num / mag, false};
}

/// S clamped to the step limits for swing side lambda; returns whether it changed.
template <typename Scalar>
inline bool clamp_footstep(const Limits<Scalar>& L, Scalar lambda,
                           Eigen::Matrix<Scalar, 2, 1>& footstep) noexcept {
  using capstep::detail::clamp;
  const Scalar x = clamp(footstep.x(), -L.step_x_max, L.step_x_max);
  const Scalar y = lambda * clamp(lambda * footstep.y(), L.step_y_min, L.step_y_max);
  const bool changed = x != footstep.x() || y != footstep.y();
  footstep = Eigen::Matrix<Scalar, 2, 1>(x, y);
  return changed;
}

/// The step planned for an exchange after T [s]: sagittal ZMP (3.25), end-of-step state
/// (3.26-3.29), footstep F (3.30, 3.31) and S = F + c' (3.32), unclamped; plus, when `with_partials`,
/// the partial derivatives of S with respect to the state at fixed T (dS_dstate) and to T (dS_dT).
template <typename Scalar>
struct StepPlan {
  Eigen::Matrix<Scalar, 2, 1> zmp;
  bool zmp_x_clamped;
  lipm::PlanarState<Scalar> end;
  Status end_status;
  Eigen::Matrix<Scalar, 2, 1> footstep;  // S, unclamped
  bool moving_outward;                   // lambda c_y'' > 0 at the exchange
  Eigen::Matrix<Scalar, 2, 4> dS_dstate;
  Eigen::Matrix<Scalar, 2, 1> dS_dT;
};

template <typename Scalar>
inline StepPlan<Scalar> plan_step(const Params<Scalar>& params, const Reference<Scalar>& ref,
                                  const lipm::PlanarState<Scalar>& c, Scalar lambda, Scalar zmp_y,
                                  const Eigen::Matrix<Scalar, 1, 4>& dZy, Scalar T,
                                  bool with_partials) noexcept {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec4 = Eigen::Matrix<Scalar, 1, 4>;
  const Limits<Scalar>& L = params.limits;
  const Scalar C = params.C;
  StepPlan<Scalar> p{};
  // Sagittal ZMP, 3.25: Z = (xi_s - E xi_0) / (1 - E), E = e^{CT}.
  const Scalar CT = C * T;
  const Scalar E = std::exp(CT);
  const Scalar em = std::expm1(std::fabs(CT));  // also propagate's cosh and sinh below
  const Scalar den_x = std::signbit(CT) ? -std::expm1(CT) : -em;
  // Capture points saturate at +-max() (lipm::capture_point), so xi_s - E xi_0 is never inf - inf.
  const Scalar xi0 = lipm::capture_point(C, lipm::PendulumState<Scalar>{c.position.x(), c.velocity.x()});
  const Scalar xis = lipm::capture_point(
      C, lipm::PendulumState<Scalar>{ref.exchange.position.x(), ref.exchange.velocity.x()});
  const Saturated<Scalar> zx = ratio_clamped(xis - E * xi0, den_x, L.zmp_x_max);
  p.zmp = Vec2(zx.value, zmp_y);
  p.zmp_x_clamped = zx.clamped;
  lipm::PropagationCache<Scalar> hyperbolic;
  hyperbolic.set_from_expm1(CT, em);
  const auto end = lipm::propagate(C, c, p.zmp, T, &hyperbolic);
  p.end = end.state;
  p.end_status = end.status;
  const Vec2& cp = p.end.position;
  const Vec2& cv = p.end.velocity;
  const Scalar C_tau = C * ref.half_step_time;
  const Scalar tanh_tau = C_tau == ref.tanh_arg ? ref.tanh_value : std::tanh(C_tau);
  // At rest (the lateral apex) counts as outward: F_y = lambda alpha is then the right footstep.
  p.moving_outward = lambda * cv.y() >= -std::sqrt(capstep::detail::epsilon<Scalar>()) * C * params.alpha;
  const Scalar root = std::sqrt(cv.y() * cv.y() / (C * C) + params.alpha * params.alpha);
  const Vec2 F(cv.x() / C * tanh_tau, p.moving_outward ? lambda * root : lambda * L.step_y_min - cp.y());
  p.footstep = F + cp;
  if (!with_partials) return p;

  Vec4 dZx = Vec4::Zero();
  Scalar dZx_dT = Scalar(0);
  if (!zx.clamped && den_x < Scalar(0)) {
    const Scalar dZ_dxi0 = E / (E - Scalar(1));
    dZx(0) = dZ_dxi0;
    dZx(2) = dZ_dxi0 / C;
    dZx_dT = C * E * (xis - xi0) / (den_x * den_x);
  }
  const lipm::detail::HyperbolicPair<Scalar> ht = lipm::detail::cosh_sinh(C * T);
  const Vec4 dZ[2] = {dZx, dZy};
  const Scalar dZ_dT[2] = {dZx_dT, Scalar(0)};
  for (int a = 0; a < 2; ++a) {
    // c'_a = Z + (c - Z) ch + (c'/C) sh,  c''_a = C (c - Z) sh + c' ch; d/dT gives c'' and C^2 (c' - Z).
    Vec4 dpos = (Scalar(1) - ht.cosh) * dZ[a];
    dpos(a) += ht.cosh;
    dpos(a + 2) += ht.sinh / C;
    Vec4 dvel = -C * ht.sinh * dZ[a];
    dvel(a) += C * ht.sinh;
    dvel(a + 2) += ht.cosh;
    const Scalar dpos_dT = (Scalar(1) - ht.cosh) * dZ_dT[a] + cv(a);
    const Scalar dvel_dT = -C * ht.sinh * dZ_dT[a] + C * C * (cp(a) - p.zmp(a));
    Scalar dF_dvel = Scalar(0);  // F_x = c''_x tanh/C; F_y = lambda sqrt(c''^2/C^2 + alpha^2)
    if (a == 0) dF_dvel = tanh_tau / C;
    if (a == 1 && p.moving_outward) dF_dvel = lambda * cv.y() / (C * C * root);
    if (a == 1 && !p.moving_outward) {  // S_y = lambda step_y_min: constant
      p.dS_dstate.row(a).setZero();
      p.dS_dT(a) = Scalar(0);
      continue;
    }
    p.dS_dstate.row(a) = dF_dvel * dvel + dpos;
    p.dS_dT(a) = dF_dvel * dvel_dT + dpos_dT;
  }
  return p;
}

/// How far S exceeds the limits that stepping earlier can fix (|S_x| and the outer lateral
/// limit); <= 0 when within them. Component 0: sagittal, 1: lateral.
template <typename Scalar>
inline Eigen::Matrix<Scalar, 2, 1> step_excess(const Limits<Scalar>& L, Scalar lambda,
                                               const Eigen::Matrix<Scalar, 2, 1>& S) noexcept {
  return Eigen::Matrix<Scalar, 2, 1>(std::fabs(S.x()) - L.step_x_max, lambda * S.y() - L.step_y_max);
}

}  // namespace detail

}  // namespace capture_step
}  // namespace capstep
