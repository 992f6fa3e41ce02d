// Closed-loop capture-step walk on the two-pendulum plant: the controller at its own rate, the
// plant with RK4 at 1 kHz (split exactly at support exchanges and pushes), pushes as
// instantaneous CoM velocity changes, Gaussian noise on the measured CoM position. Used by the
// capstep_lipm_walk example and the closed-loop tests. No heap.
//
// Rules:
//  * fell: at a support exchange the true CoM state, relative to the new support foot, is not
//    capturable (capture_step::capturability: no sequence of steps, each no sooner than
//    min_step_time after the previous exchange, landing within the step limits without crossing
//    the feet, with the ZMP inside the foot, can bring it to rest; exact per axis), or the CoM is
//    more than 0.5 m from the support foot, or the controller reports invalid input. The run
//    stops.
//  * recovered (after the last push): the true CoM state at each support exchange (position and
//    velocity relative to the old support foot) is within `recover_position_tol` (5 mm) and
//    `recover_velocity_tol` (0.05 m/s) per axis of the undisturbed limit cycle's exchange state
//    (the reference s, s' for the command and side); steps_to_recover is the first exchange
//    after the push from which this holds until the end of the run; it must be <= 6 and be
//    confirmed by at least 3 exchanges in a row. Without pushes: recovered = !fell.
//  * mean_vx, mean_vy: CoM displacement between the first support exchange after half the run
//    and the last exchange on the same side (whole gait cycles), divided by the time between.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include <Eigen/Core>

#include "capstep/capture_step/capturability.hpp"
#include "capstep/capture_step/controller.hpp"
#include "capstep/capture_step/params.hpp"
#include "capstep/capture_step/reference.hpp"
#include "capstep/sim/pendulum_plant.hpp"

namespace capstep {
namespace sim {

template <typename Scalar>
struct Push {
  Scalar time;                     ///< [s]
  Eigen::Matrix<Scalar, 2, 1> dv;  ///< CoM velocity change [m/s]
};

inline constexpr int max_pushes = 16;

/// The example's robot: the capture_step::Limits defaults (DARwIn-OP class) and a shortest step
/// of 0.2 s (Limits::min_step_time, about half the nominal step 2 tau = 0.39 s). Without that
/// bound the instantaneous plant lets the walker "run" with steps of one control cycle.
template <typename Scalar>
[[nodiscard]] inline capture_step::Limits<Scalar> walk_limits() noexcept {
  capture_step::Limits<Scalar> L{};
  L.min_step_time = Scalar(0.2);
  return L;
}

template <typename Scalar>
struct WalkConfig {
  capture_step::Limits<Scalar> limits = walk_limits<Scalar>();
  capture_step::Command<Scalar> command{Scalar(0), Scalar(0)};  ///< [m/s]
  Scalar duration = Scalar(10);                                 ///< [s]
  Scalar rate = Scalar(100);                                    ///< controller rate [Hz]
  Scalar plant_rate = Scalar(1000);                             ///< RK4 rate [Hz]
  bool balance = true;
  Scalar observer_bandwidth = Scalar(60);  ///< [rad/s]
  Push<Scalar> pushes[max_pushes]{};
  int push_count = 0;
  Scalar noise = Scalar(0);  ///< sigma of the measured CoM position noise [m]
  std::uint64_t seed = 1;
  Side start_support = Side::right;             ///< the first step's support (CoM starts at its apex)
  Scalar recover_position_tol = Scalar(0.005);  ///< [m]
  Scalar recover_velocity_tol = Scalar(0.05);   ///< [m/s]
  bool measure_velocity = false;                ///< also hand the controller the true CoM velocity
  /// measure relative to both feet of the last output's step (Measurement::has_swing_foot) instead
  /// of relative to the foot the plant stands on after an exchange
  bool measure_both_feet = false;
  bool fall_when_not_capturable = true;  ///< false: only the 0.5 m rule (for studying the rule)

  bool add_push(Scalar time, Scalar dvx, Scalar dvy) noexcept {
    if (push_count >= max_pushes) return false;
    pushes[push_count++] = {time, Eigen::Matrix<Scalar, 2, 1>(dvx, dvy)};
    return true;
  }
};

template <typename Scalar>
struct WalkResult {
  bool fell = false;
  Scalar fell_time = Scalar(0);  ///< [s], when fell
  Scalar mean_vx = Scalar(0);    ///< [m/s]
  Scalar mean_vy = Scalar(0);    ///< [m/s]
  int steps = 0;
  bool recovered = false;
  int steps_to_recover = -1;      ///< -1: none (JSON null)
  int side_mismatches = 0;        ///< controller and plant disagreed on the support side
  Scalar min_margin = Scalar(1);  ///< smallest capturability margin at an exchange [m]
  Status params_status = Status::ok;
  /// The last exchange state per side (index 0: lambda = -1, 1: +1), relative to the old foot.
  lipm::PlanarState<Scalar> last_exchange[2]{};
  Eigen::Matrix<Scalar, 2, 1> last_step[2]{};
};

/// Everything a logger gets each control cycle (world frame unless named otherwise).
template <typename Scalar>
struct CycleLog {
  Scalar time;
  lipm::PlanarState<Scalar> com;         ///< true CoM
  Eigen::Matrix<Scalar, 2, 1> foot;      ///< support foot
  Eigen::Matrix<Scalar, 2, 1> zmp;       ///< commanded ZMP
  Eigen::Matrix<Scalar, 2, 1> footstep;  ///< planned landing point
  const capture_step::ControllerOutput<Scalar>* output;
};

struct NoLog {
  template <typename T>
  void operator()(const T&) const noexcept {}
};

/// Runs one closed-loop walk; `log(CycleLog)` is called after every control cycle.
template <typename Scalar, typename Log = NoLog>
WalkResult<Scalar> run_walk(const WalkConfig<Scalar>& cfg, Log&& log = Log{}) {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  WalkResult<Scalar> res;
  const capture_step::Params<Scalar> params = capture_step::make_params(cfg.limits);
  res.params_status = params.status;
  if (params.status == Status::invalid_parameter || !(cfg.rate > Scalar(0)) ||
      !(cfg.plant_rate > Scalar(0)) || !(cfg.duration > Scalar(0))) {
    res.fell = true;
    return res;
  }
  capture_step::ControllerConfig<Scalar> ccfg;
  ccfg.balance = cfg.balance;
  ccfg.observer_bandwidth = cfg.observer_bandwidth;
  capture_step::Controller<Scalar> ctl(params, ccfg);

  PendulumPlant<Scalar> plant;
  plant.C = params.C;
  plant.com = {Vec2(Scalar(0), swing_sign<Scalar>(cfg.start_support) * params.alpha), Vec2::Zero()};
  Side plant_support = cfg.start_support;
  // The CoM starts at the lateral apex of the limit cycle: half a nominal step has passed.
  const Scalar tau_out = capture_step::reference(params, cfg.command, plant_support).half_step_time;
  capture_step::ControllerOutput<Scalar> out =
      ctl.reset(plant_support, plant.com_in_support(), cfg.command, tau_out, tau_out);
  plant.zmp_offset = out.zmp;

  std::mt19937_64 rng(cfg.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  bool applied[max_pushes] = {};
  Scalar last_push = -Scalar(1);
  for (int i = 0; i < cfg.push_count; ++i) {
    if (cfg.pushes[i].time > last_push) last_push = cfg.pushes[i].time;
  }
  const Scalar dt = Scalar(1) / cfg.rate;
  const Scalar h = Scalar(1) / cfg.plant_rate;
  const Scalar half = Scalar(0.5) * cfg.duration;

  // Bookkeeping for the mean velocity and recovery.
  bool have_mark = false;
  Side mark_side = Side::right;
  Scalar mark_time = Scalar(0), end_time = Scalar(0);
  Vec2 mark_pos = Vec2::Zero(), end_pos = Vec2::Zero();
  bool have_end = false;
  int after_push = 0, good_from = -1;

  auto on_exchange = [&](Scalar t) {
    const lipm::PlanarState<Scalar> rel = plant.com_in_support();
    const Vec2 step = out.footstep;
    const int idx = index(plant_support);
    res.last_exchange[idx] = rel;
    res.last_step[idx] = step;
    if (cfg.push_count > 0 && t > last_push) {
      ++after_push;
      const capture_step::Reference<Scalar> ref = capture_step::reference(params, cfg.command, plant_support);
      const bool within =
          (rel.position - ref.exchange.position).cwiseAbs().maxCoeff() <= cfg.recover_position_tol &&
          (rel.velocity - ref.exchange.velocity).cwiseAbs().maxCoeff() <= cfg.recover_velocity_tol;
      if (!within)
        good_from = -1;
      else if (good_from < 0)
        good_from = after_push;
    }
    if (t >= half) {
      if (!have_mark) {
        have_mark = true;
        mark_side = plant_support;
        mark_time = t;
        mark_pos = plant.com.position;
      } else if (plant_support == mark_side) {
        have_end = true;
        end_time = t;
        end_pos = plant.com.position;
      }
    }
    plant.exchange(step);
    plant_support = other(plant_support);
    ++res.steps;
    const capture_step::Capturability<Scalar> v =
        capture_step::capturability(params, plant.com_in_support(), plant_support);
    const Scalar margin = v.margin_x < v.margin_y ? v.margin_x : v.margin_y;
    if (margin < res.min_margin) res.min_margin = margin;
    if (!v.capturable && cfg.fall_when_not_capturable) {
      res.fell = true;
      res.fell_time = t;
    }
  };

  Scalar t_cmd = Scalar(0);  // time of the last controller output
  const Vec2 start_pos = plant.com.position;
  while (!res.fell && t_cmd + Scalar(0.5) * dt < cfg.duration) {
    // Plant over [0, dt] in local time, split at the exchange (T <= dt, the controller's own
    // test) and at pushes.
    const Scalar T = out.remaining_time;
    const Vec2 support_foot = plant.foot;               // of the last output's step
    const Vec2 swing_foot = plant.foot + out.footstep;  // where it lands (plant.exchange)
    bool exchange_pending = T <= dt;
    const Scalar t_exchange = T > Scalar(0) ? T : Scalar(0);
    Scalar s = Scalar(0);
    while (!res.fell && s < dt) {
      Scalar s_end = s + h < dt ? s + h : dt;
      if (exchange_pending && t_exchange <= s_end) s_end = t_exchange > s ? t_exchange : s;
      for (int i = 0; i < cfg.push_count; ++i) {
        const Scalar tp = cfg.pushes[i].time - t_cmd;
        if (!applied[i] && tp <= s_end && tp >= s) s_end = tp;
      }
      if (s_end > s) plant.integrate(s_end - s);
      s = s_end;
      if (exchange_pending && s >= t_exchange) {
        exchange_pending = false;
        on_exchange(t_cmd + s);
      }
      for (int i = 0; i < cfg.push_count; ++i) {
        if (!applied[i] && cfg.pushes[i].time - t_cmd <= s) {
          applied[i] = true;
          plant.com.velocity += cfg.pushes[i].dv;
        }
      }
      if ((plant.com.position - plant.foot).norm() > Scalar(0.5) ||
          !capstep::detail::all_finite(plant.com.position)) {
        res.fell = true;
        res.fell_time = t_cmd + s;
      }
    }
    if (res.fell) break;
    t_cmd += dt;
    capture_step::Measurement<Scalar> m;
    m.com_position =
        cfg.measure_both_feet ? Vec2(plant.com.position - support_foot) : plant.com_in_support().position;
    m.com_in_swing_foot = plant.com.position - swing_foot;
    m.has_swing_foot = cfg.measure_both_feet;
    m.has_velocity = cfg.measure_velocity;
    m.com_velocity = plant.com.velocity;
    if (cfg.noise > Scalar(0)) {
      const Vec2 noise = cfg.noise * Vec2(Scalar(gauss(rng)), Scalar(gauss(rng)));
      m.com_position += noise;
      m.com_in_swing_foot += noise;
    }
    out = ctl.update(dt, m, cfg.command);
    if (out.support != plant_support) ++res.side_mismatches;
    if (out.status == Status::invalid_input || out.status == Status::invalid_parameter) {
      res.fell = true;
      res.fell_time = t_cmd;
    }
    plant.zmp_offset = out.zmp;
    const CycleLog<Scalar> entry{
        t_cmd, plant.com, plant.foot, Vec2(plant.foot + out.zmp), Vec2(plant.foot + out.footstep), &out};
    log(entry);
  }

  if (have_end && end_time > mark_time) {
    res.mean_vx = (end_pos.x() - mark_pos.x()) / (end_time - mark_time);
    res.mean_vy = (end_pos.y() - mark_pos.y()) / (end_time - mark_time);
  } else if (t_cmd > Scalar(0)) {
    res.mean_vx = (plant.com.position.x() - start_pos.x()) / t_cmd;
    res.mean_vy = (plant.com.position.y() - start_pos.y()) / t_cmd;
  }
  if (cfg.push_count == 0) {
    res.recovered = !res.fell;
  } else {
    res.recovered = !res.fell && good_from > 0 && good_from <= 6 && after_push - good_from + 1 >= 3;
    res.steps_to_recover = res.recovered ? good_from : -1;
  }
  return res;
}

/// The largest push [m/s] in direction `direction_rad` (0 = +x, pi/2 = +y) recovered at every one
/// of `phase_count` evenly spaced phases of a step (pushes after 2 s of walking), by bisection
/// over [0, upper] with `iterations` halvings. Assumes recovery is monotone in the magnitude.
template <typename Scalar>
Scalar max_recoverable_push(const WalkConfig<Scalar>& base, Scalar direction_rad, int phase_count = 8,
                            Scalar upper = Scalar(2), int iterations = 10) {
  const capture_step::Params<Scalar> params = capture_step::make_params(base.limits);
  const Scalar step_time = Scalar(2) * params.tau;
  auto recovered = [&](Scalar magnitude) {
    for (int p = 0; p < phase_count; ++p) {
      WalkConfig<Scalar> cfg = base;
      cfg.push_count = 0;
      const Scalar t_push = Scalar(2) + Scalar(2) * step_time * Scalar(p) / Scalar(phase_count);
      cfg.add_push(t_push, magnitude * std::cos(direction_rad), magnitude * std::sin(direction_rad));
      cfg.duration = t_push + Scalar(12) * step_time;
      if (!run_walk(cfg).recovered) return false;
    }
    return true;
  };
  Scalar lo = Scalar(0), hi = upper;
  if (recovered(hi)) return hi;
  for (int i = 0; i < iterations; ++i) {
    const Scalar mid = Scalar(0.5) * (lo + hi);
    if (recovered(mid))
      lo = mid;
    else
      hi = mid;
  }
  return lo;
}

}  // namespace sim
}  // namespace capstep
