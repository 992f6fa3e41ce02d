// Capture-step balance for one control cycle (thesis 3.22-3.32), derived from the pendulum ODE
// x'' = C^2 (x - Z) with the ZMP Z held until the support exchange; plus viability and optional
// Jacobians of the footstep and the remaining time with respect to the CoM state.
//
// All quantities are in the support frame (params.hpp). With w = x'/C:
//  * lateral ZMP (3.22 corrected): x(T^) = s_y under Z gives
//        Z_y = (s_y - c_y cosh(C T^) - w_y sinh(C T^)) / (1 - cosh(C T^));
//    the thesis prints the negative of this. Divided through by cosh(C T^) it is the ratio form
//        Z_y = (c_y + w_y tanh(C T^) - s_y sech(C T^)) / (tanh(C T^) tanh(C T^/2)),
//    ((cosh - 1)/cosh = tanh tanh(/2)), finite for every T^: as T^ -> inf it tends to the capture
//    point c_y + w_y (the CoM then waits on the ZMP and leaves for s_y at T^), never to inf/inf.
//    Singular as T^ -> 0 and meaningless for T^ <= 0 (overdue): the ratio is evaluated against
//    the ZMP limit first, so it saturates at the limit on the side that drives the CoM toward s_y,
//    never dividing by ~0.
//  * remaining time T (3.24 with its brackets fixed, via lipm::time_to_position): the crossing of
//    s_y moving outward (velocity sign lambda), not the earliest root. When Z_y is not clamped the
//    CoM crosses s_y at T^ by construction, with (substituting Z_y into y'(T^))
//        y'(T^) = C (s_y - c_y) / tanh(C T^/2) - c_y';
//    if that is outward it is the outward crossing (a pendulum passes a point at most twice, in
//    opposite directions), so T = T^ without root finding, which for large C T^ would lose the
//    crossing to rounding (c_1 = c_y + w_y - Z_y ~ e^{-C T^}). T = 0 (exchange now) if the
//    CoM is already beyond s_y moving outward, the time of the lateral apex if it is beyond s_y
//    moving inward and turns around before reaching it. If under Z_y it would fall back over the foot,
//    Z_y goes to the inner limit (driving the CoM outward the most); if even then it never gets
//    there, T = 0 with status never_reached: stepping at once (foot at the inner step limit)
//    turns that motion into the new step's outward motion.
//  * sagittal ZMP (3.25, capture-point form): xi(T) = Z + (xi_0 - Z) e^{CT} = s_x + s_x'/C.
//  * T is capped at 30/C (a standstill; keeps e^{CT} finite in float).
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
#include "capstep/lipm.hpp"
#include "capstep/scalar.hpp"
#include "capstep/side.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace capture_step {

/// One-step viability: can the next step (timed freely, ZMP inside the foot) still put the
/// capture point inside the region the step after it can reach?
template <typename Scalar>
struct Viability {
  bool viable;         ///< a common step time exists for both axes (exact, see viability())
  Scalar margin;       ///< [m] min over the axes of the capture point's distance from the edge of
                       ///< its viable interval, ignoring timing; negative: that axis is lost
  Scalar time_window;  ///< [s] t_hi - t_lo of the step times that work (t_lo >= min_step_time);
                       ///< negative: no common time; capped at 30/C
};

namespace detail {

/// Feasible E = e^{Ct} >= 1 for one axis: d(t) = d E + z (1 - E) with |z| <= z_max must reach
/// [lo, hi], i.e. E (d - z_max) <= hi - z_max and E (d + z_max) >= lo + z_max.
template <typename Scalar>
inline void feasible_growth(Scalar d, Scalar lo, Scalar hi, Scalar z_max, Scalar& E_lo,
                            Scalar& E_hi) noexcept {
  const Scalar a = d - z_max, b = d + z_max;
  if (a > Scalar(0)) {
    const Scalar bound = (hi - z_max) / a;
    if (bound < E_hi) E_hi = bound;
  } else if (hi - z_max < Scalar(0)) {
    E_hi = Scalar(-1);  // cannot happen for sane limits; keeps the window empty
  }
  if (b > Scalar(0)) {
    const Scalar bound = (lo + z_max) / b;
    if (bound > E_lo) E_lo = bound;
  } else if (b < Scalar(0)) {
    if (lo + z_max < Scalar(0)) {
      const Scalar bound = (lo + z_max) / b;
      if (bound < E_hi) E_hi = bound;
    } else {
      E_hi = Scalar(-1);  // d diverges below lo + z_max: unreachable
    }
  } else if (lo + z_max > Scalar(0)) {
    E_hi = Scalar(-1);  // d = -z_max stays there at best
  }
}

}  // namespace detail

/// Viability of `state_in_support` (CoM relative to the `support` foot, e.g. just after an
/// exchange; lambda = swing_sign(support)). With the capture point d = x + x'/C and the
/// ZMP z held, d(t) = z + (d - z) e^{Ct}: from inside the foot's ZMP range d can be driven
/// anywhere, from outside it only moves further out. The next footstep lands within
/// [-step_x_max, step_x_max] sagittally and at [step_y_min, step_y_max] toward lambda, and the
/// pendulum is captured on it when d lies within that foot's ZMP range, so the target intervals
/// are those widened by the ZMP limits, and (ignoring timing)
///   sagittal: margin = step_x_max + z_x - |d_x|
///   lateral (e = lambda d_y): margin = min(e + z_y, step_y_max + z_y - e);
/// e < -z_y means the CoM falls toward the support side, which only a crossover step could catch.
/// viable additionally needs one step time, no sooner than limits.min_step_time (the state is
/// taken as the start of a step), that serves both axes (time_window >= 0).
template <typename Scalar>
[[nodiscard]] inline Viability<Scalar> viability(const Params<Scalar>& params,
                                                 const lipm::PlanarState<Scalar>& state_in_support,
                                                 Side support) noexcept {
  const Limits<Scalar>& L = params.limits;
  if (!capstep::detail::all_finite(state_in_support.position, state_in_support.velocity)) {
    return {false, -Scalar(1), -Scalar(1)};
  }
  const Scalar C = params.C;
  const Scalar lambda = swing_sign<Scalar>(support);
  const Eigen::Matrix<Scalar, 2, 1> d = lipm::capture_point(C, state_in_support);
  const Scalar mx = L.step_x_max + L.zmp_x_max - std::fabs(d.x());
  const Scalar e = lambda * d.y();
  const Scalar inner = e + L.zmp_y_max;
  const Scalar outer = L.step_y_max + L.zmp_y_max - e;
  const Scalar my = inner < outer ? inner : outer;
  const Scalar m = mx < my ? mx : my;

  const Scalar t_cap = Scalar(30) / C;
  // The next step cannot land sooner than min_step_time after this exchange.
  const Scalar t_first = capstep::detail::clamp(L.min_step_time, Scalar(0), t_cap);
  const Scalar Ct_first = C * t_first;
  // e^{C t_first} and its log are constant per parameter set (Params::first_step).
  Scalar E_lo = Ct_first == params.first_step.arg ? params.first_step.exp : std::exp(Ct_first);
  Scalar E_hi = std::exp(Scalar(30));
  detail::feasible_growth(d.x(), -(L.step_x_max + L.zmp_x_max), L.step_x_max + L.zmp_x_max, L.zmp_x_max, E_lo,
                          E_hi);
  detail::feasible_growth(e, L.step_y_min - L.zmp_y_max, L.step_y_max + L.zmp_y_max, L.zmp_y_max, E_lo, E_hi);
  // Negative: the gap between the axes' windows, or how late it already is.
  const Scalar log_E_lo = E_lo == params.first_step.exp ? params.first_step.log_exp : std::log(E_lo);
  Scalar window = E_hi > Scalar(0) ? (std::log(E_hi) - log_E_lo) / C : -t_cap;
  window = capstep::detail::clamp(window, -t_cap, t_cap);
  return {window >= Scalar(0) && m >= Scalar(0), m, window};
}

/// The balance output of one cycle, in the support frame.
template <typename Scalar>
struct Balance {
  Eigen::Matrix<Scalar, 2, 1> zmp;                ///< Z [m] (3.25, 3.22 corrected), within the foot limits
  bool zmp_x_clamped;                             ///< Z_x hit its limit
  bool zmp_y_clamped;                             ///< Z_y hit its limit
  Scalar remaining_time;                          ///< T [s] until the support exchange (3.24 corrected)
  lipm::PlanarState<Scalar> end_of_step;          ///< c', c'' [m, m/s] relative to the foot (3.26-3.29)
  Eigen::Matrix<Scalar, 2, 1> footstep_from_com;  ///< F [m] (3.30, 3.31 corrected), after clamping
  Eigen::Matrix<Scalar, 2, 1> footstep;           ///< S = F + c' [m] (3.32), within the step limits
  bool footstep_clamped;                          ///< S hit a step limit (or the inner limit, forced)
  bool exchange_now;                              ///< T == 0: exchange support this cycle
  Viability<Scalar> viability;                    ///< of the state after stepping to S
  Status status;  ///< ok, step_overdue (T^ <= 0), never_reached (forced), not_capturable,
                  ///< invalid_input (NaN/Inf: ZMP 0, reference footstep), overflow (a state so
                  ///< large that propagating it leaves the Scalar's range: c' = the input state)
};

/// Jacobians with respect to the CoM state ordered (c_x, c_y, c_x', c_y').
template <typename Scalar>
using FootstepJacobian = Eigen::Matrix<Scalar, 2, 4>;
template <typename Scalar>
using TimeJacobian = Eigen::Matrix<Scalar, 1, 4>;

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

}  // namespace detail

namespace detail {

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

/// Balance for one cycle (3.22-3.32; see the file comment for the derivation and departures).
/// `com_in_support`: measured CoM state; `remaining_nominal_time` T^ [s] (3.23: set at the
/// exchange, counted down; may be <= 0); `support` the support foot (lambda = swing_sign(support),
/// side.hpp). `earliest_exchange` [s]: the
/// exchange cannot happen sooner (the controller passes what is left of limits.min_step_time; 0:
/// no bound); T is raised to it where needed. Optional outputs (null = not wanted, manif's
/// J_out_in): d S / d state (2x4) and d T / d state (1x4); rows of clamped outputs are zero, and
/// so are rows whose derivatives are out of the Scalar's range (huge states).
///
/// Step timing (limits.adjust_step_timing, not in the thesis): when the footstep for the crossing
/// time T would exceed the sagittal or the outer lateral step limit, the exchange is brought
/// forward to the latest T' in [earliest_exchange, T] whose footstep fits (bisection, then Newton;
/// the capture point only diverges with time, so the footstep grows with T'). If none fits,
/// T' = earliest_exchange.
template <typename Scalar>
[[nodiscard]] inline Balance<Scalar> balance(const Params<Scalar>& params, const Reference<Scalar>& ref,
                                             const lipm::PlanarState<Scalar>& com_in_support,
                                             Scalar remaining_nominal_time, Side support,
                                             Scalar earliest_exchange = Scalar(0),
                                             FootstepJacobian<Scalar>* J_footstep_state = nullptr,
                                             TimeJacobian<Scalar>* J_time_state = nullptr) noexcept {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec4 = Eigen::Matrix<Scalar, 1, 4>;
  const Limits<Scalar>& L = params.limits;
  const Scalar T_min =
      std::isfinite(earliest_exchange) && earliest_exchange > Scalar(0) ? earliest_exchange : Scalar(0);
  const Scalar C = params.C;
  const Scalar lambda = swing_sign<Scalar>(support);
  Balance<Scalar> out{};
  if (J_footstep_state != nullptr) J_footstep_state->setZero();
  if (J_time_state != nullptr) J_time_state->setZero();

  const lipm::PlanarState<Scalar>& c = com_in_support;
  if (!capstep::detail::all_finite(c.position, c.velocity, remaining_nominal_time, ref.exchange.position,
                                   ref.exchange.velocity)) {
    out.zmp.setZero();
    out.remaining_time = Scalar(2) * params.tau;
    out.end_of_step = ref.exchange;
    out.footstep =
        capstep::detail::all_finite(ref.footstep) ? ref.footstep : Vec2(Scalar(0), lambda * L.step_y_min);
    out.footstep_clamped = detail::clamp_footstep(L, lambda, out.footstep);
    out.footstep_from_com = out.footstep - out.end_of_step.position;
    out.viability = {false, Scalar(0), Scalar(0)};
    out.status = Status::invalid_input;
    return out;
  }
  const Scalar s_y = ref.exchange.position.y();
  const bool overdue = !(remaining_nominal_time > Scalar(0));

  // --- Lateral ZMP, 3.22 corrected, in its ratio form (file comment): num / den with
  // num = (s - c ch - w sh)/ch and den = -(ch - 1)/ch = -tanh(CT) tanh(CT/2).
  const Scalar t_nom = overdue ? Scalar(0) : remaining_nominal_time;
  const lipm::detail::HyperbolicRatios<Scalar> hn = lipm::detail::tanh_sech(C * t_nom);
  const Scalar tanh_half = std::tanh(Scalar(0.5) * C * t_nom);
  const Scalar den_y = hn.tanh * tanh_half;  // (ch - 1)/ch >= 0
  // w_y saturates (tiny C), so w_y tanh is never inf * 0.
  const Scalar w_y = lipm::detail::saturate(c.velocity.y() / C);
  const Scalar num_y = s_y * hn.sech - c.position.y() - w_y * hn.tanh;
  detail::Saturated<Scalar> zy = detail::ratio_clamped(num_y, -den_y, L.zmp_y_max);
  out.zmp_y_clamped = zy.clamped;
  Vec4 dZy = Vec4::Zero();
  if (!zy.clamped && den_y > Scalar(0)) {
    dZy(1) = Scalar(1) / den_y;            // ch / (ch - 1)
    dZy(3) = Scalar(1) / (C * tanh_half);  // sh / (C (ch - 1))
  }

  // --- Remaining time: the outward crossing of s_y under Z_y (3.24 corrected).
  const lipm::PendulumState<Scalar> lat{c.position.y(), c.velocity.y()};
  const lipm::CrossingDirection outward = lambda > Scalar(0) ? lipm::CrossingDirection::velocity_positive
                                                             : lipm::CrossingDirection::velocity_negative;
  // Unclamped: the crossing at T^ itself, if outward (file comment); dT/dstate = 0 there, since
  // Z_y moves with the state to keep it at T^.
  const Scalar v_at_nominal =
      den_y > Scalar(0) ? C * (s_y - c.position.y()) / tanh_half - c.velocity.y() : Scalar(0);
  const bool at_nominal =
      !zy.clamped && den_y > Scalar(0) && lambda * v_at_nominal > Scalar(0) && std::isfinite(v_at_nominal);
  lipm::EarliestCrossing<Scalar> cross =
      at_nominal ? lipm::EarliestCrossing<Scalar>{{true, t_nom, s_y, v_at_nominal}, Status::ok}
                 : lipm::earliest_crossing(lipm::time_to_position(C, lat, zy.value, s_y), outward);
  if (cross.status != Status::ok && zy.value != -lambda * L.zmp_y_max) {
    // Under Z_y the CoM would fall back over the foot: the ZMP goes to the inner limit, which
    // drives the CoM outward the most; only if even that cannot bring it to s_y is the exchange
    // forced.
    const lipm::EarliestCrossing<Scalar> pushed =
        lipm::earliest_crossing(lipm::time_to_position(C, lat, -lambda * L.zmp_y_max, s_y), outward);
    if (pushed.status == Status::ok) {
      cross = pushed;
      zy = {-lambda * L.zmp_y_max, true};
      out.zmp_y_clamped = true;
      dZy.setZero();
    }
  }
  // A crossing more than 30/C away (~5 s for h = 0.25 m) is capped below: it keeps e^{CT} finite
  // in float, and such a step is a standstill anyway; dT is 0 there.
  const Scalar T_cap = Scalar(30) / C;
  // dT only feeds the Jacobians: without them its cosh and sinh are not computed.
  const bool want_partials = J_footstep_state != nullptr || J_time_state != nullptr;
  Scalar T = Scalar(0);
  bool forced = false;
  Vec4 dT = Vec4::Zero();
  if (cross.status == Status::ok) {
    T = cross.crossing.time;
    const Scalar v_cross = cross.crossing.velocity;
    if (want_partials && !at_nominal && T <= T_cap &&
        std::fabs(v_cross) > capstep::detail::epsilon<Scalar>()) {
      // Implicit function G(T, state) = y(T) - s = 0, dG/dT = y'(T).
      const lipm::detail::HyperbolicPair<Scalar> ht = lipm::detail::cosh_sinh(C * T);
      Vec4 dG = (Scalar(1) - ht.cosh) * dZy;
      dG(1) += ht.cosh;
      dG(3) += ht.sinh / C;
      dT = -dG / v_cross;
    }
  } else if (lambda * (c.position.y() - s_y) >= Scalar(0)) {
    // Beyond s_y. Moving outward: the exchange is due now (T = 0). Moving inward but turning
    // around before s_y: the exchange is due at that lateral apex, y'(T) = 0, where
    // dT/dstate = -(dy'/dstate) / y''(T), y'' = C^2 (y - Z).
    if (lambda * c.velocity.y() < Scalar(0)) {
      const lipm::EarliestCrossing<Scalar> apex = lipm::velocity_apex(C, lat, zy.value);
      if (apex.status == Status::ok && apex.crossing.time > Scalar(0)) {
        T = apex.crossing.time;
        const Scalar acc = C * C * (apex.crossing.position - zy.value);
        if (want_partials && T <= T_cap && std::fabs(acc) > capstep::detail::epsilon<Scalar>()) {
          const lipm::detail::HyperbolicPair<Scalar> ht = lipm::detail::cosh_sinh(C * T);
          Vec4 dv = -C * ht.sinh * dZy;
          dv(1) += C * ht.sinh;
          dv(3) += ht.cosh;
          dT = -dv / acc;
        }
      }
    }
  } else {
    forced = true;  // it falls back over the foot: step at once
  }
  if (T > T_cap) {
    T = T_cap;
    dT.setZero();
  }
  // The swing foot cannot land before T_min (the robot's shortest step): wait for it.
  if (T < T_min) {
    T = T_min < T_cap ? T_min : T_cap;
    dT.setZero();
  }

  // --- Step timing: bring the exchange forward while the footstep would exceed the limits.
  const Scalar T_first_plan = T;
  detail::StepPlan<Scalar> plan = detail::plan_step(params, ref, c, lambda, zy.value, dZy, T, false);
  int active = -1;  // which limit fixed T' (0 sagittal, 1 lateral), for the Jacobian
  if (L.adjust_step_timing && T > T_min &&
      detail::step_excess(L, lambda, plan.footstep).maxCoeff() > Scalar(0)) {
    const detail::StepPlan<Scalar> now =
        detail::plan_step(params, ref, c, lambda, zy.value, dZy, T_min, false);
    if (detail::step_excess(L, lambda, now.footstep).maxCoeff() > Scalar(0)) {
      T = T_min;  // nothing fits: step as soon as possible, clamped
      dT.setZero();
    } else {
      Scalar lo = T_min, hi = T;
      const Scalar tol = Scalar(64) * capstep::detail::epsilon<Scalar>() * T + Scalar(1e-6) / C;
      for (int i = 0; i < 60 && hi - lo > tol; ++i) {
        const Scalar mid = Scalar(0.5) * (lo + hi);
        const detail::StepPlan<Scalar> m =
            detail::plan_step(params, ref, c, lambda, zy.value, dZy, mid, false);
        if (detail::step_excess(L, lambda, m.footstep).maxCoeff() > Scalar(0))
          hi = mid;
        else
          lo = mid;
      }
      // The limit that binds at the bracket's upper end; Newton on its excess polishes T' to full
      // precision (the Jacobian below differentiates this root), kept inside [lo, hi].
      const detail::StepPlan<Scalar> over =
          detail::plan_step(params, ref, c, lambda, zy.value, dZy, hi, false);
      const Vec2 e_hi = detail::step_excess(L, lambda, over.footstep);
      active = e_hi(0) >= e_hi(1) ? 0 : 1;
      T = lo;
      for (int i = 0; i < 4; ++i) {
        const detail::StepPlan<Scalar> at = detail::plan_step(params, ref, c, lambda, zy.value, dZy, T, true);
        const Scalar sgn = active == 0 ? capstep::detail::sign_nonzero(at.footstep.x()) : lambda;
        const Scalar g = detail::step_excess(L, lambda, at.footstep)(active);
        const Scalar dg = sgn * at.dS_dT(active);
        if (!(std::fabs(dg) > capstep::detail::epsilon<Scalar>())) break;
        const Scalar next = capstep::detail::clamp(T - g / dg, lo, hi);
        if (next == T) break;
        T = next;
      }
    }
    forced = false;
  }
  // The plan at the final T; the first one already is when T stayed (bit for bit: the same value
  // and sign) and no partials are asked for: the common cycle plans once, not twice.
  if (want_partials || !(T == T_first_plan) || std::signbit(T) != std::signbit(T_first_plan)) {
    plan = detail::plan_step(params, ref, c, lambda, zy.value, dZy, T, want_partials);
  }
  if (want_partials && active >= 0) {
    // T' solves g(T', state) = excess_k(S(T', state)) = 0: dT/dstate = -(dg/dstate)/(dg/dT).
    const Scalar sgn = active == 0 ? capstep::detail::sign_nonzero(plan.footstep.x()) : lambda;
    const Scalar dg_dT = sgn * plan.dS_dT(active);
    dT = std::fabs(dg_dT) > capstep::detail::epsilon<Scalar>()
             ? (-(sgn * plan.dS_dstate.row(active)) / dg_dT).eval()
             : Vec4::Zero().eval();
  }

  out.remaining_time = T;
  out.exchange_now = !(T > Scalar(0));
  out.zmp = plan.zmp;
  out.zmp_x_clamped = plan.zmp_x_clamped;
  out.end_of_step = plan.end;
  out.footstep = plan.footstep;
  const Vec2 unclamped = out.footstep;
  out.footstep_clamped = detail::clamp_footstep(L, lambda, out.footstep) || !plan.moving_outward;
  out.footstep_from_com = out.footstep - out.end_of_step.position;

  // Derivatives of a state so large that they leave the Scalar's range are reported as zero rows.
  if (!capstep::detail::all_finite(dT)) dT.setZero();
  if (J_time_state != nullptr) *J_time_state = dT;
  if (J_footstep_state != nullptr) {
    for (int a = 0; a < 2; ++a) {
      const bool clamped_axis = unclamped(a) != out.footstep(a) || a == active;
      J_footstep_state->row(a) =
          clamped_axis ? Vec4::Zero().eval() : (plan.dS_dstate.row(a) + plan.dS_dT(a) * dT).eval();
      if (!capstep::detail::all_finite(J_footstep_state->row(a))) J_footstep_state->row(a).setZero();
    }
  }

  // --- Viability of the state after stepping to S.
  const lipm::PlanarState<Scalar> next{out.end_of_step.position - out.footstep, out.end_of_step.velocity};
  out.viability = viability(params, next, other(support));

  if (plan.end_status != Status::ok)
    out.status = plan.end_status;
  else if (!out.viability.viable)
    out.status = Status::not_capturable;
  else if (forced)
    out.status = Status::never_reached;
  else if (overdue)
    out.status = Status::step_overdue;
  else
    out.status = Status::ok;
  return out;
}

using Balancef = Balance<float>;
using Balanced = Balance<double>;

}  // namespace capture_step
}  // namespace capstep
