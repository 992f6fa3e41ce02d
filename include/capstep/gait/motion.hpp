// The walker's motion generator: from the step targets of one cycle (support frame, step phase,
// where the swing foot started and where it must land, where the CoM should be) to the poses of
// both soles in the torso frame, which the leg IK turns into joint targets. Thesis 4.4-4.6 (the
// interpolation between step targets), with the curves of capstep/curves.hpp.
//
// Frames: the support frame S sits on the support sole (x forward along the foot, z up, on the
// ground); the torso frame T is the root of the leg chains. The torso pose is chosen so that the
// whole-body CoM lands on the requested CoM: S_from_T = (R, p) with R = Rz(yaw_T) Ry(pitch) and
// p = (c_x, c_y, h) - R com_in_torso, where com_in_torso comes from the mass model (thesis 2.4,
// "F_c = T_c m_c"; a constant offset here, refreshed by the caller from FK when it wants).
// Departures from the thesis:
//  - the torso yaw is half the swing foot's yaw (both feet share a turn), which is continuous
//    across support exchange because the new swing foot is the old support foot;
//  - the swing foot's horizontal motion uses a selectable curve on a phase window, its height the
//    thesis' lift or "push into the ground" curve (implicit double support, thesis 5.5);
//  - the support foot is flat on the ground at the origin of S by definition;
//  - tilt feedback (off by default): compliant servos let the loaded support leg sag, so the real
//    torso is tilted from the planned one (a kid-size robot's knees pitch it back by several
//    degrees). The swing leg is commanded in the torso frame, so a torso pitched back by e swings
//    the foot forward by about (torso height) * e: forward steps get longer, backward steps
//    shorter or cancelled. With tilt_feedback = (k_roll, k_pitch) the swing sole is placed
//    from a torso tilted by those fractions of the measured error (input torso_tilt_error), so
//    it lands where the support frame wants it; the support leg still aims at the planned torso.
//    Not in the thesis.
#pragma once

#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include "capstep/curves.hpp"
#include "capstep/kinematics/transform.hpp"
#include "capstep/scalar.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace gait {

/// A foot on the ground: position [m] and heading [rad] in the support frame.
template <typename Scalar>
struct GroundPose {
  Eigen::Matrix<Scalar, 2, 1> position = Eigen::Matrix<Scalar, 2, 1>::Zero();
  Scalar yaw = Scalar(0);
};

/// The swing foot's height profile.
enum class LiftCurve : std::uint8_t {
  sine,              ///< curves::lift, (1 - cos 2 pi p) / 2: up and down, touching at p = 0 and 1
  push_into_ground,  ///< curves::push_lift: dips below the ground before landing (thesis 5.5)
};

/// The swing foot's horizontal profile (and its yaw), on the phase window [swing_begin, swing_end].
enum class SwingCurve : std::uint8_t {
  smoothstep,  ///< curves::smoothstep
  quintic,     ///< curves::quintic (minimum jerk, zero acceleration at both ends)
  sagittal,    ///< curves::sagittal with `sagittal_slope` (the thesis' x curve)
};

template <typename Scalar>
struct MotionParams {
  Scalar com_height = Scalar(0.21);  ///< CoM above the support sole [m]
  Eigen::Matrix<Scalar, 3, 1> com_in_torso = Eigen::Matrix<Scalar, 3, 1>::Zero();  ///< mass model [m]
  Scalar step_height = Scalar(0.025);                                              ///< swing foot lift [m]
  Scalar push_depth = Scalar(0.1);  ///< push_into_ground trough, fraction of step_height
  Scalar torso_pitch = Scalar(0);   ///< forward lean [rad]
  LiftCurve lift = LiftCurve::push_into_ground;
  SwingCurve swing = SwingCurve::quintic;
  Scalar sagittal_slope = Scalar(1.5);  ///< exchange slope of SwingCurve::sagittal
  Scalar swing_begin = Scalar(0.05);    ///< phase where the horizontal swing starts
  Scalar swing_end = Scalar(0.85);      ///< ... and ends (the foot then descends in place)
  /// Fractions of torso_tilt_error (roll, pitch) the swing sole makes up, each in [0, 1].
  Eigen::Matrix<Scalar, 2, 1> tilt_feedback = Eigen::Matrix<Scalar, 2, 1>::Zero();

  bool valid() const noexcept {
    return capstep::detail::all_finite(com_height, step_height, push_depth, torso_pitch, sagittal_slope,
                                       swing_begin, swing_end) &&
           capstep::detail::all_finite(com_in_torso, tilt_feedback) && com_height > Scalar(0) &&
           step_height >= Scalar(0) && push_depth >= Scalar(0) && push_depth <= Scalar(1) &&
           swing_begin >= Scalar(0) && swing_end <= Scalar(1) && swing_begin < swing_end &&
           tilt_feedback.minCoeff() >= Scalar(0) && tilt_feedback.maxCoeff() <= Scalar(1);
  }
};

/// The step targets of one cycle, in the support frame.
template <typename Scalar>
struct MotionInput {
  Scalar phase = Scalar(0);         ///< step progress in [0, 1] (clamped)
  GroundPose<Scalar> swing_start;   ///< where the swing foot lifted off
  GroundPose<Scalar> swing_target;  ///< where it lands (the footstep)
  Eigen::Matrix<Scalar, 2, 1> com = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< desired CoM (x, y) [m]
  /// Measured minus planned torso tilt (roll, pitch) [rad], Z-Y-X angles of the torso in the
  /// support frame (planned: roll 0, pitch torso_pitch); used with MotionParams::tilt_feedback.
  Eigen::Matrix<Scalar, 2, 1> torso_tilt_error = Eigen::Matrix<Scalar, 2, 1>::Zero();
};

template <typename Scalar>
struct MotionOutput {
  kinematics::Transform<Scalar> support_from_torso;  ///< torso pose in the support frame
  kinematics::Transform<Scalar> torso_from_support;  ///< support sole in the torso frame (leg IK)
  kinematics::Transform<Scalar> torso_from_swing;    ///< swing sole in the torso frame (leg IK)
  kinematics::Transform<Scalar> support_from_swing;  ///< swing sole in the support frame
  Scalar torso_yaw;                                  ///< [rad] in the support frame
  Status status;  ///< ok; invalid_input (NaN/Inf: feet side by side under the CoM height);
                  ///< invalid_parameter (bad params: the same safe pose)
};

namespace detail {

template <typename Scalar>
inline Scalar swing_progress(const MotionParams<Scalar>& params, Scalar phase) noexcept {
  const Scalar u = (phase - params.swing_begin) / (params.swing_end - params.swing_begin);
  switch (params.swing) {
    case SwingCurve::smoothstep: return curves::smoothstep(u).value;
    case SwingCurve::quintic: return curves::quintic(u).value;
    case SwingCurve::sagittal: return curves::sagittal(u, params.sagittal_slope).value;
  }
  return curves::quintic(u).value;
}

template <typename Scalar>
inline Scalar lift_height(const MotionParams<Scalar>& params, Scalar phase) noexcept {
  if (params.lift == LiftCurve::sine) return params.step_height * curves::lift(phase).value;
  return params.step_height * curves::push_lift(phase, params.push_depth).value;
}

template <typename Scalar>
inline bool finite_input(const MotionInput<Scalar>& in) noexcept {
  return capstep::detail::all_finite(in.phase, in.swing_start.position, in.swing_target.position,
                                     in.swing_start.yaw, in.swing_target.yaw, in.com, in.torso_tilt_error);
}

}  // namespace detail

/// Sole poses for one cycle (see the file comment for the frames and the construction).
template <typename Scalar>
[[nodiscard]] inline MotionOutput<Scalar> generate_motion(const MotionParams<Scalar>& params,
                                                          const MotionInput<Scalar>& in) noexcept {
  using V3 = Eigen::Matrix<Scalar, 3, 1>;
  using kinematics::Transform;
  MotionOutput<Scalar> out{};
  MotionInput<Scalar> use = in;
  out.status = Status::ok;
  const bool params_ok = params.valid();
  if (!params_ok || !detail::finite_input(in)) {
    out.status = params_ok ? Status::invalid_input : Status::invalid_parameter;
    use = MotionInput<Scalar>{};  // a safe pose: swing foot on the support foot's spot, CoM above it
  }
  const MotionParams<Scalar> p = params_ok ? params : MotionParams<Scalar>{};
  const Scalar phase = capstep::detail::clamp(use.phase, Scalar(0), Scalar(1));

  // Swing sole in the support frame.
  const Scalar s = detail::swing_progress(p, phase);
  const Eigen::Matrix<Scalar, 2, 1> xy =
      use.swing_start.position + (use.swing_target.position - use.swing_start.position) * s;
  const Scalar swing_yaw = use.swing_start.yaw + (use.swing_target.yaw - use.swing_start.yaw) * s;
  out.support_from_swing.rotation = kinematics::rotation_z(swing_yaw);
  out.support_from_swing.translation = V3(xy.x(), xy.y(), detail::lift_height(p, phase));

  // Torso: halfway between the feet's headings, pitched, placed so the CoM is where asked.
  out.torso_yaw = Scalar(0.5) * swing_yaw;
  const Eigen::Matrix<Scalar, 3, 3> torso_heading = kinematics::rotation_z(out.torso_yaw);  // used twice
  out.support_from_torso.rotation = torso_heading * kinematics::rotation_y(p.torso_pitch);
  out.support_from_torso.translation =
      V3(use.com.x(), use.com.y(), p.com_height) - out.support_from_torso.rotation * p.com_in_torso;

  out.torso_from_support = out.support_from_torso.inverse();
  if (p.tilt_feedback.maxCoeff() > Scalar(0)) {
    // The torso as it really stands (tilted by the fed-back error): the swing sole from it.
    Transform<Scalar> tilted = out.support_from_torso;
    const Eigen::Matrix<Scalar, 2, 1> fed = p.tilt_feedback.cwiseProduct(use.torso_tilt_error);
    tilted.rotation =
        torso_heading * kinematics::rotation_y(p.torso_pitch + fed.y()) * kinematics::rotation_x(fed.x());
    out.torso_from_swing = tilted.inverse() * out.support_from_swing;
  } else {
    out.torso_from_swing = out.torso_from_support * out.support_from_swing;
  }
  return out;
}

using GroundPosef = GroundPose<float>;
using GroundPosed = GroundPose<double>;
using MotionParamsf = MotionParams<float>;
using MotionParamsd = MotionParams<double>;
using MotionInputf = MotionInput<float>;
using MotionInputd = MotionInput<double>;

}  // namespace gait
}  // namespace capstep
