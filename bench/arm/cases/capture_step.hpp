// The capture-step balance (thesis 3.22-3.32, corrected; capstep::capture_step::balance) and the
// whole controller update (observer + balance + step bookkeeping; Controller::update), with the
// default gait limits (kid-size: h = 0.25 m, V_x <= 0.3 m/s, V_y <= 0.05 m/s).
//
// States are drawn as the library's own benchmark does: a step's reference for a random command
// and side, the CoM on the nominal orbit at a random time of the step (from one half step before
// the lateral apex to the nominal exchange; a quarter in the last 15%), plus a push of up to 0.2 m/s on each axis.
// Tolerances (both): positions 1e-5 m, velocities 1e-4 m/s, times 1e-5 s, + 1e-4 relative; flags
// and status exact. The balance chains LIPM closed forms with C T <= ~3 (cosh <= 10) and the
// 3.22 ZMP solve, so float rounding gives ~1e-6 m where the problem is well-conditioned; near
// T -> 0 (3.22 divides by 1 - cosh CT), at the ZMP/step clamps and at the bisection that moves
// the step earlier, the host's conditioning filter (case_support.hpp) drops the case.
#pragma once

#include <capstep/capture_step/balance.hpp>
#include <capstep/capture_step/controller.hpp>
#include <capstep/capture_step/params.hpp>
#include <capstep/capture_step/reference.hpp>

#include "case_support.hpp"

namespace capstep_fw {
namespace detail {

inline constexpr Tolerance position{1e-5f, 1e-4f};
inline constexpr Tolerance velocity{1e-4f, 1e-4f};
inline constexpr Tolerance duration{1e-5f, 1e-4f};

/// in[0..7] = vx, vy command [m/s], side, CoM x, y [m], x', y' [m/s] in the support frame, T^ [s].
inline void draw_gait_state(Rng& rng, double* in) noexcept {
  namespace cs = capstep::capture_step;
  static const cs::Params<double> p = cs::make_params<double>();
  const double side = rng.uniform(0.0, 1.0) < 0.5 ? 1.0 : -1.0;
  const cs::Command<double> command{rng.uniform(-0.3, 0.3), rng.uniform(-0.05, 0.05)};
  const cs::Reference<double> ref = cs::reference(p, command, capstep::support_from_swing_sign(side));
  // A quarter of the states close to the exchange, so some updates exchange support.
  const double t =
      (rng.uniform(0.0, 1.0) < 0.25 ? rng.uniform(0.85, 1.0) : rng.uniform(-1.0, 0.85)) * ref.half_step_time;
  const capstep::lipm::PlanarState<double> apex{Eigen::Vector2d(0.0, side * p.alpha),
                                                Eigen::Vector2d(ref.apex_velocity_x, 0.0)};
  const auto com = capstep::lipm::propagate(p.C, apex, Eigen::Vector2d::Zero().eval(), t).state;
  in[0] = command.vx;
  in[1] = command.vy;
  in[2] = side;
  in[3] = com.position.x();
  in[4] = com.position.y();
  in[5] = com.velocity.x() + rng.uniform(-0.2, 0.2);
  in[6] = com.velocity.y() + rng.uniform(-0.2, 0.2);
  in[7] = ref.half_step_time - t;
}

template <typename S>
capstep::lipm::PlanarState<S> com_state(const S* in) noexcept;

/// True when a footstep [m] for swing side `side` sits within 1e-4 m of a step limit. There the
/// earlier-step bisection and its Newton polish land the footstep on the limit itself, so whether
/// the clamp then fires (the balance's footstep_clamped flag) is decided by rounding:
/// `include_on_limit` rejects those too (for components that output the flag). A footstep clamped
/// onto the limit has the same value in both precisions, and whether its clamp is robust the
/// perturbation filter checks, so components that output only values keep footsteps exactly on
/// a limit and drop only the ones just inside it.
inline bool footstep_near_limit(const Eigen::Vector2d& footstep, double side,
                                bool include_on_limit) noexcept {
  const capstep::capture_step::Limits<double> L;
  const double lateral = side * footstep.y();
  const double distance[3] = {std::fabs(std::fabs(footstep.x()) - L.step_x_max),
                              std::fabs(lateral - L.step_y_min), std::fabs(lateral - L.step_y_max)};
  for (const double d : distance) {
    if ((include_on_limit || d > 1e-12) && d < 1e-4) return true;
  }
  return false;
}

template <typename S>
capstep::lipm::PlanarState<S> com_state(const S* in) noexcept {
  using V = Eigen::Matrix<S, 2, 1>;
  return {V(in[3], in[4]), V(in[5], in[6])};
}

/// Starts `controller` on the drawn step (in[0..7], see draw_gait_state).
template <typename S>
void reset_controller(capstep::capture_step::Controller<S>& controller, const S* in) noexcept {
  (void)controller.reset(capstep::support_from_swing_sign(in[2]), com_state(in),
                         capstep::capture_step::Command<S>{in[0], in[1]}, in[7]);
}

}  // namespace detail

/// Balance for one cycle; the reference (once per step) is prepared untimed.
struct CaptureBalance {
  static constexpr const char* name = "capture_balance";
  static constexpr int inputs = 8;
  static constexpr int outputs = 14;
  static constexpr int cases = 128;
  static constexpr Tolerance tolerance[outputs] = {detail::position,
                                                   detail::position,
                                                   detail::duration,
                                                   detail::position,
                                                   detail::position,
                                                   detail::position,
                                                   detail::position,
                                                   detail::velocity,
                                                   detail::velocity,
                                                   exact,
                                                   exact,
                                                   exact,
                                                   exact,
                                                   exact};

  template <typename S>
  struct State {
    capstep::capture_step::Params<S> params = capstep::capture_step::make_params<S>();
    capstep::capture_step::Reference<S> reference{};
  };

  template <typename S>
  static void prepare(const S* in, State<S>& state) noexcept {
    state.reference =
        capstep::capture_step::reference(state.params, capstep::capture_step::Command<S>{in[0], in[1]},
                                         capstep::support_from_swing_sign(in[2]));
  }

  template <typename S>
  static void run(State<S>& state, const S* in, S* out) noexcept {
    const auto b = capstep::capture_step::balance(state.params, state.reference, detail::com_state(in), in[7],
                                                  capstep::support_from_swing_sign(in[2]));
    out[0] = b.zmp.x();
    out[1] = b.zmp.y();
    out[2] = b.remaining_time;
    out[3] = b.footstep.x();
    out[4] = b.footstep.y();
    out[5] = b.end_of_step.position.x();
    out[6] = b.end_of_step.position.y();
    out[7] = b.end_of_step.velocity.x();
    out[8] = b.end_of_step.velocity.y();
    out[9] = code<S>(b.status);
    out[10] = flag<S>(b.zmp_x_clamped);
    out[11] = flag<S>(b.zmp_y_clamped);
    out[12] = flag<S>(b.footstep_clamped);
    out[13] = flag<S>(b.exchange_now);
  }

  static bool draw(Rng& rng, double* in) noexcept {
    detail::draw_gait_state(rng, in);
    State<double> state;
    prepare(in, state);
    double out[outputs];
    run(state, in, out);
    return !detail::footstep_near_limit(Eigen::Vector2d(out[3], out[4]), in[2], true);
  }
};

/// One Controller::update at 100 Hz from a controller reset into the drawn step state (reset is
/// untimed): observer prediction and correction with a measured position near the estimate,
/// support exchange when due, balance.
struct CaptureController {
  static constexpr const char* name = "capture_controller_update";
  static constexpr int inputs = 10;
  static constexpr int outputs = 13;
  static constexpr int cases = 128;
  static constexpr Tolerance tolerance[outputs] = {detail::position,
                                                   detail::position,
                                                   detail::position,
                                                   detail::position,
                                                   detail::duration,
                                                   detail::position,
                                                   detail::position,
                                                   detail::velocity,
                                                   detail::velocity,
                                                   {1e-5f, 1e-4f},
                                                   exact,
                                                   exact,
                                                   exact};

  template <typename S>
  struct State {
    capstep::capture_step::Controller<S> controller{capstep::capture_step::make_params<S>()};
  };

  template <typename S>
  static void prepare(const S* in, State<S>& state) noexcept {
    detail::reset_controller(state.controller, in);
  }

  template <typename S>
  static void run(State<S>& state, const S* in, S* out) noexcept {
    capstep::capture_step::Measurement<S> m;
    m.com_position = Eigen::Matrix<S, 2, 1>(in[8], in[9]);
    const auto o = state.controller.update(S(0.01), m, capstep::capture_step::Command<S>{in[0], in[1]});
    out[0] = o.zmp.x();
    out[1] = o.zmp.y();
    out[2] = o.footstep.x();
    out[3] = o.footstep.y();
    out[4] = o.remaining_time;
    out[5] = o.com_estimate.position.x();
    out[6] = o.com_estimate.position.y();
    out[7] = o.com_estimate.velocity.x();
    out[8] = o.com_estimate.velocity.y();
    out[9] = o.phase;
    out[10] = flag<S>(o.exchanged);
    out[11] = code<S>(o.status);
    out[12] = capstep::swing_sign<S>(o.support);
  }

  static bool draw(Rng& rng, double* in) noexcept {
    detail::draw_gait_state(rng, in);
    // The measurement 10 ms later: the state moved on by its velocity, plus up to 2 mm of noise.
    in[8] = in[3] + 0.01 * in[5] + rng.uniform(-0.002, 0.002);
    in[9] = in[4] + 0.01 * in[6] + rng.uniform(-0.002, 0.002);
    State<double> state;
    prepare(in, state);
    double out[outputs];
    run(state, in, out);
    return !detail::footstep_near_limit(Eigen::Vector2d(out[2], out[3]), out[12], false);
  }
};

}  // namespace capstep_fw
