// Capture-step reference: the desired support-exchange state s, s' and the half step time for a
// velocity command (thesis 3.16-3.21), computed once per step.
//
// Lateral (3.16, 3.17, 3.20, 3.21): on the step whose swing side lambda equals sgn(V_y) the CoM
// leaves at lambda*xi, on the other at lambda*delta; s_y' = lambda C sqrt(s_y^2 - alpha^2) is the
// speed after tau(x) from the apex. Departure: xi solves the corrected speed relation (params.hpp)
// instead of the linear blend 3.20, so the limit cycle moves at V_y.
//
// Sagittal (3.18, 3.19): the CoM passes over the foot (x = 0) with the apex speed v at the lateral
// apex and leaves at s_x = v/C sinh(C tau_out), s_x' = v cosh(C tau_out). The footstep 3.30 keeps v
// across the exchange (the next apex comes tau_out after it), so a two-step cycle covers
// 2 v/C (sinh(C tau_delta) + sinh(C tau_xi)) in 2 (tau_delta + tau_xi). Departure: v is chosen so
// this equals V_x; the thesis' v = sigma V_x / V_x^max (3.15, 3.18) is exact only for V_y = 0.
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "capstep/capture_step/params.hpp"
#include "capstep/lipm.hpp"
#include "capstep/scalar.hpp"
#include "capstep/side.hpp"
#include "capstep/status.hpp"
#include "capstep/velocity_command.hpp"

namespace capstep {
namespace capture_step {

/// Walking velocity command in the walking (support-foot-aligned) frame: the walker's type
/// (velocity_command.hpp); the reference reads vx and vy [m/s] and passes vyaw on.
template <typename Scalar>
using Command = VelocityCommand<Scalar>;

/// The reference of one step, in the support frame.
template <typename Scalar>
struct Reference {
  lipm::PlanarState<Scalar> exchange;    ///< s [m], s' [m/s] (3.16-3.19)
  Scalar half_step_time;                 ///< tau_out: lateral apex -> exchange [s] (3.21)
  Scalar apex_velocity_x;                ///< v: sagittal speed over the foot [m/s]
  Eigen::Matrix<Scalar, 2, 1> footstep;  ///< nominal S = 2 s [m] (3.30-3.32 on the reference)
  Command<Scalar> command;               ///< the command actually used (after clamping)
  bool command_clamped;                  ///< the requested command exceeded the limits
  Status status;                         ///< ok, invalid_input (NaN command: zero used), not_converged
  /// tanh(tanh_arg), tanh_arg = C tau_out: the footstep's 3.30 factor, which balance needs every
  /// cycle of the step (NaN: not computed; balance then evaluates it).
  Scalar tanh_arg = std::numeric_limits<Scalar>::quiet_NaN();
  Scalar tanh_value = std::numeric_limits<Scalar>::quiet_NaN();
};

/// The reference for `command` on a step with the `support` foot (lambda = swing_sign(support),
/// side.hpp). Commands beyond V^max, or whose nominal steps would exceed step_x_max, are
/// clamped (command_clamped).
template <typename Scalar>
[[nodiscard]] inline Reference<Scalar> reference(const Params<Scalar>& params,
                                                 const Command<Scalar>& requested, Side support) noexcept {
  using capstep::detail::clamp;
  const Limits<Scalar>& L = params.limits;
  const Scalar lambda = swing_sign<Scalar>(support);
  Reference<Scalar> out{};
  out.status = Status::ok;
  Command<Scalar> cmd = requested;
  if (!capstep::detail::all_finite(cmd.vx, cmd.vy, cmd.vyaw)) {
    cmd = {Scalar(0), Scalar(0), Scalar(0)};
    out.status = Status::invalid_input;
  }
  Command<Scalar> used{clamp(cmd.vx, -L.max_velocity_x, L.max_velocity_x),
                       clamp(cmd.vy, -L.max_velocity_y, L.max_velocity_y), cmd.vyaw};
  bool clamped = used.vx != cmd.vx || used.vy != cmd.vy;

  // Lateral exchange location xi on the step toward sgn(V_y) (3.20 or its correction).
  const Scalar C = params.C;
  Scalar xi = params.delta;
  Scalar tau_xi = params.tau;
  if (L.speed_relation == SpeedRelation::thesis) {
    xi = params.delta + std::fabs(used.vy) / L.max_velocity_y * (params.omega - params.delta);
    tau_xi = detail::half_step_time(C, params.alpha, xi);  // 3.21
  } else if (used.vy != Scalar(0)) {
    const detail::ExchangeLocation<Scalar> e = detail::exchange_location_for_speed(
        C, params.alpha, params.delta, used.vy, L.speed_relation, L.max_iterations);
    xi = e.location;
    tau_xi = e.half_time;
    if (e.status != Status::ok && out.status == Status::ok) out.status = e.status;
  }
  const bool toward_speed = used.vy != Scalar(0) && (used.vy > Scalar(0)) == (lambda > Scalar(0));
  const Scalar exit = toward_speed ? xi : params.delta;  // 3.16
  const Scalar tau_out = toward_speed ? tau_xi : params.tau;

  // Sagittal apex speed v.
  const Scalar sinh_delta = std::sinh(C * params.tau);
  const Scalar sinh_xi = std::sinh(C * tau_xi);
  Scalar v = L.speed_relation == SpeedRelation::thesis
                 ? params.sigma * (used.vx / L.max_velocity_x)  // 3.18, 3.19
                 : used.vx * (sinh_delta + sinh_xi > Scalar(0)  // -> V_x as C tau -> 0
                                  ? C * (params.tau + tau_xi) / (sinh_delta + sinh_xi)
                                  : Scalar(1));
  // The longer of the two steps, 2 v/C sinh(C max(tau)), must fit the sagittal step limit.
  // (|used.vx / V_x^max| <= 1 and the ratio in the corrected form is <= 1, so |v| <= max(sigma,
  // V_x^max) is finite; v_max may underflow to 0, then v and V_x are clamped to 0.)
  const Scalar v_max = L.step_x_max * C / (Scalar(2) * (sinh_xi > sinh_delta ? sinh_xi : sinh_delta));
  if (std::fabs(v) > v_max) {
    const Scalar scale = v_max / std::fabs(v);
    v = std::copysign(v_max, v);
    used.vx *= scale;
    clamped = true;
  }

  // s, s' = the state tau_out after the apex (0, lambda alpha) with speed (v, 0), ZMP at the foot.
  const lipm::PlanarState<Scalar> apex{Eigen::Matrix<Scalar, 2, 1>(Scalar(0), lambda * params.alpha),
                                       Eigen::Matrix<Scalar, 2, 1>(v, Scalar(0))};
  const auto s = lipm::propagate(C, apex, Eigen::Matrix<Scalar, 2, 1>::Zero().eval(), tau_out);
  out.exchange = s.state;
  // Snap the lateral exit to the exact location (propagation rounds): s_y = lambda x (3.16).
  out.exchange.position.y() = lambda * exit;
  out.half_step_time = tau_out;
  out.tanh_arg = C * tau_out;
  out.tanh_value = std::tanh(out.tanh_arg);
  out.apex_velocity_x = v;
  out.footstep = Eigen::Matrix<Scalar, 2, 1>(lipm::detail::saturate(Scalar(2) * out.exchange.position.x()),
                                             lipm::detail::saturate(Scalar(2) * out.exchange.position.y()));
  out.command = used;
  out.command_clamped = clamped;
  return out;
}

using Commandf = Command<float>;
using Commandd = Command<double>;
using Referencef = Reference<float>;
using Referenced = Reference<double>;

}  // namespace capture_step
}  // namespace capstep
