// The numeric IK (capstep::ik::IkSolver, damped least squares) on one DARwIn-OP-class leg with a
// sole pose task: one iteration (IkSolver::step) and a whole warm-started solve
// (IkSolver::solve), as a walking cycle runs it when the closed-form leg IK does not fit the
// robot. The tree and the task stack are built in prepare (untimed, once per robot in firmware).
// Inputs (both): side (+1 left, -1 right), the target sole pose in the root (rotation row-major
// 9, position 3 [m]) from the host's FK of random walking joint angles (knee >= 0.3 rad, away from
// the stretched-knee singularity), and the warm start: those angles plus up to +-0.05 rad each,
// the previous cycle's solution. Solve tolerances: 1e-5 m and 1e-4 rad (float resolves
// ~1e-7 m on these lever arms; a servo resolves 1.5e-3 rad).
// Tolerances: the step dq is a DLS solve from float FK and Jacobian, and the factorisation's
// regularising shift is Scalar-dependent by design (ik/dls.hpp: epsilon * trace(J J^T), about
// 1.2e-7 * 6 = 7e-7 in float, 1e-15 in double), which moves the step by up to shift / sigma_min^2
// (of the step's norm, in any component: the change lies along the weakest direction): below
// 7e-3 for sigma_min >= 0.01 (the damping threshold); the steps here are at most ~0.15 rad (warm
// starts within 0.05 rad per joint), so each component within 1e-3 rad.
// A whole solve is checked by what it promises, not by its angles: near a weakly observable
// direction (sigma_min ~ 0.01) the stop tolerances admit angles 1e-3 rad apart, so the outputs
// are the status and the final position and orientation errors, each within its stop tolerance
// of the host's (absolute 1e-5 m, 1e-4 rad), plus the angles to 5e-3 rad.
#pragma once

#include <capstep/ik/solver.hpp>
#include <capstep/ik/task.hpp>
#include <capstep/kinematics/tree.hpp>
#include <capstep/leg/leg_model.hpp>

#include "case_support.hpp"
#include "leg_ik.hpp"

namespace capstep_fw {
namespace detail {

template <typename S>
struct NumericLeg {
  capstep::kinematics::KinematicTree<S, 6, 8> tree;
  capstep::ik::TaskStack<S, 6, 1> stack;
  capstep::ik::IkSolver<S, 6, 8, 1, 6> solver;
  capstep::ik::SolveOptions<S> options;
  Eigen::Matrix<S, 6, 1> q_start;
};

template <typename S>
void prepare_numeric_leg(const S* in, NumericLeg<S>& leg) noexcept {
  using capstep::leg::Side;
  leg.tree = capstep::kinematics::KinematicTree<S, 6, 8>{};
  const capstep::leg::LegFrames frames = capstep::leg::add_leg(leg.tree, 0, capstep::leg::LegParameters<S>{},
                                                               in[0] > S(0) ? Side::left : Side::right);
  leg.stack = capstep::ik::TaskStack<S, 6, 1>{};
  (void)leg.stack.add(capstep::ik::pose_task<S>(frames.sole, 0, LegIk::pose(in)));
  leg.options.position_tolerance = S(1e-5);
  leg.options.orientation_tolerance = S(1e-4);
  for (int k = 0; k < 6; ++k) leg.q_start(k) = in[13 + k];
}

/// Side, target sole pose (13) from random walking angles, warm start (6) near them. False for
/// angles where the sole Jacobian's smallest singular value (the solver's estimate, dls.hpp) is
/// below the damping threshold: the tolerances above hold for sigma_min >= 0.01 only (there the
/// stop tolerances admit angles 1e-5 m / sigma_min apart, 1.2e-2 rad at the 8.5e-4 the hip and
/// ankle roll axes reach in line with the bent knee).
inline bool draw_numeric_leg(Rng& rng, double* in) noexcept {
  const double side = rng.uniform(0.0, 1.0) < 0.5 ? 1.0 : -1.0;
  const double q[6] = {rng.uniform(-0.5, 0.5), rng.uniform(-0.4, 0.4), rng.uniform(-1.2, 0.4),
                       rng.uniform(0.3, 2.0),  rng.uniform(-1.0, 0.8), rng.uniform(-0.4, 0.4)};
  in[0] = side;
  LegIk::sole_pose(q, side, in);
  for (int k = 0; k < 6; ++k) in[13 + k] = q[k] + rng.uniform(-0.05, 0.05);
  NumericLeg<double> leg;
  prepare_numeric_leg(in, leg);
  const Eigen::Matrix<double, 6, 1> q_target = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(q);
  capstep::kinematics::FramePoses<double, 8> poses;
  (void)capstep::kinematics::forward_kinematics(leg.tree, q_target, poses);
  capstep::kinematics::PoseJacobian<double, 6> J;
  (void)capstep::kinematics::jacobian_pose(leg.tree, poses, leg.stack.tasks[0].frame, 0,
                                           capstep::kinematics::Vector3<double>::Zero(), J);
  const capstep::ik::DampingParameters<double> damping;
  const auto s = capstep::ik::dls_step<double, 6, 6>(J, Eigen::Matrix<double, 6, 1>::Zero(), damping);
  return s.sigma_min >= damping.singular_threshold;
}

/// What both components share: the inputs, the per-case state and its preparation.
struct NumericLegCase {
  static constexpr int inputs = 19;

  template <typename S>
  using State = NumericLeg<S>;

  template <typename S>
  static void prepare(const S* in, State<S>& state) noexcept {
    prepare_numeric_leg(in, state);
  }
};

}  // namespace detail

/// One DLS iteration from the warm start: outputs dq (6) [rad] and the status.
struct IkIteration : detail::NumericLegCase {
  static constexpr const char* name = "ik_iteration";
  static constexpr int outputs = 7;
  static constexpr int cases = 128;
  static constexpr Tolerance dq{1e-3f, 0.0f};
  static constexpr Tolerance tolerance[outputs] = {dq, dq, dq, dq, dq, dq, exact};

  template <typename S>
  static void run(State<S>& state, const S*, S* out) noexcept {
    const auto s = state.solver.step(state.tree, state.stack, state.q_start, state.options);
    for (int k = 0; k < 6; ++k) out[k] = s.dq(k);
    out[6] = code<S>(s.status);
  }

  static bool draw(Rng& rng, double* in) noexcept { return detail::draw_numeric_leg(rng, in); }
};

/// A whole solve from the warm start: outputs the joint angles (6) [rad], the status, the final
/// position error [m] and orientation error [rad]; the host keeps only cases it solves (status ok).
struct IkSolve : detail::NumericLegCase {
  static constexpr const char* name = "ik_solve";
  static constexpr int outputs = 9;
  static constexpr int cases = 128;
  static constexpr Tolerance angle{5e-3f, 0.0f};
  static constexpr Tolerance tolerance[outputs] = {angle, angle, angle,         angle,        angle,
                                                   angle, exact, {1e-5f, 0.0f}, {1e-4f, 0.0f}};

  template <typename S>
  static void run(State<S>& state, const S*, S* out) noexcept {
    Eigen::Matrix<S, 6, 1> q = state.q_start;
    const auto r = state.solver.solve(state.tree, state.stack, q, state.options);
    for (int k = 0; k < 6; ++k) out[k] = q(k);
    out[6] = code<S>(r.status);
    out[7] = r.position_error;
    out[8] = r.orientation_error;
  }

  static bool draw(Rng& rng, double* in) noexcept {
    if (!detail::draw_numeric_leg(rng, in)) return false;
    State<double> state;
    prepare(in, state);
    double out[outputs];
    run(state, in, out);
    return out[6] == code<double>(capstep::Status::ok);
  }
};

}  // namespace capstep_fw
