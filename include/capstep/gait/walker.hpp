// The reference walker: capstep's components composed into one per-cycle update, joint angles and
// IMU in, 12 joint targets out. Its stages, each in its own header:
//
//   measured q, valid mask --JointReadings (joint_readings.hpp)--> last valid q
//   q, IMU --estimate_com (com_estimator.hpp)--> CoM relative to the support sole
//   command --CommandFilter (command.hpp), StrideFeedback (stride_feedback.hpp)-->
//   capture_step::Controller --ZMP, footstep, remaining time, phase-->
//   generate_motion (motion.hpp) --sole poses in the torso frame--> LegSolver (leg_solver.hpp)
//   --> targets --JointSpeedLimit (joint_speed_limit.hpp), gravity_feedforward
//   (gravity_feedforward.hpp)--> joint targets
//
// The controller owns the support exchange: the walker measures the CoM relative to both soles
// and the controller takes the one relative to its support after the cycle (it alone decides
// when the exchange falls), re-expresses its pendulum in the new, turned support frame and says
// what the exchange was (ControllerOutput::exchanged, last_step, last_step_yaw). Its pendulum
// (the complementary observer: propagated under the commanded ZMP, pulled toward the measured
// CoM by measurement_weight per cycle) is the one it plans with, and the CoM the motion generator
// places is that pendulum propagated a lookahead ahead: with stiff position servos the CoM then
// follows it, so the real ZMP is close to the commanded one. The mass model's CoM offset in the
// torso is refreshed every cycle from the CoM estimate's FK pass of the measured joints (one FK
// pass per cycle; the gravity feed-forward, when on, recurses over the new targets in each frame's
// own axes instead of a second FK pass).
// States (state_machine.hpp, the walker's only state): standing (both feet down, CoM between
// them), starting (the CoM shifts quasi-statically to the first support foot's lateral apex),
// walking, stopping (walk in place for stop_steps steps), settling (the CoM shifts back between
// the feet), fallen, joint_fault and frozen (hold the last targets). A joint reading that is
// missing (WalkerInput::joint_valid) is replaced by its last valid one for at most
// WalkerParams::max_stale_time; a leg joint missing longer puts the walker in joint_fault.
// Turning: each swing foot lands turned by V_theta times the step time; the torso takes half of
// each turn (motion.hpp). The controller itself is planar and does not rotate its
// frame at an exchange: the measurement, taken in the turned support frame, corrects it.
// The feedbacks on what the servos really did (not in the thesis) are off by default and on where
// gait::derive_walker_params finds a robot needs them: the stride feedbacks, motion.tilt_feedback
// (the swing sole placed from the torso tilt the IMU measures, motion.hpp) and gravity_feedforward
// (every target raised by its predicted load over the servo stiffness; the weight on the support
// sole, shared with the other sole over load_transfer of the phase around each exchange, and by
// the lever rule from the commanded CoM while both feet are down: gravity_feedforward.hpp).
//
// Compile time: with CAPSTEP_EXTERN_TEMPLATES defined, units that include this header do not
// compile Walker<float> and Walker<double> (and their stages); one unit of the program then
// writes CAPSTEP_WALKER_INSTANCES(, float) (and/or double) to compile them once.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include "capstep/capture_step/controller.hpp"
#include "capstep/capture_step/params.hpp"
#include "capstep/curves.hpp"
#include "capstep/gait/body_model.hpp"
#include "capstep/gait/com_estimator.hpp"
#include "capstep/gait/command.hpp"
#include "capstep/gait/gravity_feedforward.hpp"
#include "capstep/gait/joint_readings.hpp"
#include "capstep/gait/joint_speed_limit.hpp"
#include "capstep/gait/leg_solver.hpp"
#include "capstep/gait/motion.hpp"
#include "capstep/gait/state_machine.hpp"
#include "capstep/gait/stride_feedback.hpp"
#include "capstep/gait/walker_io.hpp"
#include "capstep/gait/walker_params.hpp"
#include "capstep/kinematics/com.hpp"
#include "capstep/kinematics/forward.hpp"
#include "capstep/kinematics/transform.hpp"
#include "capstep/lipm.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace gait {

/// The per-cycle walker (see the file comment). No heap, copyable.
template <typename Scalar>
class Walker {
 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
  using Transform = kinematics::Transform<Scalar>;

  /// Starts standing, both feet down at the nominal width.
  Walker(const BodyModel<Scalar>& body, const WalkerParams<Scalar>& params) noexcept;

  /// The controller's configuration: params.controller with the complementary observer at
  /// params.measurement_weight.
  static capture_step::ControllerConfig<Scalar> controller_config(
      const WalkerParams<Scalar>& params) noexcept {
    capture_step::ControllerConfig<Scalar> config = params.controller;
    config.blend_position = true;
    config.position_weight = params.measurement_weight;
    return config;
  }

  const capture_step::Params<Scalar>& gait_params() const noexcept { return gait_; }
  WalkerState state() const noexcept { return states_.state(); }
  /// The command filter's bounds: WalkerParams::command, each speed capped by the gait's V^max.
  const CommandLimits<Scalar>& command_limits() const noexcept { return filter_.limits; }

  /// One control cycle: the measured joints and IMU of `in` to the next joint targets.
  WalkerOutput<Scalar> update(const WalkerInput<Scalar>& in) noexcept;

 private:
  /// The controller's support foot, and its leg's index (0 left, 1 right).
  Side support() const noexcept { return controller_.support(); }
  int support_index() const noexcept { return index(controller_.support()); }

  /// Share of the weight on the support sole at step phase `phase`: half at the exchanges,
  /// rising (falling) with a smoothstep over the first (last) load_transfer of the step.
  Scalar stepping_support_share(Scalar phase) const noexcept {
    const Scalar L = params_.load_transfer;
    if (!(L > Scalar(0))) return Scalar(1);
    const Scalar from_start = curves::smoothstep(phase / L).value;
    const Scalar to_end = curves::smoothstep((Scalar(1) - phase) / L).value;
    return Scalar(0.5) + Scalar(0.5) * (from_start < to_end ? from_start : to_end);
  }

  /// Both feet down at the nominal width, CoM between them (support frame of the right foot).
  MotionInput<Scalar> standing_input() const noexcept {
    MotionInput<Scalar> mi;
    mi.swing_start = swing_start_;
    mi.swing_target = swing_start_;
    mi.com = Scalar(0.5) * swing_start_.position;
    return mi;
  }

  /// The controller's CoM estimate `lookahead` [s] ahead on its pendulum (held if that fails).
  Vec2 ahead_on_pendulum() noexcept {
    const lipm::PlanarState<Scalar>& x = step_.com_estimate;
    if (!(params_.lookahead > Scalar(0))) return x.position;
    const auto next = lipm::propagate(gait_.C, x, step_.zmp, params_.lookahead, &lookahead_cosh_sinh_);
    return next.status == Status::ok ? next.state.position : x.position;
  }

  void stand_pose() noexcept;
  void measure(const Mat3& world_from_torso) noexcept;
  MotionInput<Scalar> stepping_input(Scalar dt, const Mat3& world_from_torso, Scalar& support_share,
                                     WalkerOutput<Scalar>& out, Status& status) noexcept;
  /// Both legs' targets for the motion's sole poses; closed_form_start: the numeric IK starts from the
  /// closed form of the description (the first solve), not from the last targets.
  void solve_legs(const MotionOutput<Scalar>& motion, Status& status,
                  bool closed_form_start = false) noexcept;
  /// The motion's CoM offset in the torso from an FK pass of the measured joints (kept when the
  /// pass failed).
  void update_mass_model() noexcept {
    if (measured_pass_.status == Status::ok && measured_pass_.com.status == Status::ok) {
      params_.motion.com_in_torso = measured_pass_.com.com_in_reference;
    }
  }
  void add_feedforward(const MotionInput<Scalar>& mi, const MotionOutput<Scalar>& motion,
                       Scalar support_share, bool stepping, WalkerOutput<Scalar>& out,
                       Status& status) noexcept;

  BodyModel<Scalar> body_;
  WalkerParams<Scalar> params_;
  capture_step::Params<Scalar> gait_;
  capture_step::Controller<Scalar> controller_;
  CommandFilter<Scalar> filter_{};
  WalkerStateMachine<Scalar> states_{};
  StrideFeedback<Scalar> stride_{};
  JointSpeedLimit<Scalar> speed_limit_{};  ///< what the servos were last sent, before the feed-forward
  LegSolver<Scalar> legs_{};
  capture_step::ControllerOutput<Scalar> step_{};
  JointVector<Scalar> targets_ = JointVector<Scalar>::Zero();
  JointReadings<Scalar> readings_{};
  Scalar swing_target_yaw_ = Scalar(0);
  GroundPose<Scalar> swing_start_{};
  Vec2 commanded_ = Vec2::Zero();
  ComEstimate<Scalar> estimate_{};     ///< this cycle's, relative to the support before the cycle
  Vec2 measured_step_ = Vec2::Zero();  ///< the support sole in the other one's frame, last good estimate
  bool measured_step_valid_ = false;
  Scalar sole_heading_[2] = {Scalar(0), Scalar(0)};  ///< world heading of each sole, IMU + FK [rad]
  Vec2 settle_from_ = Vec2::Zero();
  Vec2 tilt_error_ = Vec2::Zero();  ///< measured minus planned torso (roll, pitch) [rad]
  bool last_exchanged_ = false;
  MeasuredPass<Scalar> measured_pass_{};  ///< the CoM estimate's FK of the measured joints (root: torso)
  /// sin and cos of each of targets_ (the leg IK's own terms), for the feed-forward
  std::array<capstep::detail::SineCosine<Scalar>, walker_joints> target_sin_cos_{};
  lipm::PropagationCache<Scalar> lookahead_cosh_sinh_{};  ///< the placed CoM over lookahead
};

template <typename Scalar>
Walker<Scalar>::Walker(const BodyModel<Scalar>& body, const WalkerParams<Scalar>& params) noexcept
    : body_(body),
      params_(params),
      gait_(capture_step::make_params(params.limits)),
      controller_(gait_, controller_config(params)) {
  params_.motion.com_height = params_.limits.com_height;
  filter_.limits = params_.command;
  // One bound per component: the gait's V^max caps the filter's (capture_step::reference would
  // clamp a faster command again, silently).
  CommandLimits<Scalar>& F = filter_.limits;
  F.max_forward = std::min(F.max_forward, params_.limits.max_velocity_x);
  F.max_backward = std::min(F.max_backward, params_.limits.max_velocity_x);
  F.max_lateral = std::min(F.max_lateral, params_.limits.max_velocity_y);
  states_.params = params_.states;
  target_sin_cos_.fill({Scalar(0), Scalar(1)});  // of targets_ = 0, until the first solve
  stand_pose();
  readings_ = JointReadings<Scalar>(targets_);  // until the first readings: the start pose
}

template <typename Scalar>
WalkerOutput<Scalar> Walker<Scalar>::update(const WalkerInput<Scalar>& in) noexcept {
  WalkerOutput<Scalar> out;
  Status status = body_.status != Status::ok                  ? body_.status
                  : gait_.status == Status::invalid_parameter ? Status::invalid_parameter
                                                              : Status::ok;
  const Scalar dt = std::isfinite(in.dt) && in.dt > Scalar(0) ? in.dt : Scalar(0);
  const JointReadingsUpdate read =
      readings_.update(in.joint_position, in.joint_valid, dt, params_.max_stale_time);
  out.stale_joints = read.stale;
  out.faulted_joints = read.faulted;
  if (dt == Scalar(0) || out.stale_joints != 0) status = Status::invalid_input;
  (void)filter_.update(in.command, dt > Scalar(0) ? dt : Scalar(1e-3));

  // The torso tilt from the IMU, for the state machine.
  const Mat3& R = in.world_from_torso;
  const bool imu_finite = capstep::detail::all_finite(R);
  const Scalar up = imu_finite ? capstep::detail::clamp(R(2, 2), Scalar(-1), Scalar(1)) : Scalar(1);
  StateInput<Scalar> si;
  si.walk_request = in.walk_in_place || filter_.current.vx != Scalar(0) || filter_.current.vy != Scalar(0) ||
                    filter_.current.vyaw != Scalar(0) || in.command.vx != Scalar(0) ||
                    in.command.vy != Scalar(0) || in.command.vyaw != Scalar(0);
  si.torso_tilt = imu_finite ? std::acos(up) : std::numeric_limits<Scalar>::quiet_NaN();
  si.dt = dt;
  si.frozen = in.frozen;
  si.joint_fault = out.faulted_joints != 0;
  si.reset = in.reset;
  si.support_exchanged = last_exchanged_;
  const StateUpdate su = states_.update(si);
  const WalkerState state = su.state;

  if (state == WalkerState::fallen || state == WalkerState::joint_fault || states_.frozen() ||
      dt == Scalar(0)) {
    out.joint_target = speed_limit_.targets();
    out.state = state;
    out.status = status;
    return out;
  }

  // The CoM relative to both soles (the controller picks one), the feet's headings and the tilt.
  measure(in.world_from_torso);
  out.measured_com = estimate_.com_in_support;
  last_exchanged_ = false;

  MotionInput<Scalar> mi;
  Scalar support_share = Scalar(1);  // of the weight, on the support sole (feed-forward)
  // The controller runs from the last cycle of the start on (it is reset there).
  bool stepping = false;
  switch (state) {
    case WalkerState::standing:
    case WalkerState::fallen:  // returned above
    case WalkerState::joint_fault: mi = standing_input(); break;
    case WalkerState::settling: {
      if (su.changed) settle_from_ = commanded_;
      const Scalar s = curves::smoothstep(states_.shift_elapsed() / states_.params.shift_time).value;
      mi.swing_start = swing_start_;
      mi.swing_target = swing_start_;
      mi.com = settle_from_ + (Scalar(0.5) * swing_start_.position - settle_from_) * s;
      break;
    }
    case WalkerState::starting: {
      const Scalar s = curves::smoothstep(states_.shift_elapsed() / states_.params.shift_time).value;
      const Vec2 apex(Scalar(0),
                      swing_sign<Scalar>(support()) * gait_.alpha);  // the first step's lateral apex
      mi.swing_start = swing_start_;
      mi.swing_target = swing_start_;
      mi.com = Scalar(0.5) * swing_start_.position + (apex - Scalar(0.5) * swing_start_.position) * s;
      if (su.shift_done) {
        const lipm::PlanarState<Scalar> at_apex{apex, Vec2::Zero()};
        step_ = controller_.reset(support(), at_apex, stride_.command(filter_.current));
        stride_.start(sole_heading_[support_index()]);
        mi.com = apex;
        stepping = true;
      }
      break;
    }
    case WalkerState::walking:
    case WalkerState::stopping:
      mi = stepping_input(dt, in.world_from_torso, support_share, out, status);
      stepping = true;
      break;
  }
  // Both feet down: the weight is where the CoM puts it (the support sole at the origin).
  if (!stepping) support_share = lever_rule_share(mi.com, Vec2(Vec2::Zero()), mi.swing_start.position);
  if (state != WalkerState::walking && state != WalkerState::stopping) commanded_ = mi.com;
  out.measured_step = measured_step_;
  out.commanded_com = mi.com;
  out.step = step_;
  out.support = support();

  const MotionOutput<Scalar> motion = generate_motion(params_.motion, mi);
  if (motion.status != Status::ok && status == Status::ok) status = motion.status;
  solve_legs(motion, status);
  out.joint_target =
      speed_limit_.update(targets_, stepping ? params_.max_joint_speed : Scalar(0), dt, other(support()));
  if (params_.gravity_feedforward) {
    add_feedforward(mi, motion, support_share, stepping, out, status);
  }
  out.state = state;
  out.status = status;
  return out;
}

template <typename Scalar>
void Walker<Scalar>::stand_pose() noexcept {
  // The controller starts with the right foot supporting (lambda +1): the left swings first.
  swing_start_.position =
      Vec2(Scalar(0), Scalar(2) * (body_.leg.hip_in_root.y() + body_.leg.sole_in_ankle.y()));
  swing_start_.yaw = Scalar(0);
  Status s = Status::ok;
  solve_legs(generate_motion(params_.motion, standing_input()), s, true);
  speed_limit_.reset(targets_);
  // The mass model of the start pose, until the first measurement.
  (void)estimate_com(body_, targets_, Mat3(Mat3::Identity()), support(), measured_pass_);
  update_mass_model();
}

template <typename Scalar>
void Walker<Scalar>::measure(const Mat3& world_from_torso) noexcept {
  const ComEstimate<Scalar>& e = estimate_ =
      estimate_com_at_support(body_, readings_.readings(), world_from_torso, support(), measured_pass_);
  update_mass_model();
  if (e.status != Status::ok) {  // NaN CoM: the controller's pendulum runs on without a measurement
    tilt_error_.setZero();
    return;
  }
  measured_step_ = e.support_sole_in_other;
  measured_step_valid_ = capstep::detail::all_finite(measured_step_);
  sole_heading_[0] = e.sole_heading[0];
  sole_heading_[1] = e.sole_heading[1];
  tilt_error_ = Vec2(e.torso_tilt.x(), e.torso_tilt.y() - params_.motion.torso_pitch);
  if (!capstep::detail::all_finite(tilt_error_)) tilt_error_.setZero();
}

template <typename Scalar>
MotionInput<Scalar> Walker<Scalar>::stepping_input(Scalar dt, const Mat3& world_from_torso,
                                                   Scalar& support_share, WalkerOutput<Scalar>& out,
                                                   Status& status) noexcept {
  // The CoM relative to the support sole and to the swing sole: the controller takes the one
  // relative to its support after this cycle (the swing sole's is measured only when it exchanges).
  if (controller_.exchanges_within(dt))
    add_other_sole(body_, measured_pass_, world_from_torso, support(), estimate_);
  capture_step::Measurement<Scalar> m;
  m.com_position = estimate_.com_in_support;
  m.com_in_swing_foot = estimate_.com_in_other;
  m.has_swing_foot = true;
  step_ = controller_.update(dt, m, stride_.command(filter_.current));
  if (step_.status != Status::ok && status == Status::ok) status = step_.status;
  if (step_.exchanged) {
    out.measured_com = estimate_.com_in_other;
    if (estimate_.status == Status::ok) {  // the new support sole in the old one's frame
      measured_step_ = estimate_.other_sole_in_support;
      measured_step_valid_ = capstep::detail::all_finite(measured_step_);
    }
    stride_.exchange(params_, measured_step_, measured_step_valid_);
    // The new support foot is the old swing target; the old support becomes the swing start.
    const Scalar turn = step_.last_step_yaw;
    const Transform new_from_old =
        Transform{kinematics::rotation_z(turn), Vec3(step_.last_step.x(), step_.last_step.y(), Scalar(0))}
            .inverse();
    swing_start_.position = new_from_old.translation.template head<2>();
    swing_start_.yaw = -turn;
    last_exchanged_ = true;
    out.exchanged = true;
  }
  stride_.measure(params_, measured_step_, measured_step_valid_);  // the step, once it has landed
  const Scalar step_time = step_.phase < Scalar(1) && step_.phase > Scalar(0)
                               ? step_.remaining_time / (Scalar(1) - step_.phase)
                               : Scalar(2) * gait_.tau;
  swing_target_yaw_ = stride_.advance(params_, filter_.current, dt, step_time, step_.remaining_time,
                                      sole_heading_[support_index()]);
  controller_.set_footstep_yaw(swing_target_yaw_);
  // The CoM a little ahead on the pendulum (servo lag).
  commanded_ = ahead_on_pendulum();
  MotionInput<Scalar> mi;
  mi.phase = step_.phase;
  mi.swing_start = swing_start_;
  mi.swing_target.position = step_.footstep;
  mi.swing_target.yaw = swing_target_yaw_;
  mi.com = commanded_;
  mi.torso_tilt_error = tilt_error_;
  support_share = stepping_support_share(step_.phase);
  return mi;
}

template <typename Scalar>
void Walker<Scalar>::solve_legs(const MotionOutput<Scalar>& motion, Status& status,
                                bool closed_form_start) noexcept {
  const bool left_supports = support_index() == 0;
  const Transform torso_from_sole[2] = {left_supports ? motion.torso_from_support : motion.torso_from_swing,
                                        left_supports ? motion.torso_from_swing : motion.torso_from_support};
  if (closed_form_start && !body_.closed_form_legs) {
    // The numeric IK's first warm start: the closed form of the leg's description (as
    // derive_stance_pose). From the zero angles, a leg whose zero pose is hyperextended (the knee
    // behind the hip-ankle line past the IK's limit escape) stalls on its knee limit.
    for (int side = 0; side < 2; ++side) {
      const leg::LegIkResult<Scalar> ik =
          leg::leg_ik(body_.leg, side_from_index(side), torso_from_sole[side]);
      if (ik.status == Status::ok || ik.status == Status::unreachable)
        targets_.template segment<6>(6 * side) = ik.q;
    }
  }
  const Status legs = legs_.solve(body_, torso_from_sole, targets_, &target_sin_cos_);
  if (legs != Status::ok && status == Status::ok) status = legs;
}

template <typename Scalar>
void Walker<Scalar>::add_feedforward(const MotionInput<Scalar>& mi, const MotionOutput<Scalar>& motion,
                                     Scalar support_share, bool stepping, WalkerOutput<Scalar>& out,
                                     Status& status) noexcept {
  // Load direction in the torso frame from the planned torso (the support frame is level): the
  // vertical, plus the pendulum's acceleration over g (see WalkerParams::inertial_load).
  Vec3 load_in_support = Vec3::UnitZ();
  if (params_.inertial_load && stepping && params_.gravity.gravity > Scalar(0)) {
    const Vec2 a = gait_.C * gait_.C * (mi.com - step_.zmp);
    if (capstep::detail::all_finite(a)) load_in_support.template head<2>() = a / params_.gravity.gravity;
  }
  const Vec3 up_in_torso = motion.torso_from_support.rotation * load_in_support;
  // The load of the pose just commanded (the measured one, a cycle and the servos' lag behind,
  // loses walk-table runs: docs/benchmarks.md).
  // No FK pass: the local-frame recursion (gravity_feedforward.hpp) from the IK's sines and cosines.
  if (!body_.tree.complete() || !capstep::detail::all_finite(targets_)) return;
  const int support = support_index();
  const auto ff =
      gravity_feedforward(params_.gravity, body_.tree, targets_, target_sin_cos_, up_in_torso,
                          body_.frames[support].sole, body_.frames[1 - support].sole, support_share);
  if (ff.status != Status::ok && status == Status::ok) status = ff.status;
  out.joint_target += ff.target - targets_;
  out.load_torque = ff.torque;
}

using Walkerf = Walker<float>;
using Walkerd = Walker<double>;
using WalkerParamsf = WalkerParams<float>;
using WalkerParamsd = WalkerParams<double>;

}  // namespace gait
}  // namespace capstep

/// Explicit instantiation of the walker for one Scalar, its stages included (CAPSTEP_EXTERN_TEMPLATES
/// in the file comment): `EXTERN` is `extern` for a declaration, empty for the definition.
#define CAPSTEP_WALKER_INSTANCES(EXTERN, S) \
  CAPSTEP_LEG_SOLVER_INSTANCES(EXTERN, S)   \
  CAPSTEP_DETAIL_WALKER_INSTANCES(EXTERN, S)
#define CAPSTEP_DETAIL_WALKER_INSTANCES(EXTERN, S)                                             \
  EXTERN template capstep::gait::BodyModel<S> capstep::gait::make_body_model<S>(               \
      const capstep::leg::LegParameters<S>&) noexcept;                                         \
  EXTERN template capstep::gait::BodyModel<S> capstep::gait::make_body_model<S>(               \
      const capstep::robot::RobotDescription<S>&) noexcept;                                    \
  EXTERN template capstep::gait::ComEstimate<S> capstep::gait::estimate_com<S>(                \
      const capstep::gait::BodyModel<S>&, const capstep::gait::JointVector<S>&,                \
      const Eigen::Matrix<S, 3, 3>&, capstep::Side) noexcept;                                  \
  EXTERN template capstep::gait::ComEstimate<S> capstep::gait::estimate_com<S>(                \
      const capstep::gait::BodyModel<S>&, const capstep::gait::JointVector<S>&,                \
      const Eigen::Matrix<S, 3, 3>&, capstep::Side, capstep::gait::MeasuredPass<S>&) noexcept; \
  EXTERN template capstep::gait::ComEstimate<S> capstep::gait::estimate_com_at_support<S>(     \
      const capstep::gait::BodyModel<S>&, const capstep::gait::JointVector<S>&,                \
      const Eigen::Matrix<S, 3, 3>&, capstep::Side, capstep::gait::MeasuredPass<S>&) noexcept; \
  EXTERN template void capstep::gait::add_other_sole<S>(                                       \
      const capstep::gait::BodyModel<S>&, const capstep::gait::MeasuredPass<S>&,               \
      const Eigen::Matrix<S, 3, 3>&, capstep::Side, capstep::gait::ComEstimate<S>&) noexcept;  \
  EXTERN template class capstep::gait::Walker<S>;

#ifdef CAPSTEP_EXTERN_TEMPLATES  // leg_solver.hpp declares its own
CAPSTEP_DETAIL_WALKER_INSTANCES(extern, float)
CAPSTEP_DETAIL_WALKER_INSTANCES(extern, double)
#endif
