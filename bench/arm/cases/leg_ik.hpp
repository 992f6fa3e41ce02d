// Closed-form 6-DOF leg IK (capstep::leg::leg_ik, DARwIn-OP-class default leg) for one leg.
// Inputs: side (+1 left, -1 right), the sole pose in the root as a rotation matrix (row-major, 9)
// and a position [m] (3); outputs the six joint angles [rad], the reach error [m] and the status.
// The host draws joint angles in a walking range with the knee bent by >= 0.25 rad and builds the
// target by forward kinematics, so every case is reachable and away from the stretched-knee
// singularity. Tolerance: the knee comes from acos of |r|^2 / (2 t s) with d q4 = d cos / sin q4
// (sin q4 >= 0.25), the others from atan2 of products of float rotations: float rounding moves
// the angles by ~1e-6 rad; 2e-5 rad leaves a wide margin. Reach error 0 within 1e-6 m.
#pragma once

#include <capstep/kinematics/transform.hpp>
#include <capstep/leg/leg_ik.hpp>

#include "case_support.hpp"

namespace capstep_fw {

struct LegIk {
  static constexpr const char* name = "leg_ik";
  static constexpr int inputs = 13;
  static constexpr int outputs = 8;
  static constexpr int cases = 128;
  static constexpr Tolerance angle{2e-5f, 0.0f};
  static constexpr Tolerance tolerance[outputs] = {angle, angle, angle,         angle,
                                                   angle, angle, {1e-6f, 0.0f}, exact};

  template <typename S>
  static capstep::kinematics::Transform<S> pose(const S* in) noexcept {
    capstep::kinematics::Transform<S> root_from_sole;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) root_from_sole.rotation(r, c) = in[1 + 3 * r + c];
      root_from_sole.translation(r) = in[10 + r];
    }
    return root_from_sole;
  }

  template <typename S>
  static void run(const S* in, S* out) noexcept {
    using capstep::leg::Side;
    const capstep::leg::LegParameters<S> params;
    const auto r = capstep::leg::leg_ik(params, in[0] > S(0) ? Side::left : Side::right, pose(in));
    for (int k = 0; k < 6; ++k) out[k] = r.q(k);
    out[6] = r.reach_error;
    out[7] = code<S>(r.status);
  }

  /// Forward kinematics of the leg_model.hpp layout, written out independently of the library.
  static void sole_pose(const double* q, double side, double* in) noexcept {
    using namespace capstep::kinematics;
    const capstep::leg::LegParameters<double> p;
    const Vector3<double> hip(p.hip_in_root.x(), side * p.hip_in_root.y(), p.hip_in_root.z());
    const Vector3<double> sole(p.sole_in_ankle.x(), side * p.sole_in_ankle.y(), p.sole_in_ankle.z());
    const Matrix3<double> hip_rotation = rotation_z(q[0]) * rotation_x(q[1]) * rotation_y(q[2]);
    const Matrix3<double> shin_rotation = hip_rotation * rotation_y(q[3]);
    const Matrix3<double> foot_rotation = shin_rotation * rotation_y(q[4]) * rotation_x(q[5]);
    const Vector3<double> ankle = hip + hip_rotation * Vector3<double>(0, 0, -p.thigh_length) +
                                  shin_rotation * Vector3<double>(0, 0, -p.shin_length);
    const Vector3<double> at = ankle + foot_rotation * sole;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) in[1 + 3 * r + c] = foot_rotation(r, c);
      in[10 + r] = at(r);
    }
  }

  static bool draw(Rng& rng, double* in) noexcept {
    const double side = rng.uniform(0.0, 1.0) < 0.5 ? 1.0 : -1.0;
    const double q[6] = {rng.uniform(-0.5, 0.5), rng.uniform(-0.4, 0.4), rng.uniform(-1.2, 0.4),
                         rng.uniform(0.25, 2.0), rng.uniform(-1.0, 0.8), rng.uniform(-0.4, 0.4)};
    in[0] = side;
    sole_pose(q, side, in);
    return true;
  }
};

}  // namespace capstep_fw
