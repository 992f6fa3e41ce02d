// Cross-check against orocos KDL: FK (ChainFkSolverPos_recursive) and the tip Jacobian
// (ChainJntToJacSolver) on the same chains: random serial chains and the DARwIn-OP-class leg.
#include <catch2/catch.hpp>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

#include <capstep/kinematics/forward.hpp>
#include <capstep/kinematics/jacobian.hpp>

#include "fixtures.hpp"
#include "kdl_bridge.hpp"
#include "random.hpp"

namespace kin = capstep::kinematics;
using capstep::Status;
using namespace capstep_test;

namespace {

template <int N, int F>
void compare_with_kdl(const kin::KinematicTree<double, N, F>& tree, int tip,
                      const Eigen::Matrix<double, N, 1>& q) {
  const KDL::Chain chain = to_kdl_chain(tree, tip);
  REQUIRE(chain.getNrOfJoints() == static_cast<unsigned>(N));
  KDL::JntArray q_kdl(N);
  for (int j = 0; j < N; ++j) q_kdl(j) = q[j];
  KDL::Frame frame;
  KDL::ChainFkSolverPos_recursive fk(chain);
  REQUIRE(fk.JntToCart(q_kdl, frame) >= 0);
  KDL::Jacobian J_kdl(N);
  KDL::ChainJntToJacSolver jac(chain);
  REQUIRE(jac.JntToJac(q_kdl, J_kdl) >= 0);

  kin::FramePoses<double, F> poses;
  REQUIRE(kin::forward_kinematics(tree, q, poses) == Status::ok);
  kin::PoseJacobian<double, N> J;
  REQUIRE(kin::jacobian_pose(tree, poses, tip, 0, kin::Vector3<double>::Zero(), J) == Status::ok);
  INFO("q " << q.transpose());
  const kin::Transform<double>& X = poses.root_from_frame[tip];
  for (int r = 0; r < 3; ++r) {
    CHECK(X.translation[r] == Approx(frame.p(r)).margin(1e-12));
    for (int c = 0; c < 3; ++c) CHECK(X.rotation(r, c) == Approx(frame.M(r, c)).margin(1e-12));
  }
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < N; ++c) CHECK(J(r, c) == Approx(J_kdl(r, c)).margin(1e-12));
  }
}

}  // namespace

TEST_CASE("kdl: FK and tip Jacobian equal KDL on random serial chains", "[kinematics][kdl]") {
  auto rng = seeded_rng(201);
  for (int n = 0; n < 100; ++n) {
    RandomTree<double> tree;
    const RandomTreeFrames f = build_random_tree(rng, tree);
    // KDL chains are serial: copy chain A (root to tip_a, 4 joints) of the random tree.
    kin::KinematicTree<double, 4, 7> chain_a;
    int at = 0;
    int path[kTreeFrames], len = 0;
    for (int i = f.tip_a; i > 0; i = tree.frame(i).parent) path[len++] = i;
    for (int k = len - 1; k >= 0; --k) {
      const auto& fr = tree.frame(path[k]);
      at = fr.joint >= 0 ? chain_a.add_revolute(at, fr.parent_from_frame_at_zero, fr.axis_in_frame).frame
                         : chain_a.add_fixed(at, fr.parent_from_frame_at_zero).frame;
    }
    REQUIRE(chain_a.complete());
    INFO("case " << n);
    compare_with_kdl(chain_a, at, random_q<double, 4>(rng));
  }
}

TEST_CASE("kdl: FK and foot Jacobian equal KDL on the DARwIn-OP-class leg", "[kinematics][kdl]") {
  auto rng = seeded_rng(202);
  for (int n = 0; n < 100; ++n) {
    LegTree<double> tree;
    const auto leg = build_leg(tree, n % 2 ? capstep::leg::Side::left : capstep::leg::Side::right);
    INFO("case " << n);
    compare_with_kdl(tree, leg.sole, random_leg_q<double>(rng, 0.0, n % 4 == 0 ? 1e-3 : 2.0));
  }
}
