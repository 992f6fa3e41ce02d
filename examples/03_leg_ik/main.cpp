// 03: docs/library.md's kinematics snippet. Two DARwIn-OP-class legs hang from the torso; put the
// left sole 3 cm forward and 4 cm up with the closed-form leg IK, then with the numeric
// prioritised IK (sole pose first, posture last), and check both against FK.
#include <cstdio>

#include <capstep/capstep.hpp>

int main() {
  // --8<-- [readme-snippet]
  using namespace capstep;
  kinematics::KinematicTree<double, 12, 15> body;  // 12 joints, 15 frames, root = torso
  const leg::LegParametersd legs;                  // hip 0.037 m, thigh/shin 0.093 m, sole 0.0335 m
  const leg::LegFrames left = leg::add_leg(body, 0, legs, leg::Side::left);
  const leg::LegFrames right = leg::add_leg(body, 0, legs, leg::Side::right);

  const kinematics::Transform<double> torso_from_sole{
      kinematics::rotation_z(0.1), kinematics::Vector3<double>(0.03, 0.037, -0.18)};  // [m]
  const auto analytic = leg::leg_ik(legs, leg::Side::left, torso_from_sole);          // closed form

  ik::TaskStack<double, 12, 4> stack;
  (void)stack.add(ik::pose_task<double>(left.sole, 0, torso_from_sole, /*priority=*/0));
  (void)stack.add(ik::posture_task<double>(/*priority=*/1, 0.01));
  Eigen::Matrix<double, 12, 1> q = Eigen::Matrix<double, 12, 1>::Zero();
  q[left.first_joint + leg::knee] = q[right.first_joint + leg::knee] = 0.5;  // warm start [rad]
  ik::IkSolver<double, 12, 15> solver;                                       // no heap inside
  const auto numeric = solver.solve(body, stack, q);                         // numeric
  // --8<-- [readme-snippet]
  const Eigen::Matrix<double, 6, 1> q_left = q.segment<6>(left.first_joint);
  std::printf(
      "analytic %s: knee %.4f rad\nnumeric  %s in %d iterations: knee %.4f rad, "
      "|error| %.1e m\nmax |difference| %.2e rad\n",
      to_string(analytic.status), analytic.q[leg::knee], to_string(numeric.status), numeric.iterations,
      q_left[leg::knee], numeric.position_error, (analytic.q - q_left).cwiseAbs().maxCoeff());
  const bool agree = (analytic.q - q_left).cwiseAbs().maxCoeff() < 1e-5;
  return analytic.status == Status::ok && numeric.status == Status::ok && agree ? 0 : 1;
}
