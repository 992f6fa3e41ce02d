// Three stages of the reference walker's cycle alone (walker_cycle.hpp times the whole update),
// on the DARwIn-OP-class body (capstep/gait/darwin_op.hpp), so the cycle's cost splits by stage:
//
//   walker_com_estimate   gait::estimate_com: FK + CoM of the measured joints (also the mass
//                         model's CoM in the torso), the IMU's level frame, the support sole's
//                         position and both soles' headings
//   walker_feedforward    what the walker does with its new targets: gait::gravity_feedforward
//                         (kp 20) from their sines and cosines (the leg IK's, here inputs), the
//                         local-frame recursion without an FK pass
//   walker_motion         gait::generate_motion: both soles in the torso frame from the step
//                         targets (tilt feedback on, as derive_walker_params sets it)
//
// The controller's share is capture_controller_update (capture_step.hpp), the two legs' IK twice
// leg_ik (leg_ik.hpp).
//
// Inputs are drawn around the walker's stance (knees bent ~0.8 rad) in the ranges a walking
// robot's joints visit. Tolerances: positions through the ~0.3 m torso-to-sole chains carry
// ~1e-7 m of float rounding; 1e-5 m. Angles (atan2 of float rotations) ~1e-6 rad; 2e-5 rad. The
// feed-forward offsets are torques of ~3 N m over kp 20 with ~1e-6 relative rounding; 1e-5 rad.
#pragma once

#include <array>
#include <cmath>

#include <capstep/gait/com_estimator.hpp>
#include <capstep/gait/darwin_op.hpp>
#include <capstep/gait/gravity_feedforward.hpp>
#include <capstep/gait/motion.hpp>
#include <capstep/kinematics/com.hpp>
#include <capstep/kinematics/forward.hpp>
#include <capstep/kinematics/transform.hpp>

#include "case_support.hpp"

namespace capstep_fw {
namespace detail {

/// 12 leg angles (left then right: hip yaw, roll, pitch, knee, ankle pitch, roll) near the stance.
inline void draw_leg_angles(Rng& rng, double* q) noexcept {
  for (int side = 0; side < 2; ++side) {
    double* l = q + 6 * side;
    l[0] = rng.uniform(-0.3, 0.3);
    l[1] = rng.uniform(-0.15, 0.15);
    l[2] = rng.uniform(-0.8, 0.1);
    l[3] = rng.uniform(0.3, 1.4);
    l[4] = rng.uniform(-0.8, 0.1);
    l[5] = rng.uniform(-0.15, 0.15);
  }
}

template <typename S>
inline capstep::gait::JointVector<S> leg_angles(const S* in) noexcept {
  capstep::gait::JointVector<S> q;
  for (int k = 0; k < capstep::gait::walker_joints; ++k) q(k) = in[k];
  return q;
}

/// The body model of each case, built untimed (a stateful component, case_support.hpp).
struct OnDarwinBody {
  template <typename S>
  struct State {
    capstep::gait::BodyModel<S> body = capstep::gait::darwin_op_body<S>();
  };

  template <typename S>
  static void prepare(const S*, State<S>&) noexcept {}
};

}  // namespace detail

struct WalkerComEstimate : detail::OnDarwinBody {
  static constexpr const char* name = "walker_com_estimate";
  static constexpr int inputs = 16;  // 12 angles, IMU roll, pitch, yaw [rad], support (0/1)
  static constexpr int outputs = 9;  // CoM, support sole in the other, headings, tilt (2 each), status
  static constexpr int cases = 128;
  static constexpr Tolerance length{1e-5f, 0.0f};
  static constexpr Tolerance angle{2e-5f, 0.0f};
  static constexpr Tolerance tolerance[outputs] = {length, length, length, length, angle,
                                                   angle,  angle,  angle,  exact};

  template <typename S>
  static void run(State<S>& state, const S* in, S* out) noexcept {
    namespace kin = capstep::kinematics;
    const kin::Matrix3<S> world_from_torso =
        kin::rotation_z(in[14]) * kin::rotation_y(in[13]) * kin::rotation_x(in[12]);
    const auto e = capstep::gait::estimate_com(state.body, detail::leg_angles(in), world_from_torso,
                                               in[15] > S(0.5) ? capstep::Side::right : capstep::Side::left);
    out[0] = e.com_in_support.x();
    out[1] = e.com_in_support.y();
    out[2] = e.support_sole_in_other.x();
    out[3] = e.support_sole_in_other.y();
    out[4] = e.sole_heading[0];
    out[5] = e.sole_heading[1];
    out[6] = e.torso_tilt.x();
    out[7] = e.torso_tilt.y();
    out[8] = code<S>(e.status);
  }

  static bool draw(Rng& rng, double* in) noexcept {
    detail::draw_leg_angles(rng, in);
    in[12] = rng.uniform(-0.2, 0.2);
    in[13] = rng.uniform(-0.2, 0.2);
    in[14] = rng.uniform(-3.0, 3.0);
    in[15] = rng.uniform(0.0, 1.0) < 0.5 ? 0.0 : 1.0;
    return true;
  }
};

struct WalkerFeedforward : detail::OnDarwinBody {
  static constexpr const char* name = "walker_feedforward";
  // 12 target angles, load (x, y) over g, support share, support, then each angle's sine and cosine
  static constexpr int inputs = 40;
  static constexpr int outputs = 13;  // 12 target offsets [rad], status
  static constexpr int cases = 128;
  static constexpr Tolerance offset{1e-5f, 0.0f};
  static constexpr Tolerance tolerance[outputs] = {offset, offset, offset, offset, offset, offset, offset,
                                                   offset, offset, offset, offset, offset, exact};

  template <typename S>
  static void run(State<S>& state, const S* in, S* out) noexcept {
    namespace kin = capstep::kinematics;
    const capstep::gait::BodyModel<S>& body = state.body;
    const capstep::gait::JointVector<S> q = detail::leg_angles(in);
    std::array<capstep::detail::SineCosine<S>, capstep::gait::walker_joints> sin_cos;
    for (int k = 0; k < capstep::gait::walker_joints; ++k) sin_cos[k] = {in[16 + 2 * k], in[17 + 2 * k]};
    capstep::gait::GravityFeedforwardParams<S> params;
    params.stiffness = S(20);
    const int support = in[15] > S(0.5) ? 1 : 0;
    const kin::Vector3<S> load_up(in[12], in[13], S(1));  // per unit mass, over g
    const auto ff =
        capstep::gait::gravity_feedforward(params, body.tree, q, sin_cos, load_up, body.frames[support].sole,
                                           body.frames[1 - support].sole, in[14]);
    for (int k = 0; k < 12; ++k) out[k] = ff.target(k) - q(k);
    out[12] = code<S>(ff.status);
  }

  static bool draw(Rng& rng, double* in) noexcept {
    detail::draw_leg_angles(rng, in);
    in[12] = rng.uniform(-0.3, 0.3);  // the pendulum's acceleration over g
    in[13] = rng.uniform(-0.3, 0.3);
    in[14] = rng.uniform(0.5, 1.0);
    in[15] = rng.uniform(0.0, 1.0) < 0.5 ? 0.0 : 1.0;
    for (int k = 0; k < 12; ++k) {
      in[16 + 2 * k] = std::sin(in[k]);
      in[17 + 2 * k] = std::cos(in[k]);
    }
    return true;
  }
};

struct WalkerMotion {
  static constexpr const char* name = "walker_motion";
  static constexpr int inputs = 11;  // phase, swing start and target (x, y, yaw), CoM (x, y), tilt error (2)
  static constexpr int outputs = 8;  // support, swing sole in the torso (3 + 3) [m], torso yaw [rad], status
  static constexpr int cases = 128;
  static constexpr Tolerance length{1e-5f, 0.0f};
  static constexpr Tolerance tolerance[outputs] = {length, length, length,        length,
                                                   length, length, {2e-5f, 0.0f}, exact};

  template <typename S>
  static void run(const S* in, S* out) noexcept {
    capstep::gait::MotionParams<S> params;
    params.step_height = S(0.035);
    params.swing_end = S(0.7);
    params.com_in_torso = capstep::kinematics::Vector3<S>(S(0.005), S(0), S(-0.03));
    params.tilt_feedback = Eigen::Matrix<S, 2, 1>(S(0.3), S(0.75));
    capstep::gait::MotionInput<S> mi;
    mi.phase = in[0];
    mi.swing_start.position = Eigen::Matrix<S, 2, 1>(in[1], in[2]);
    mi.swing_start.yaw = in[3];
    mi.swing_target.position = Eigen::Matrix<S, 2, 1>(in[4], in[5]);
    mi.swing_target.yaw = in[6];
    mi.com = Eigen::Matrix<S, 2, 1>(in[7], in[8]);
    mi.torso_tilt_error = Eigen::Matrix<S, 2, 1>(in[9], in[10]);
    const capstep::gait::MotionOutput<S> m = capstep::gait::generate_motion(params, mi);
    for (int k = 0; k < 3; ++k) {
      out[k] = m.torso_from_support.translation(k);
      out[3 + k] = m.torso_from_swing.translation(k);
    }
    out[6] = m.torso_yaw;
    out[7] = code<S>(m.status);
  }

  static bool draw(Rng& rng, double* in) noexcept {
    const double side = rng.uniform(0.0, 1.0) < 0.5 ? 1.0 : -1.0;  // the swing foot's side
    in[0] = rng.uniform(0.0, 1.0);
    in[1] = rng.uniform(-0.06, 0.06);
    in[2] = side * rng.uniform(0.07, 0.12);
    in[3] = rng.uniform(-0.3, 0.3);
    in[4] = rng.uniform(-0.06, 0.06);
    in[5] = side * rng.uniform(0.07, 0.12);
    in[6] = rng.uniform(-0.3, 0.3);
    in[7] = rng.uniform(-0.03, 0.03);
    in[8] = side * rng.uniform(0.0, 0.05);
    in[9] = rng.uniform(-0.1, 0.1);
    in[10] = rng.uniform(-0.1, 0.1);
    return true;
  }
};

}  // namespace capstep_fw
