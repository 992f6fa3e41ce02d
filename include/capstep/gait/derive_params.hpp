// The walker's parameters derived from a robot description (robot/description.hpp): what a team
// that vendors capstep gets without tuning. Each value below says where it comes from: a formula
// on the description, or the measured reason for a constant (capstep's MuJoCo harness on three
// kid-size models with different masses, leg lengths, feet and servos; docs/simulation.md).
//
//   com_height      h = c_z - s_z at the stance pose: each ankle straight below its hip at 0.9 l,
//                   l = thigh + shin (knees bent enough to step), soles flat; c the whole-body
//                   CoM and s the soles, by leg IK (derive_stance_pose) and FK of the body
//                   model. The legs' own masses rise as the knees bend, so h is not the zero
//                   pose's CoM offset plus 0.9 l (D1)
//   lateral_offset  delta = |hip_y + sole_y|: each sole under its hip (the feet at hip width) (D2)
//   apex_offset     alpha = 0.8 delta: short, quick steps (the lateral apex close to the
//                   exchange; at 0.5 delta the steps get long and slow and sideways walking falls) (D3)
//   zmp_x_max       0.577 of the sole's half length, zmp_y_max 0.455 of its half width: the CoP kept
//                   in the sole's central part with compliant servos (the fractions that walk the
//                   DARwIn-OP-class model, 0.03 and 0.015 m on its 0.104 x 0.066 m sole)     (D4)
//   step_x_max      0.65 l: the longest sagittal step the leg reaches from the bent stance   (D5)
//   command limits  the filter's max_lateral is the gait's V_y^max and max_forward its V_x^max,
//                   so one bound applies to each component                                  (D6)
//   servo lag       no target correction (thesis 5.3.2; gait::correct_servo_targets stays a
//                   component of its own): with the feed-forward (D8) it changed nothing
//                   measurable on the DARwIn-OP-class model (kp 20), and on the kp 21 model it
//                   made walking in place drift back at 0.04 m/s and 0.2 m/s fall at 5.2 s  (D7)
//   feed-forward    gravity_feedforward with the servos' mean kp, whenever kp is known: every
//                   position servo sags under the support leg's load (tau / kp)            (D8)
//   stride feedback stride_feedback_gain 0.1 per step, the scale within +-0.7 and the in-place
//                   offset within a quarter of the gait's V^max: V_x and V_y from the strides FK
//                   measures. Without it the same gait walks far off the command, fast on all
//                   three models (maker_convention forward 0.1 at 0.198, sideways 0.05 at 0.097:
//                   a scale of -0.5, so +-0.5 binds and 0.7 does not), drifts 0.02-0.03 m/s
//                   walking in place, and 8 of the walk table's 27 runs pass                 (D9)
//   CoM measurement measurement_weight w = 1 - 0.93^(100 Hz / rate): 7% per cycle at 100 Hz, a
//                   0.14 s time constant at any rate (at a 0.67 s one the gait rocks in pitch) (D11)
//   lookahead       0.04 s: the placed CoM leads the pendulum by about the servos' lag        (D12)
//   tilt feedback   (roll 0.3, pitch 1) of the measured torso tilt: compliant servos pitch the
//                   torso and a torso-relative swing leg then lands short or long; pitch 1 is the
//                   geometric correction (the swing sole placed from the torso as it stands);
//                   without it maker_convention (kp 21) falls walking forward at 0.1 m/s (D13)
//   heading         heading_feedback when the setup's IMU yaw does not drift                 (D15)
//   swing           step_height 0.035 m: at 0.025 m the compliant legs' sag eats the lift and
//                   maker_convention falls at 2.1 s. The horizontal swing ends a servo lag
//                   (0.02 s, damping over kp of hobby servos: 15-22 ms on the three models) before
//                   the lift curve touches down, swing_end = p_td - 0.02 s / 2 tau with p_td =
//                   curves::push_lift_touchdown() = 0.579: ending later (0.7) lands the foot
//                   while it still moves forward, so it slides and the steps come out short (D16)
//   acceleration    the command filter's accel_x 0.1 m/s^2 (V_x^max 0.3 in 3 s, about 8 steps):
//                   with the swing at the servos' speed (D18) a quicker start to V_x^max falls.
//                   Measured from standing to 0.3 m/s: at 0.4 and 0.2 darwin_class and
//                   maker_convention fall within 2-4 s; at 0.15 maker_convention falls in 2 of 3
//                   noisy runs; at 0.1 all four models (with the published OP3) walk, noise
//                   seeds 1-3 included, and the walk table passes                           (D20)
//   V_x^max         min(0.33 l / 2 tau, 0.65 w h_s / dp): the nominal step at V_x^max, S = 2 tau V,
//                   a third of the leg (longer ones fall: darwin_class at 0.39 l, other_humanoid
//                   at 0.42 l, maker_convention with noise at 0.36 l), and the swing's hip pitch
//                   at 65% of the slowest servo's no-load speed w. The swing foot moves S against
//                   the hip, h_s = 0.9 l above the ankle, in dp 2 tau (dp = swing_end -
//                   swing_begin), so the hip turns at V / (h_s dp). The published OP3 (4.6 rad/s)
//                   walks 0.240 of 0.26 and no faster than 0.245 whatever it is commanded; the
//                   rest of the servos' speed goes to the lift's knee travel and the load (D21)
//   V_y^max         the speed whose wide exchange location is omega = 1.4 delta:
//                   V_y = (omega - delta) / (tau(delta) + tau(omega)) (params.hpp). At 1.5 delta
//                   the OP3 walks 17% too fast and other_humanoid 15% too slow with noise; at
//                   1.4 delta all four models walk it within 7%, noise seeds 1-3 included  (D22)
//   braking         the command filter's brake_x 0.5 m/s^2 (V_x^max to a stop in about 0.6 s, two
//                   steps): the capture-step controller brakes by its footsteps. From V_x^max
//                   forward and from -0.15 m/s, at 0.2 to 5 m/s^2 (5: a stop within one cycle)
//                   none of the four models fell, noise seeds 0-3; at D20's 0.1 a stop took 3 s
//                   and a reversal 0.3 -> -0.15 averaged -0.08 m/s over the next 9 s (-0.14 to
//                   -0.15 at 0.5)                                                          (D24)
//   ankle check     ankle_stiffness_margin (DerivedWalkerParams) = 2 kp_ankle / (M g h_a): below
//                   1 the ankle servos cannot hold a lean (Booster T1 at kp 75: 0.93, falls back)  (D23)
//   (D10, the lateral stride gain, and D14, a backward gait schedule, were folded into D9 or
//   dropped: with the stride velocity feedback no model needs them.)
//   stale readings  max_stale_time max(0.05 s, 3 cycles): a quarter of a 0.2 s step on held
//                   angles at most, and never less than a lost reply and its retry     (D17)
//   joint speed     max_joint_speed = the slowest leg servo's max_speed (no-load speed), when
//                   every one is known: the swing leg's targets move no faster than its servos
//                   can follow, its joints together (joint_speed_limit.hpp). Without it the knee
//                   lags the hip in the lift, the foot swings forward, and darwin_class
//                   (5.8 rad/s) and the published OP3 model (4.6 rad/s) fall walking backward at
//                   0.15 m/s                                                               (D18)
//   step measure    step_measure_delay 0.02 s, D16's servo lag: the stride feedback measures a
//                   step once its foot is down. At the exchange a speed-limited foot is still in
//                   the air, the step reads short and the feedback makes the gait too fast (the
//                   OP3 model +22-30% at 0.1 and 0.2 m/s); 0.02-0.04 s pass its table, 0.05 s
//                   (its lag) lets the next swing start first                            (D19)
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "capstep/curves.hpp"
#include "capstep/gait/body_model.hpp"
#include "capstep/gait/leg_solver.hpp"
#include "capstep/gait/walker_params.hpp"
#include "capstep/kinematics/com.hpp"
#include "capstep/kinematics/forward.hpp"
#include "capstep/leg/leg_ik.hpp"
#include "capstep/robot/description.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace gait {

/// What the description does not say about the robot's controller.
template <typename Scalar>
struct RobotSetup {
  Scalar control_rate = Scalar(100);         ///< [Hz] walker updates per second
  bool imu_heading = false;                  ///< the IMU's yaw does not drift: heading feedback (D15)
  bool balance = true;                       ///< the capture-step balance (false: reference steps only)
  Scalar stance_leg_fraction = Scalar(0.9);  ///< hips above the ankles standing, of the leg length (D1)
};

template <typename Scalar>
struct DerivedWalkerParams {
  WalkerParams<Scalar> params{};
  /// ok; invalid_parameter (the description fails validate(), its body model cannot be built, a
  /// non-positive control rate, or the derived gait limits are infeasible)
  Status status = Status::invalid_parameter;
  /// D23, a check rather than a parameter: the two ankle pitch servos' stiffness over the body's
  /// toppling stiffness about the ankle axes at the stance pose, (kp_l + kp_r) / (M g h_a), h_a the
  /// CoM's height above the ankle axes. Leaning by theta, gravity's moment is M g h_a theta and the
  /// position servos' 2 kp theta: below 1 a lean grows, and the robot cannot stand on its servos
  /// without a CoM feedback that the walker does not have (it falls back within about 2 s). 0 when
  /// an ankle pitch kp is not known. (M includes the feet, which makes the check conservative.)
  Scalar ankle_stiffness_margin = Scalar(0);
};

/// D1's stance pose of `body` (make_body_model(description)): each sole level, its ankle straight
/// below its hip at `leg_fraction` of the leg length (description.leg). The closed form
/// (leg::leg_ik) of description.leg gives the angles. A leg mounted in another chain order
/// (leg_chain.hpp) is not the closed form's: those angles (hip roll and yaw zero here, where the
/// order alone changes nothing) warm-start the numeric IK of the leg as built, which puts its
/// sole at the pose whatever its offsets. Legs in the canonical order keep the closed form's
/// angles (exact for a closed-form leg; for one modelled from its axes, within its few-mm misses).
/// ok; unreachable or not_converged (a leg cannot take the pose); invalid_parameter (a bad body,
/// or a reordered leg in a build without the numeric IK, CAPSTEP_NO_NUMERIC_LEG_IK).
template <typename Scalar>
[[nodiscard]] Status derive_stance_pose(const robot::RobotDescription<Scalar>& description,
                                        const BodyModel<Scalar>& body, Scalar leg_fraction,
                                        JointVector<Scalar>& stance) noexcept {
  if (body.status != Status::ok) return Status::invalid_parameter;
  const leg::LegParameters<Scalar>& leg = description.leg;
  const Scalar leg_length = leg.thigh_length + leg.shin_length;
  stance.setZero();
  kinematics::Transform<Scalar> torso_from_sole[2];
  for (int side = 0; side < 2; ++side) {
    const Side s = side_from_index(side);
    const kinematics::Vector3<Scalar> ankle =
        leg.hip_for(s) - leg_fraction * leg_length * kinematics::Vector3<Scalar>::UnitZ();
    torso_from_sole[side] = kinematics::translation<Scalar>(ankle + leg.sole_for(s));
    const leg::LegIkResult<Scalar> ik = leg::leg_ik(leg, s, torso_from_sole[side]);
    if (ik.status != Status::ok) return ik.status;
    stance.template segment<6>(6 * side) = ik.q;
  }
  if (description.canonical_chains()) return Status::ok;
  LegSolver<Scalar> solver;
  solver.max_iterations = 100;  // from the closed form's angles: a handful of iterations
  return solver.solve(body, torso_from_sole, stance);
}

/// Every WalkerParams value from `description` and `setup` (D1-D22 above).
template <typename Scalar>
[[nodiscard]] DerivedWalkerParams<Scalar> derive_walker_params(
    const robot::RobotDescription<Scalar>& description, const RobotSetup<Scalar>& setup = {}) noexcept {
  DerivedWalkerParams<Scalar> out;
  WalkerParams<Scalar>& p = out.params;
  // [s] The servos' lag behind their targets, one constant for D16 and D19: damping over kp of
  // hobby servos is 15-22 ms on the three repository models, and 0.02-0.04 s walk the published
  // OP3 model too, whose own 0.05 s does not (D19).
  const Scalar servo_lag = Scalar(0.02);
  const BodyModel<Scalar> body = make_body_model(description);
  if (body.status != Status::ok || !std::isfinite(setup.control_rate) || !(setup.control_rate > Scalar(0)) ||
      !(setup.stance_leg_fraction > Scalar(0) && setup.stance_leg_fraction < Scalar(1))) {
    return out;
  }
  const leg::LegParameters<Scalar>& leg = description.leg;
  const Scalar leg_length = leg.thigh_length + leg.shin_length;
  // D1: the stance pose, then its CoM height above the soles.
  JointVector<Scalar> stance;
  if (derive_stance_pose(description, body, setup.stance_leg_fraction, stance) != Status::ok) return out;
  kinematics::FramePoses<Scalar, walker_frames> poses;
  if (kinematics::forward_kinematics(body.tree, stance, poses) != Status::ok) return out;
  const kinematics::CenterOfMass<Scalar> com = kinematics::center_of_mass(body.tree, poses, 0);
  if (com.status != Status::ok) return out;
  const Scalar sole_z = poses.root_from_frame[body.frames[0].sole].translation.z();
  // D23: the ankle pitch servos against the body toppling about them.
  const Scalar ankle_kp = description.joints[4].stiffness + description.joints[10].stiffness;
  const Scalar com_over_ankle =
      com.com_in_reference.z() - poses.root_from_frame[body.frames[0].joint_frame[4]].translation.z();
  if (description.joints[4].stiffness > Scalar(0) && description.joints[10].stiffness > Scalar(0) &&
      com_over_ankle > Scalar(0))
    out.ankle_stiffness_margin = ankle_kp / (com.mass * p.limits.gravity * com_over_ankle);

  capture_step::Limits<Scalar>& L = p.limits;
  L.com_height = com.com_in_reference.z() - sole_z;                              // D1
  L.lateral_offset = std::abs(leg.hip_in_root.y() + leg.sole_in_ankle.y());      // D2
  L.apex_offset = Scalar(0.8) * L.lateral_offset;                                // D3
  L.zmp_x_max = Scalar(0.03 / 0.052) * Scalar(0.5) * description.foot_size.x();  // D4
  L.zmp_y_max = Scalar(0.015 / 0.033) * Scalar(0.5) * description.foot_size.y();
  L.step_x_max = Scalar(0.65) * leg_length;  // D5
  p.command.accel_x = Scalar(0.1);           // D20
  p.command.brake_x = Scalar(0.5);           // D24
  p.controller.balance = setup.balance;

  Scalar kp = Scalar(0);
  for (const robot::ServoJoint<Scalar>& servo : description.joints)
    kp += servo.stiffness / Scalar(robot::leg_joint_count);
  p.gravity_feedforward = kp > Scalar(0);  // D8
  if (p.gravity_feedforward) p.gravity.stiffness = kp;
  p.stride_feedback_gain = Scalar(0.1);  // D9
  p.stride_scale_limit = Scalar(0.7);
  p.stride_offset_limit = Scalar(0.25);
  p.measurement_weight = Scalar(1) - std::pow(Scalar(0.93), Scalar(100) / setup.control_rate);  // D11
  p.lookahead = Scalar(0.04);                                                                   // D12
  p.motion.tilt_feedback = Eigen::Matrix<Scalar, 2, 1>(Scalar(0.3), Scalar(1));                 // D13
  p.heading_feedback = setup.imu_heading;                                                       // D15
  p.motion.step_height = Scalar(0.035);                                                         // D16
  p.motion.push_depth = Scalar(0.1);
  p.motion.lift = LiftCurve::push_into_ground;
  p.max_stale_time = std::max(Scalar(0.05), Scalar(3) / setup.control_rate);  // D17
  Scalar slowest = std::numeric_limits<Scalar>::infinity();
  for (const robot::ServoJoint<Scalar>& servo : description.joints)
    slowest = std::min(slowest, servo.max_speed);
  p.max_joint_speed = slowest > Scalar(0) && std::isfinite(slowest) ? slowest : Scalar(0);  // D18
  p.step_measure_delay = servo_lag;                                                         // D19
  // tau, C and delta do not depend on the speed limits (D21, D22 below need them): a slow gait
  // gives them, whose exchange-location solve converges on any valid leg.
  L.max_velocity_x = L.max_velocity_y = Scalar(1e-3);
  const capture_step::Params<Scalar> gait = capture_step::make_params(L);
  if (gait.status != Status::ok) return out;
  const Scalar lag_phase = servo_lag / (Scalar(2) * gait.tau);  // D16: the swing ends a lag early
  p.motion.swing_end =
      std::max(p.motion.swing_begin + Scalar(0.1), curves::push_lift_touchdown<Scalar>() - lag_phase);
  // D21: the nominal step a third of the leg, the swing's hip within the servos' speed.
  L.max_velocity_x = Scalar(0.33) * leg_length / (Scalar(2) * gait.tau);
  if (p.max_joint_speed > Scalar(0)) {
    const Scalar hip_height = setup.stance_leg_fraction * leg_length;  // h_s [m]
    const Scalar swing_phase = p.motion.swing_end - p.motion.swing_begin;
    L.max_velocity_x =
        std::min(L.max_velocity_x, Scalar(0.65) * p.max_joint_speed * hip_height * swing_phase);
  }
  // D22: the lateral speed whose wide exchange location is 1.4 delta.
  const Scalar omega = Scalar(1.4) * gait.delta;
  L.max_velocity_y =
      (omega - gait.delta) / (gait.tau + capture_step::detail::half_step_time(gait.C, gait.alpha, omega));
  p.command.max_forward = L.max_velocity_x;  // D6
  p.command.max_lateral = L.max_velocity_y;
  out.status = capture_step::make_params(L).status == Status::ok ? Status::ok : Status::invalid_parameter;
  return out;
}

}  // namespace gait
}  // namespace capstep

/// Explicit instantiation for one Scalar (see walker.hpp, CAPSTEP_EXTERN_TEMPLATES).
#define CAPSTEP_DERIVE_PARAMS_INSTANCES(EXTERN, S)                                              \
  EXTERN template capstep::gait::DerivedWalkerParams<S> capstep::gait::derive_walker_params<S>( \
      const capstep::robot::RobotDescription<S>&, const capstep::gait::RobotSetup<S>&) noexcept;

#ifdef CAPSTEP_EXTERN_TEMPLATES
CAPSTEP_DERIVE_PARAMS_INSTANCES(extern, float)
CAPSTEP_DERIVE_PARAMS_INSTANCES(extern, double)
#endif
