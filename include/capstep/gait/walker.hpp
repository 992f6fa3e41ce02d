// The reference walker: capstep's components composed into one per-cycle update, joint angles and
// IMU in, 12 joint targets out.
//
//   measured q --FK + mass model + IMU tilt--> CoM relative to the support sole (observer input)
//   command --rate limits--> capture_step::Controller --ZMP, footstep, remaining time, phase-->
//   motion generator (curves) --sole poses in the torso frame--> closed-form leg IK --> targets
//
// The CoM the motion generator places is the controller's estimate propagated over one cycle
// under the commanded ZMP (lipm::propagate): with stiff position servos the CoM then follows the
// pendulum the controller plans with, so the real ZMP is close to the commanded one. The mass
// model's CoM offset in the torso is refreshed every cycle from FK of the previous targets.
// States (state_machine.hpp): standing (both feet down, CoM between them), a start that shifts the
// CoM quasi-statically to the first support foot's lateral apex, walking, stopping (walk in place
// for stop_steps steps, then the CoM shifts back between the feet), fallen and frozen (hold the
// last targets). Turning: each swing foot lands turned by V_theta times the step time; the torso
// takes half of each turn (motion.hpp). The controller itself is planar and does not rotate its
// frame at an exchange: the measurement, taken in the turned support frame, corrects it.
// Optional feedbacks on what the servos really did (not in the thesis; off by default):
// heading_feedback (swing foot lands at the commanded heading, from the IMU and FK),
// step_scale_gain (sagittal step shortfall measured by FK scales V_x), motion.tilt_feedback (the
// swing sole placed from the torso tilt the IMU measures, motion.hpp) and the servo-lag target
// correction of thesis 5.3.2 (servo_correction). gravity_feedforward (off by default) raises
// every target by its predicted static load over the servo stiffness (gravity_feedforward.hpp),
// the weight on the support sole, shared with the other sole over load_transfer of the phase
// around each exchange and during the CoM shifts.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "capstep/capture_step/controller.hpp"
#include "capstep/capture_step/params.hpp"
#include "capstep/curves.hpp"
#include "capstep/gait/body_model.hpp"
#include "capstep/gait/command.hpp"
#include "capstep/gait/gravity_feedforward.hpp"
#include "capstep/gait/motion.hpp"
#include "capstep/gait/servo_correction.hpp"
#include "capstep/gait/state_machine.hpp"
#include "capstep/ik/solver.hpp"
#include "capstep/ik/task.hpp"
#include "capstep/kinematics/com.hpp"
#include "capstep/kinematics/forward.hpp"
#include "capstep/kinematics/transform.hpp"
#include "capstep/kinematics/tree.hpp"
#include "capstep/leg/leg_ik.hpp"
#include "capstep/leg/leg_model.hpp"
#include "capstep/lipm.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace gait {

template <typename Scalar>
struct WalkerParams {
  capture_step::Limits<Scalar> limits{};  ///< gait limits; limits.com_height is used throughout
  capture_step::ControllerConfig<Scalar> controller{};  ///< .balance switches the balance off
  MotionParams<Scalar> motion{};          ///< motion.com_height is set to limits.com_height
  CommandLimits<Scalar> command{};
  StateMachineParams<Scalar> states{};
  ServoCorrectionParams<Scalar> servo{};
  bool servo_correction = false;          ///< thesis 5.3.2, off by default
  /// Gravity-load feed-forward (gravity_feedforward.hpp): targets raised by tau / kp with
  /// gravity.stiffness the servos' kp. Off by default.
  bool gravity_feedforward = false;
  GravityFeedforwardParams<Scalar> gravity{};
  /// Phase window at each end of a step over which the weight passes between the soles for the
  /// feed-forward (the implicit double support of the push-into-ground lift); 0: none [1].
  Scalar load_transfer = Scalar(0);
  /// The feed-forward's load includes the pendulum's acceleration: while stepping every link is
  /// taken to accelerate with the CoM, a = C^2 (c - ZMP) (thesis 3.1 differentiated twice, C from
  /// 3.7), so the load per unit mass is g up + a, which passes through the ZMP. Static gravity
  /// alone (false) asks the support ankle for the torque that would hold the CoM over the foot,
  /// which moves the real ZMP toward the CoM and fights the controller's plan.
  bool inertial_load = true;
  /// Gait scheduling for walking backward: as the filtered V_x goes from 0 to -backward_speed
  /// [m/s], the push-into-ground depth and the swing's end phase move linearly to these values
  /// (a deeper push and an earlier landing keep the backward steps from being cut short); off
  /// when backward_speed is 0.
  Scalar backward_speed = Scalar(0);
  Scalar backward_push_depth = Scalar(0.25);
  Scalar backward_swing_end = Scalar(0.6);
  Scalar shift_time = Scalar(0.8);        ///< [s] CoM shift at start and stop
  Scalar max_turn_per_step = Scalar(0.3); ///< [rad]
  Scalar measurement_weight = Scalar(0.05);  ///< per cycle, measured CoM into the walker's pendulum
  Scalar lookahead = Scalar(0.02);        ///< [s] the placed CoM leads the pendulum by this
  /// Step-length correction: servo lag shortens the sagittal steps by a fraction of the planned
  /// step; each exchange adds step_scale_gain times that fraction (planned minus measured by FK,
  /// over planned, for planned steps of at least min_scaled_step) to a scale, and the controller
  /// gets V_x (1 + scale), |scale| <= max_step_scale. Walking in place or sideways is unaffected.
  Scalar step_scale_gain = Scalar(0);
  Scalar max_step_scale = Scalar(0.3);
  Scalar min_scaled_step = Scalar(0.005);  ///< [m]
  /// Lateral velocity correction: the lateral progress of each stride (the last two steps, whose
  /// foot separations cancel), measured by FK at the exchanges, against the commanded V_y
  /// integrated over the same two steps; each exchange adds lateral_scale_gain times the
  /// fraction (commanded minus measured, over commanded, for a commanded stride of at least
  /// min_scaled_step) to a scale, and the controller gets V_y (1 + scale), |scale| <=
  /// max_step_scale. 0: off.
  Scalar lateral_scale_gain = Scalar(0);
  /// Heading feedback from the IMU: each swing foot lands at the commanded heading (the integral
  /// of V_theta since walking started) instead of V_theta * step time from the support foot, so
  /// yaw slip of the feet is made up on the next steps. Needs an IMU whose yaw does not drift.
  bool heading_feedback = false;
};

template <typename Scalar>
struct WalkerInput {
  Scalar dt = Scalar(0.01);  ///< [s] since the last update
  JointVector<Scalar> joint_position = JointVector<Scalar>::Zero();  ///< measured [rad]
  Eigen::Matrix<Scalar, 3, 3> world_from_torso = Eigen::Matrix<Scalar, 3, 3>::Identity();  ///< IMU
  VelocityCommand<Scalar> command{};
  bool walk_in_place = false;  ///< walk even with a zero command
  bool frozen = false;
  bool reset = false;  ///< leave `fallen` once upright
};

template <typename Scalar>
struct WalkerOutput {
  JointVector<Scalar> joint_target = JointVector<Scalar>::Zero();  ///< [rad]
  WalkerState state = WalkerState::standing;
  capture_step::ControllerOutput<Scalar> step{};  ///< the controller's plan (when walking)
  Eigen::Matrix<Scalar, 2, 1> measured_com = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< support frame [m]
  Eigen::Matrix<Scalar, 2, 1> commanded_com = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< support frame [m]
  Eigen::Matrix<Scalar, 2, 1> measured_step = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< other sole in the support frame, FK [m]
  JointVector<Scalar> load_torque = JointVector<Scalar>::Zero();  ///< predicted static torques (feed-forward on) [N m]
  int support = 1;      ///< support leg: 0 left, 1 right
  bool exchanged = false;
  Status status = Status::ok;  ///< first non-ok status of the parts this cycle
};

/// The per-cycle walker (see the file comment). No heap, copyable.
template <typename Scalar>
class Walker {
 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
  using Transform = kinematics::Transform<Scalar>;

  Walker(const BodyModel<Scalar>& body, const WalkerParams<Scalar>& params) noexcept
      : body_(body), params_(params), gait_(capture_step::make_params(params.limits)),
        controller_(gait_, params.controller) {
    params_.motion.com_height = params_.limits.com_height;
    filter_.limits = params_.command;
    states_.params = params_.states;
    stand_pose(Scalar(0));
  }

  const capture_step::Params<Scalar>& gait_params() const noexcept { return gait_; }
  WalkerState state() const noexcept { return states_.state(); }

  WalkerOutput<Scalar> update(const WalkerInput<Scalar>& in) noexcept {
    WalkerOutput<Scalar> out;
    Status status = body_.status != Status::ok ? body_.status : gait_.status == Status::invalid_parameter
                                                                    ? Status::invalid_parameter
                                                                    : Status::ok;
    const Scalar dt = std::isfinite(in.dt) && in.dt > Scalar(0) ? in.dt : Scalar(0);
    if (dt == Scalar(0) || !in.joint_position.allFinite()) status = Status::invalid_input;
    (void)filter_.update(in.command, dt > Scalar(0) ? dt : Scalar(1e-3));

    // The torso tilt from the IMU, for the state machine and the CoM measurement.
    const Mat3& R = in.world_from_torso;
    const Scalar up = R.allFinite() ? capstep::detail::clamp(R(2, 2), Scalar(-1), Scalar(1)) : Scalar(1);
    StateInput<Scalar> si;
    si.walk_request = in.walk_in_place || filter_.current.vx != Scalar(0) || filter_.current.vy != Scalar(0) ||
                      filter_.current.vyaw != Scalar(0) ||
                      in.command.vx != Scalar(0) || in.command.vy != Scalar(0) || in.command.vyaw != Scalar(0);
    si.torso_tilt = R.allFinite() ? std::acos(up) : std::numeric_limits<Scalar>::quiet_NaN();
    si.frozen = in.frozen;
    si.reset = in.reset;
    si.support_exchanged = last_exchanged_;
    const WalkerState before = states_.state();
    const StateUpdate su = states_.update(si);
    WalkerState state = su.state;

    if (state == WalkerState::fallen || states_.frozen() || dt == Scalar(0)) {
      out.joint_target = targets_;
      out.state = state;
      out.status = status;
      return out;
    }

    // Measured CoM relative to the support sole, in a level frame with the support foot's heading;
    // relative to the next support foot when the controller exchanges during this cycle.
    const bool exchanging = mode_ == Mode::stepping && step_.remaining_time <= dt;
    const int measured_support = exchanging ? 1 - support_index() : support_index();
    const Vec2 measured = measure_com(in, measured_support);
    out.measured_com = measured;
    out.measured_step = measured_step_;

    if (state == WalkerState::walking && (before == WalkerState::standing || mode_ == Mode::standing)) {
      mode_ = Mode::starting;
      mode_time_ = Scalar(0);
    }
    if (state == WalkerState::standing && mode_ == Mode::stepping) {
      mode_ = Mode::settling;
      mode_time_ = Scalar(0);
      settle_from_ = commanded_;
    }
    last_exchanged_ = false;

    MotionInput<Scalar> mi;
    Scalar support_share = Scalar(0.5);  // of the weight, on the support sole (feed-forward)
    switch (mode_) {
      case Mode::standing:
        mi = standing_input(Scalar(0));
        break;
      case Mode::settling: {
        mode_time_ += dt;
        const Scalar s = curves::smoothstep(mode_time_ / params_.shift_time).value;
        mi.swing_start = swing_start_;
        mi.swing_target = swing_start_;
        mi.com = settle_from_ + (Scalar(0.5) * swing_start_.position - settle_from_) * s;
        support_share = Scalar(1) - Scalar(0.5) * s;
        if (shift_done(dt)) mode_ = Mode::standing_here;
        break;
      }
      case Mode::standing_here:
        mi.swing_start = swing_start_;
        mi.swing_target = swing_start_;
        mi.com = Scalar(0.5) * swing_start_.position;
        if (state == WalkerState::walking) {
          mode_ = Mode::starting;
          mode_time_ = Scalar(0);
        }
        break;
      case Mode::starting: {
        mode_time_ += dt;
        const Scalar s = curves::smoothstep(mode_time_ / params_.shift_time).value;
        const Vec2 apex(Scalar(0), lambda_ * gait_.alpha);  // the first step's lateral apex
        mi.swing_start = swing_start_;
        mi.swing_target = swing_start_;
        mi.com = Scalar(0.5) * swing_start_.position + (apex - Scalar(0.5) * swing_start_.position) * s;
        support_share = Scalar(0.5) + Scalar(0.5) * s;
        if (shift_done(dt)) {
          mode_ = Mode::stepping;
          const lipm::PlanarState<Scalar> at_apex{apex, Vec2::Zero()};
          step_ = controller_.reset(lambda_, at_apex, command_for_controller());
          heading_target_ = sole_heading_[support_index()];
          model_ = at_apex;
          commanded_ = apex;
          mi.com = apex;
        }
        break;
      }
      case Mode::stepping: {
        // The walker's pendulum: propagated under the commanded ZMP (split at the exchange, where
        // it moves into the new support frame), pulled toward the measurement by
        // measurement_weight per cycle. The controller plans from it; the motion generator places it.
        const Scalar C = gait_.C;
        if (step_.remaining_time <= dt) {
          const Scalar t_x = step_.remaining_time > Scalar(0) ? step_.remaining_time : Scalar(0);
          model_ = propagate_or_hold(model_, step_.zmp, t_x);
          const Scalar turn = swing_target_yaw_;
          const Mat3 Rt = kinematics::rotation_z(-turn);
          const Vec3 p = Rt * Vec3(model_.position.x() - step_.footstep.x(), model_.position.y() - step_.footstep.y(), Scalar(0));
          const Vec3 v = Rt * Vec3(model_.velocity.x(), model_.velocity.y(), Scalar(0));
          model_ = lipm::PlanarState<Scalar>{p.template head<2>(), v.template head<2>()};
          model_ = propagate_or_hold(model_, Vec2::Zero(), dt - t_x);
        } else {
          model_ = propagate_or_hold(model_, step_.zmp, dt);
        }
        if (measured.allFinite()) model_.position += params_.measurement_weight * (measured - model_.position);
        capture_step::Measurement<Scalar> m;
        m.com_position = model_.position;
        m.com_velocity = model_.velocity;
        m.has_velocity = true;
        step_ = controller_.update(dt, m, command_for_controller());
        if (step_.status != Status::ok && status == Status::ok) status = step_.status;
        if (step_.exchanged) {
          // Step-length correction: the step the feet really made (FK of the measured joints)
          // against the planned one. Sagittal only: the lateral step also carries the foot
          // separation, which the controller sets on purpose.
          const Scalar planned_x = step_.last_step.x();
          if (params_.step_scale_gain > Scalar(0) && measured_step_valid_ &&
              std::abs(planned_x) >= params_.min_scaled_step) {
            const Scalar shortfall = (planned_x - measured_step_.x()) / planned_x;
            const Scalar cap = params_.max_step_scale;
            step_scale_ = capstep::detail::clamp(step_scale_ + params_.step_scale_gain * shortfall, -cap, cap);
          }
          if (params_.lateral_scale_gain > Scalar(0) && measured_step_valid_) {
            const Scalar commanded = lateral_commanded_ + lateral_commanded_previous_;
            const Scalar measured = measured_step_.y() + lateral_measured_previous_;
            if (lateral_previous_valid_ && std::abs(commanded) >= params_.min_scaled_step) {
              const Scalar shortfall = (commanded - measured) / commanded;
              const Scalar cap = params_.max_step_scale;
              lateral_scale_ =
                  capstep::detail::clamp(lateral_scale_ + params_.lateral_scale_gain * shortfall, -cap, cap);
            }
            lateral_measured_previous_ = measured_step_.y();
            lateral_commanded_previous_ = lateral_commanded_;
            lateral_previous_valid_ = true;
          } else {
            lateral_previous_valid_ = false;
          }
          lateral_commanded_ = Scalar(0);
          // The new support foot is the old swing target; the old support becomes the swing start.
          const Scalar turn = swing_target_yaw_;
          const Transform new_from_old = Transform{kinematics::rotation_z(turn),
                                                   Vec3(step_.last_step.x(), step_.last_step.y(), Scalar(0))}
                                             .inverse();
          swing_start_.position = new_from_old.translation.template head<2>();
          swing_start_.yaw = -turn;
          lambda_ = step_.support_side;
          last_exchanged_ = true;
          out.exchanged = true;
        }
        const Scalar step_time = step_.phase < Scalar(1) && step_.phase > Scalar(0)
                                     ? step_.remaining_time / (Scalar(1) - step_.phase)
                                     : Scalar(2) * gait_.tau;
        last_step_time_ = step_time;
        heading_target_ += filter_.current.vyaw * dt;
        lateral_commanded_ += filter_.current.vy * dt;
        Scalar turn = filter_.current.vyaw * step_time;
        if (params_.heading_feedback && std::isfinite(sole_heading_[measured_support])) {
          // Land the swing foot where the commanded heading will be at touchdown (see WalkerParams).
          const Scalar support_heading = sole_heading_[measured_support];
          const Scalar behind = capstep::detail::clamp(wrap_angle(heading_target_ - support_heading),
                                                       -params_.max_turn_per_step, params_.max_turn_per_step);
          heading_target_ = support_heading + behind;  // no wind-up while the feet cannot follow
          const Scalar ahead = step_.remaining_time > Scalar(0) ? step_.remaining_time : Scalar(0);
          turn = behind + filter_.current.vyaw * ahead;
        }
        swing_target_yaw_ = capstep::detail::clamp(turn, -params_.max_turn_per_step, params_.max_turn_per_step);
        // The CoM a little ahead on the pendulum (servo lag).
        (void)C;
        commanded_ = propagate_or_hold(model_, step_.zmp, params_.lookahead).position;
        mi.phase = step_.phase;
        mi.swing_start = swing_start_;
        mi.swing_target.position = step_.footstep;
        mi.swing_target.yaw = swing_target_yaw_;
        mi.com = commanded_;
        mi.torso_tilt_error = tilt_error_;
        support_share = stepping_support_share(step_.phase);
        break;
      }
    }
    if (mode_ != Mode::stepping) commanded_ = mi.com;
    out.commanded_com = mi.com;
    out.step = step_;
    out.support = support_index();

    const MotionOutput<Scalar> motion = generate_motion(scheduled_motion(), mi);
    if (motion.status != Status::ok && status == Status::ok) status = motion.status;
    solve_legs(motion, status);
    if (params_.servo_correction) {
      const auto c = correct_servo_targets(params_.servo, targets_, in.joint_position);
      out.joint_target = c.target;
    } else {
      out.joint_target = targets_;
    }
    if (params_.gravity_feedforward && target_poses_valid_) {
      // Load direction in the torso frame from the planned torso (the support frame is level):
      // the vertical, plus the pendulum's acceleration over g (see WalkerParams::inertial_load).
      Vec3 load_in_support = Vec3::UnitZ();
      if (params_.inertial_load && mode_ == Mode::stepping && params_.gravity.gravity > Scalar(0)) {
        const Vec2 a = gait_.C * gait_.C * (mi.com - step_.zmp);
        if (a.allFinite()) load_in_support.template head<2>() = a / params_.gravity.gravity;
      }
      const Vec3 up_in_torso = motion.torso_from_support.rotation * load_in_support;
      const int support = support_index();
      const auto ff = gravity_feedforward(params_.gravity, body_.tree, target_poses_, targets_, up_in_torso,
                                          body_.frames[support].sole, body_.frames[1 - support].sole,
                                          support_share);
      if (ff.status != Status::ok && status == Status::ok) status = ff.status;
      out.joint_target += ff.target - targets_;
      out.load_torque = ff.torque;
    }
    out.state = state;
    out.status = status;
    return out;
  }

 private:
  enum class Mode { standing, starting, stepping, settling, standing_here };

  int support_index() const noexcept { return lambda_ > Scalar(0) ? 1 : 0; }  // lambda +1: right supports

  /// The motion parameters for the current command (WalkerParams::backward_speed).
  MotionParams<Scalar> scheduled_motion() const noexcept {
    MotionParams<Scalar> m = params_.motion;
    if (params_.backward_speed > Scalar(0) && filter_.current.vx < Scalar(0)) {
      const Scalar s = capstep::detail::clamp(-filter_.current.vx / params_.backward_speed, Scalar(0), Scalar(1));
      m.push_depth += s * (params_.backward_push_depth - m.push_depth);
      m.swing_end += s * (params_.backward_swing_end - m.swing_end);
    }
    return m;
  }

  /// Share of the weight on the support sole at step phase `phase`: half at the exchanges,
  /// rising (falling) with a smoothstep over the first (last) load_transfer of the step.
  Scalar stepping_support_share(Scalar phase) const noexcept {
    const Scalar L = params_.load_transfer;
    if (!(L > Scalar(0))) return Scalar(1);
    const Scalar from_start = curves::smoothstep(phase / L).value;
    const Scalar to_end = curves::smoothstep((Scalar(1) - phase) / L).value;
    return Scalar(0.5) + Scalar(0.5) * (from_start < to_end ? from_start : to_end);
  }

  capture_step::Command<Scalar> command_for_controller() const noexcept {
    return {filter_.current.vx * (Scalar(1) + step_scale_), filter_.current.vy * (Scalar(1) + lateral_scale_)};
  }

  /// Both feet down at the nominal width, CoM between them (support frame of the right foot).
  MotionInput<Scalar> standing_input(Scalar) const noexcept {
    MotionInput<Scalar> mi;
    mi.swing_start = swing_start_;
    mi.swing_target = swing_start_;
    mi.com = Scalar(0.5) * swing_start_.position;
    return mi;
  }

  /// The shift ends on the cycle nearest to shift_time: half a cycle of slack, so a shift time
  /// that is a multiple of the cycle ends on the same cycle in float and in double (summing dt
  /// in float lands just below or above the multiple).
  bool shift_done(Scalar dt) const noexcept { return mode_time_ + Scalar(0.5) * dt >= params_.shift_time; }

  void stand_pose(Scalar) noexcept {
    lambda_ = Scalar(1);  // right foot supports first, the left swings
    swing_start_.position = Vec2(Scalar(0), Scalar(2) * (body_.leg.hip_in_root.y() + body_.leg.sole_in_ankle.y()));
    swing_start_.yaw = Scalar(0);
    MotionInput<Scalar> mi = standing_input(Scalar(0));
    Status s = Status::ok;
    solve_legs(generate_motion(params_.motion, mi), s);
  }

  static Scalar wrap_angle(Scalar a) noexcept {
    const Scalar pi = curves::detail::pi<Scalar>;
    return a - Scalar(2) * pi * std::floor((a + pi) / (Scalar(2) * pi));
  }

  lipm::PlanarState<Scalar> propagate_or_hold(const lipm::PlanarState<Scalar>& x, const Vec2& zmp,
                                              Scalar t) const noexcept {
    if (!(t > Scalar(0))) return x;
    const auto next = lipm::propagate(gait_.C, x, zmp, t);
    return next.status == Status::ok ? next.state : x;
  }

  Vec2 measure_com(const WalkerInput<Scalar>& in, int support) noexcept {
    kinematics::FramePoses<Scalar, walker_frames> poses;
    if (kinematics::forward_kinematics(body_.tree, in.joint_position, poses) != Status::ok ||
        !in.world_from_torso.allFinite()) {
      tilt_error_.setZero();
      return Vec2::Constant(std::numeric_limits<Scalar>::quiet_NaN());
    }
    const kinematics::CenterOfMass<Scalar> com = kinematics::center_of_mass(body_.tree, poses, 0);
    const Transform& torso_from_sole = poses.root_from_frame[body_.frames[support].sole];
    // The other sole relative to the previous support (the step just made, when exchanging).
    const Transform& torso_from_other = poses.root_from_frame[body_.frames[1 - support].sole];
    measured_step_ = (torso_from_other.inverse() * torso_from_sole).translation.template head<2>();
    measured_step_valid_ = measured_step_.allFinite();
    // Level frame with the sole's heading: world tilt of the torso, heading of the sole.
    for (int side = 0; side < 2; ++side) {
      const Vec3 x_world = in.world_from_torso * poses.root_from_frame[body_.frames[side].sole].rotation.col(0);
      sole_heading_[side] = std::atan2(x_world.y(), x_world.x());
    }
    const Scalar heading = sole_heading_[support];
    const Mat3 level_from_world = kinematics::rotation_z(-heading);
    // Torso tilt against the plan (Z-Y-X roll and pitch in the support foot's level frame), for
    // the motion generator's tilt feedback.
    const Mat3 level_from_torso = level_from_world * in.world_from_torso;
    const Scalar roll = std::atan2(level_from_torso(2, 1), level_from_torso(2, 2));
    const Scalar pitch = std::asin(capstep::detail::clamp(-level_from_torso(2, 0), Scalar(-1), Scalar(1)));
    tilt_error_ = Vec2(roll, pitch - params_.motion.torso_pitch);
    if (!tilt_error_.allFinite()) tilt_error_.setZero();
    const Vec3 d = level_from_world * (in.world_from_torso * (com.com_in_reference - torso_from_sole.translation));
    return d.template head<2>();
  }

  void solve_legs(const MotionOutput<Scalar>& motion, Status& status) noexcept {
    const int support = support_index();
    if (!body_.closed_form_legs) {
      // Legs modelled from their axes (BodyModel::closed_form_legs): each sole pose on its own
      // leg's tree by the numeric IK, warm-started from the last targets.
      ik::SolveOptions<Scalar> options;
      options.max_iterations = 20;
      for (int side = 0; side < 2; ++side) {
        const Transform& torso_from_sole = side == support ? motion.torso_from_support : motion.torso_from_swing;
        ik::TaskStack<Scalar, 6, 1> stack;
        (void)stack.add(ik::pose_task<Scalar>(body_.leg_tree_frames[side].sole, 0, torso_from_sole));
        Eigen::Matrix<Scalar, 6, 1> q = targets_.template segment<6>(6 * side);
        const ik::IkResult<Scalar> r = numeric_ik_.solve(body_.leg_trees[side], stack, q, options);
        if (r.status != Status::ok && status == Status::ok) status = r.status;
        if (r.status != Status::invalid_input && r.status != Status::invalid_parameter) {
          targets_.template segment<6>(6 * side) = q;
        }
      }
    } else {
      for (int side = 0; side < 2; ++side) {
        const Transform& torso_from_sole = side == support ? motion.torso_from_support : motion.torso_from_swing;
        const leg::LegIkResult<Scalar> ik =
            leg::leg_ik(body_.leg, side == 0 ? leg::Side::left : leg::Side::right, torso_from_sole);
        if (ik.status != Status::ok && status == Status::ok) status = ik.status;
        if (ik.status == Status::ok || ik.status == Status::unreachable) {
          targets_.template segment<6>(6 * side) = ik.q;
        }
      }
    }
    // The mass model's CoM offset for the next cycle, from the pose just commanded.
    target_poses_valid_ = kinematics::forward_kinematics(body_.tree, targets_, target_poses_) == Status::ok;
    if (target_poses_valid_) {
      const kinematics::CenterOfMass<Scalar> com = kinematics::center_of_mass(body_.tree, target_poses_, 0);
      if (com.status == Status::ok) params_.motion.com_in_torso = com.com_in_reference;
    }
  }

  BodyModel<Scalar> body_;
  WalkerParams<Scalar> params_;
  capture_step::Params<Scalar> gait_;
  capture_step::Controller<Scalar> controller_;
  CommandFilter<Scalar> filter_{};
  WalkerStateMachine<Scalar> states_{};
  capture_step::ControllerOutput<Scalar> step_{};
  JointVector<Scalar> targets_ = JointVector<Scalar>::Zero();
  Mode mode_ = Mode::standing;
  Scalar mode_time_ = Scalar(0);
  Scalar lambda_ = Scalar(1);
  Scalar swing_target_yaw_ = Scalar(0);
  GroundPose<Scalar> swing_start_{};
  Vec2 commanded_ = Vec2::Zero();
  lipm::PlanarState<Scalar> model_{Vec2::Zero(), Vec2::Zero()};
  Scalar step_scale_ = Scalar(0);  ///< see WalkerParams::step_scale_gain
  Scalar lateral_scale_ = Scalar(0);  ///< see WalkerParams::lateral_scale_gain
  Scalar lateral_commanded_ = Scalar(0);           ///< V_y integrated since the last exchange [m]
  Scalar lateral_commanded_previous_ = Scalar(0);  ///< the same over the step before [m]
  Scalar lateral_measured_previous_ = Scalar(0);   ///< FK lateral step at the last exchange [m]
  bool lateral_previous_valid_ = false;
  Vec2 measured_step_ = Vec2::Zero();
  bool measured_step_valid_ = false;
  Scalar last_step_time_ = Scalar(0);
  Scalar sole_heading_[2] = {Scalar(0), Scalar(0)};  ///< world heading of each sole, IMU + FK [rad]
  Scalar heading_target_ = Scalar(0);               ///< commanded heading, integral of V_theta [rad]
  Vec2 settle_from_ = Vec2::Zero();
  Vec2 tilt_error_ = Vec2::Zero();  ///< measured minus planned torso (roll, pitch) [rad]
  bool last_exchanged_ = false;
  kinematics::FramePoses<Scalar, walker_frames> target_poses_{};  ///< FK of targets_ (root: torso)
  /// Legs not in closed form (BodyModel::leg_trees): one pose task of 6 rows per leg. MaxRows 6
  /// keeps every product below Eigen's GEMM threshold (no blocking workspace, which may use the heap).
  ik::IkSolver<Scalar, 6, 8, 1, 6> numeric_ik_{};
  bool target_poses_valid_ = false;
};

using Walkerf = Walker<float>;
using Walkerd = Walker<double>;
using WalkerParamsf = WalkerParams<float>;
using WalkerParamsd = WalkerParams<double>;

}  // namespace gait
}  // namespace capstep
