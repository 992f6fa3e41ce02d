// Capture-step gait parameters alpha, delta, omega, sigma and the nominal half step time tau,
// derived from user-facing limits (thesis 3.1.1, 3.8-3.15).
//
// Frames: every capture-step quantity is expressed in the support frame (origin at the support
// foot's centre, x forward, y left). The support side lambda is +1 when the CoM and the swing
// foot are on the +y side of the support foot (right-foot support), -1 otherwise.
//
// Lateral gait, derived from the pendulum ODE with the ZMP at the foot: the CoM turns around at
// the apex y = lambda*alpha (velocity 0) and leaves at the exchange location y = lambda*x, which it
// reaches tau(x) = acosh(x/alpha)/C after the apex (3.8, 3.12, 3.21 are all this time). The
// footstep 3.31 puts the next apex again at alpha, so in the limit cycle each step is S_y = 2 s_y.
// A two-step cycle that exchanges once at omega and once at delta moves the CoM by 2 (omega - delta)
// in 2 (tau(delta) + tau(omega)), hence
//
//     V_y = (omega - delta) / (tau(delta) + tau(omega))                       (corrects 3.9)
//
// The thesis writes V_y = (omega - delta)/(t1 + t2) with t_i = 2 tau_i (3.9, 3.10, 3.13): half the
// true speed. Both relations are available (SpeedRelation); the closed-loop test measures them.
#pragma once

#include <cmath>
#include <limits>

#include "capstep/lipm.hpp"
#include "capstep/scalar.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace capture_step {

/// Which speed relation turns a lateral speed into an exchange location (see file comment).
enum class SpeedRelation : unsigned char {
  corrected,  ///< V = (x - delta)/(tau(delta) + tau(x)): the mean speed of the limit cycle
  thesis,     ///< V = (x - delta)/(2 tau(delta) + 2 tau(x)) (3.9-3.13) and the linear blend 3.20
};

/// User-facing limits; the defaults are a DARwIn-OP-class robot.
template <typename Scalar>
struct Limits {
  Scalar com_height = Scalar(0.25);           ///< h_CoM [m]
  Scalar max_velocity_x = Scalar(0.3);        ///< V_x^max [m/s]
  Scalar max_velocity_y = Scalar(0.05);       ///< V_y^max [m/s]
  Scalar lateral_offset = Scalar(0.037);      ///< delta: nominal exchange location [m]
  Scalar apex_offset = Scalar(0.02);          ///< alpha: lateral CoM apex distance from the foot [m]
  Scalar zmp_x_max = Scalar(0.03);            ///< |Z_x| limit of the foot [m]
  Scalar zmp_y_max = Scalar(0.015);           ///< |Z_y| limit of the foot [m]
  Scalar step_x_max = Scalar(0.12);           ///< |S_x| kinematic step limit [m]
  Scalar step_y_min = Scalar(0.03);           ///< lambda*S_y >= this: lateral foot separation [m]
  Scalar step_y_max = Scalar(0.20);           ///< lambda*S_y <= this [m]
  Scalar gravity = standard_gravity<Scalar>;  ///< [m/s^2]
  SpeedRelation speed_relation = SpeedRelation::corrected;
  bool adjust_step_timing = true;  ///< balance may step earlier to keep S in the limits
  /// Shortest support phase the robot can step in [s]; 0 (default): no bound, as in the thesis.
  /// Push recovery depends on it above all: a push toward the support side just after an
  /// exchange can only be caught by a step no sooner than this (capturability.hpp gives the
  /// bounds). A robot with a nominal step time 2 tau shorter than this one would report
  /// step_overdue every step.
  Scalar min_step_time = Scalar(0);
  int max_iterations = 64;  ///< bound of the fixed-point solves
};

/// e^{arg} and its log, computed once for a constant argument (NaN: none yet).
template <typename Scalar>
struct ExpAt {
  Scalar arg = std::numeric_limits<Scalar>::quiet_NaN();
  Scalar exp = std::numeric_limits<Scalar>::quiet_NaN();
  Scalar log_exp = std::numeric_limits<Scalar>::quiet_NaN();  ///< log(exp), not arg: rounding
};

/// Derived gait parameters (thesis 3.1.1).
template <typename Scalar>
struct Params {
  Limits<Scalar> limits;
  Scalar C;          ///< sqrt(g/h) [1/s] (3.7)
  Scalar alpha;      ///< apex offset [m]
  Scalar delta;      ///< exchange location at zero lateral speed [m]
  Scalar omega;      ///< exchange location at V_y^max [m] (3.10-3.13, corrected relation)
  Scalar sigma;      ///< sagittal apex speed at V_x^max for tau [m/s] (3.15)
  Scalar tau;        ///< nominal half step time, apex -> delta [s] (3.8)
  Scalar tau_omega;  ///< half step time apex -> omega [s] (3.12)
  int iterations;    ///< fixed-point iterations used for omega
  Status status;     ///< ok, invalid_parameter, not_converged (omega is the last iterate)
  /// e^{C t} at t = min_step_time clamped to [0, 30/C], for viability() (viability.hpp), every
  /// cycle; it recomputes them when C or min_step_time no longer match.
  ExpAt<Scalar> first_step{};
};

namespace detail {

/// Time from the lateral apex (alpha, at rest, ZMP at the foot) to the exchange location x > alpha
/// moving outward: tau = acosh(x/alpha)/C (3.8, 3.12, 3.21), through lipm::time_to_position.
template <typename Scalar>
inline Scalar half_step_time(Scalar C, Scalar alpha, Scalar x) noexcept {
  const lipm::EarliestCrossing<Scalar> c = lipm::earliest_crossing(
      lipm::time_to_position(C, lipm::PendulumState<Scalar>{alpha, Scalar(0)}, Scalar(0), x),
      lipm::CrossingDirection::velocity_positive);
  return c.status == Status::ok ? c.crossing.time : Scalar(0);
}

/// Result of exchange_location_for_speed().
template <typename Scalar>
struct ExchangeLocation {
  Scalar location;   ///< x [m]
  Scalar half_time;  ///< tau(x) [s]
  int iterations;
  Status status;  ///< ok or not_converged
};

/// Solves x = delta + k |V| (tau(delta) + tau(x)) by fixed-point iteration from x = delta
/// (k = 1 corrected, k = 2 thesis). The map is increasing and concave (tau grows like a log), so
/// the iterates rise monotonically to the fixed point, linearly with rate
/// k |V| / (C sqrt(x*^2 - alpha^2)); the bounded loop reports not_converged when it runs out.
template <typename Scalar>
inline ExchangeLocation<Scalar> exchange_location_for_speed(Scalar C, Scalar alpha, Scalar delta,
                                                            Scalar speed, SpeedRelation relation,
                                                            int max_iterations) noexcept {
  const Scalar k = relation == SpeedRelation::thesis ? Scalar(2) : Scalar(1);
  const Scalar tau_delta = half_step_time(C, alpha, delta);
  const Scalar v = std::fabs(speed);
  Scalar x = delta;
  Scalar tau_x = tau_delta;
  const Scalar tol = Scalar(16) * capstep::detail::epsilon<Scalar>() * delta;
  for (int i = 1; i <= max_iterations; ++i) {
    const Scalar next = delta + k * v * (tau_delta + tau_x);
    if (!std::isfinite(next)) break;
    const bool done = std::fabs(next - x) <= tol;
    x = next;
    tau_x = half_step_time(C, alpha, x);
    if (done) return {x, tau_x, i, Status::ok};
  }
  return {x, tau_x, max_iterations, Status::not_converged};
}

template <typename Scalar>
inline bool positive_finite(Scalar x) noexcept {
  return std::isfinite(x) && x > Scalar(0);
}

}  // namespace detail

/// Derives alpha, delta, omega, sigma, tau from `limits` (3.8, 3.10-3.15). Departures from the
/// thesis: omega solves the corrected speed relation unless limits.speed_relation == thesis.
/// invalid_parameter for non-positive or non-finite limits, alpha >= delta, ZMP limits that do not
/// fit the step limits, or limits whose gait is out of the Scalar's range (tau, omega or sigma not
/// finite and positive); then the outputs are those of the default limits.
template <typename Scalar>
[[nodiscard]] inline Params<Scalar> make_params(const Limits<Scalar>& limits = Limits<Scalar>{}) noexcept {
  const Limits<Scalar>& L = limits;
  const bool valid = detail::positive_finite(L.com_height) && detail::positive_finite(L.max_velocity_x) &&
                     detail::positive_finite(L.max_velocity_y) && detail::positive_finite(L.lateral_offset) &&
                     detail::positive_finite(L.apex_offset) && detail::positive_finite(L.zmp_x_max) &&
                     detail::positive_finite(L.zmp_y_max) && detail::positive_finite(L.step_x_max) &&
                     detail::positive_finite(L.step_y_min) && detail::positive_finite(L.step_y_max) &&
                     detail::positive_finite(L.gravity) && std::isfinite(L.min_step_time) &&
                     L.min_step_time >= Scalar(0) && L.apex_offset < L.lateral_offset &&
                     L.step_y_min < L.step_y_max && L.max_iterations > 0;
  const lipm::PendulumConstant<Scalar> pc = lipm::pendulum_constant(L.com_height, L.gravity);
  if (!valid || pc.status != Status::ok) {
    Params<Scalar> fallback = make_params(Limits<Scalar>{});
    fallback.status = Status::invalid_parameter;
    return fallback;
  }
  Params<Scalar> p{};
  p.limits = L;
  p.C = pc.C;
  p.alpha = L.apex_offset;
  p.delta = L.lateral_offset;
  p.tau = detail::half_step_time(p.C, p.alpha, p.delta);  // 3.8
  // sigma = C tau V_x^max / sinh(C tau) (3.15): the apex speed whose symmetric step, apex to
  // exchange in tau, covers s_x = tau V_x^max (3.14).
  const Scalar ct = p.C * p.tau;
  p.sigma = L.max_velocity_x * (ct > Scalar(0) ? ct / std::sinh(ct) : Scalar(1));  // -> V as ct -> 0
  const detail::ExchangeLocation<Scalar> w = detail::exchange_location_for_speed(
      p.C, p.alpha, p.delta, L.max_velocity_y, L.speed_relation, L.max_iterations);
  p.omega = w.location;
  p.tau_omega = w.half_time;
  p.iterations = w.iterations;
  p.status = w.status;
  // A gait out of the Scalar's range (e.g. the speed at an exchange location of 1e38 m in float:
  // lipm::time_to_position reports overflow, tau = 0) is an invalid parameter set too.
  if (!(p.tau > Scalar(0)) || !(p.tau_omega > Scalar(0)) || !std::isfinite(Scalar(2) * p.omega) ||
      !std::isfinite(p.sigma)) {
    Params<Scalar> fallback = make_params(Limits<Scalar>{});
    fallback.status = Status::invalid_parameter;
    return fallback;
  }
  p.first_step.arg = p.C * capstep::detail::clamp(L.min_step_time, Scalar(0), Scalar(30) / p.C);
  p.first_step.exp = std::exp(p.first_step.arg);
  p.first_step.log_exp = std::log(p.first_step.exp);
  return p;
}

using Limitsf = Limits<float>;
using Limitsd = Limits<double>;
using Paramsf = Params<float>;
using Paramsd = Params<double>;

}  // namespace capture_step
}  // namespace capstep
