// Capture-step balance for one control cycle (thesis 3.22-3.32), derived from the pendulum ODE
// x'' = C^2 (x - Z) with the ZMP Z held until the support exchange: the lateral ZMP, the remaining
// time and the step timing; plus viability and optional Jacobians of the footstep and the remaining
// time with respect to the CoM state. Include this header; it includes its parts:
// capture_step/step_plan.hpp (the step planned for an exchange time: sagittal ZMP, end-of-step
// state, footstep; 3.25-3.32) and capture_step/viability.hpp (one-step viability).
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
//  * T is capped at 30/C (a standstill; keeps e^{CT} finite in float).
//  * sagittal ZMP (3.25), end-of-step state (3.26-3.29), footstep F (3.30, 3.31) and S = F + c'
//    (3.32) for that T: step_plan.hpp. When S would exceed a step limit, balance() brings the
//    exchange forward (not in the thesis).
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "capstep/capture_step/params.hpp"
#include "capstep/capture_step/reference.hpp"
#include "capstep/capture_step/step_plan.hpp"
#include "capstep/capture_step/viability.hpp"
#include "capstep/lipm.hpp"
#include "capstep/scalar.hpp"
#include "capstep/side.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace capture_step {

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

/// Balance for one cycle (3.22-3.32; see the file comments here and in step_plan.hpp for the
/// derivation and departures).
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
