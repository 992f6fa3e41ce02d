// Kinematics and IK of one DARwIn-OP-class leg (hip 0.037 m lateral, thigh 0.093 m, shin
// 0.093 m, ankle to sole 0.0335 m), side by side with orocos KDL on the identical chain (built by
// tests/kinematics/kdl_bridge.hpp, the same bridge the KDL cross-check test verifies):
//   BM_fk_kdl / BM_fk_capstep               FK of the sole
//   BM_jacobian_kdl / BM_jacobian_capstep   the 6x6 sole Jacobian (each includes its FK)
//   BM_ik_solve_kdl / BM_ik_solve_capstep   a whole numeric solve (KDL: ChainIkSolverPos_NR with
//                                           ChainIkSolverVel_wdls; capstep: ik::IkSolver)
//   BM_ik_solve_capstep_posture             docs/library.md's two-level stack: the same sole pose at
//                                           priority 0, ik::posture_task(1, 0.01) at priority 1
//   BM_ik_solve_analytic                    the closed-form leg::leg_ik
// Targets: a fixed seeded ring of reachable sole poses, one in four with the knee within 0.05 rad
// of stretched; every solve starts from the target's joint angles plus up to +-0.1 rad of noise,
// as a walking cycle's warm start would. Both numeric solvers get no joint limits (KDL's NR has
// none; the knee limit leg::add_leg sets is lifted) and at most 100 iterations. A solve counts as a `success` when the sole ends within
// 1e-6 m and 1e-5 rad of its target, checked afterwards with capstep's FK for both solvers
// (KDL's NR has one eps for translation and rotation: 1e-6, at least as strict as both).
// Counters: `allocs` (heap allocations per call), `success` (fraction), `iterations` (per solve).
#include <cstddef>
#include <limits>
#include <random>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_nr.hpp>
#include <kdl/chainiksolvervel_wdls.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

#include <capstep/ik/solver.hpp>
#include <capstep/kinematics/forward.hpp>
#include <capstep/kinematics/jacobian.hpp>
#include <capstep/leg/leg_ik.hpp>
#include <capstep/leg/leg_model.hpp>

#include "bench_support.hpp"
#include "fixtures.hpp"
#include "kdl_bridge.hpp"
#include "random.hpp"

namespace {

namespace kin = capstep::kinematics;
namespace ik = capstep::ik;
namespace leg = capstep::leg;

constexpr std::size_t kCases = 64;
constexpr double kPositionTolerance = 1e-6;     // [m]
constexpr double kOrientationTolerance = 1e-5;  // [rad]
constexpr int kMaxIterations = 100;

using Q = Eigen::Matrix<double, 6, 1>;

struct Case {
  Q q_start;                      // warm start [rad]
  kin::Transform<double> target;  // root_from_sole
  KDL::JntArray kdl_start{6};
  KDL::Frame kdl_target;
};

/// The leg, its KDL twin and the fixed ring of targets (built once).
struct LegBench {
  capstep_test::LegTree<double> tree;
  leg::LegParameters<double> params;
  leg::LegFrames frames;
  KDL::Chain chain;
  Case cases[kCases];

  LegBench()
      : frames(capstep_test::build_leg(tree, leg::Side::left)),
        chain(capstep_test::to_kdl_chain(tree, frames.sole)) {
    const double unlimited = std::numeric_limits<double>::max();
    (void)tree.set_joint_limits(frames.first_joint + leg::knee, -unlimited, unlimited);
    std::mt19937_64 rng(20261215u);
    std::uniform_real_distribution<double> noise(-0.1, 0.1);
    for (std::size_t n = 0; n < kCases; ++n) {
      const bool stretched = n % 4 == 0;
      const Q q_true = capstep_test::random_leg_q<double>(rng, stretched ? 0.0 : 0.3, stretched ? 0.05 : 2.0);
      Case& c = cases[n];
      c.target = sole(q_true);
      for (int j = 0; j < 6; ++j) c.q_start[j] = q_true[j] + noise(rng);
      for (int j = 0; j < 6; ++j) c.kdl_start(j) = c.q_start[j];
      c.kdl_target =
          KDL::Frame(capstep_test::to_kdl(c.target.rotation), capstep_test::to_kdl(c.target.translation));
    }
  }

  kin::Transform<double> sole(const Q& q) const {
    kin::FramePoses<double, 8> poses;
    (void)kin::forward_kinematics(tree, q, poses);
    return poses.root_from_frame[frames.sole];
  }

  /// True when FK(q) is within the tolerances of case n's target.
  bool solved(std::size_t n, const Q& q) const {
    const kin::Transform<double> X = sole(q);
    const kin::Transform<double>& T = cases[n].target;
    return (X.translation - T.translation).norm() <= kPositionTolerance &&
           kin::rotation_log<double>(T.rotation * X.rotation.transpose()).norm() <= kOrientationTolerance;
  }
};

const LegBench& bench_leg() {
  static const LegBench b;
  return b;
}

/// KDL's weighted DLS velocity solver, counting its calls: NR calls it once per iteration.
class CountingWdls : public KDL::ChainIkSolverVel_wdls {
 public:
  using KDL::ChainIkSolverVel_wdls::CartToJnt;
  using KDL::ChainIkSolverVel_wdls::ChainIkSolverVel_wdls;
  int CartToJnt(const KDL::JntArray& q_in, const KDL::Twist& v_in, KDL::JntArray& qdot_out) override {
    ++calls;
    return KDL::ChainIkSolverVel_wdls::CartToJnt(q_in, v_in, qdot_out);
  }
  long calls = 0;
};

void BM_fk_kdl(benchmark::State& state) {
  const LegBench& b = bench_leg();
  KDL::ChainFkSolverPos_recursive fk(b.chain);
  KDL::Frame out;
  std::size_t n = 0;
  capstep_bench::AllocationMeter allocs;
  for (auto _ : state) {
    fk.JntToCart(b.cases[n].kdl_start, out);
    benchmark::DoNotOptimize(out);
    n = (n + 1) % kCases;
  }
  allocs.report(state);
}

void BM_fk_capstep(benchmark::State& state) {
  const LegBench& b = bench_leg();
  kin::FramePoses<double, 8> poses;
  std::size_t n = 0;
  capstep_bench::AllocationMeter allocs;
  for (auto _ : state) {
    benchmark::DoNotOptimize(kin::forward_kinematics(b.tree, b.cases[n].q_start, poses));
    benchmark::DoNotOptimize(poses.root_from_frame[b.frames.sole]);
    n = (n + 1) % kCases;
  }
  allocs.report(state);
}

void BM_jacobian_kdl(benchmark::State& state) {
  const LegBench& b = bench_leg();
  KDL::ChainJntToJacSolver solver(b.chain);
  KDL::Jacobian J(6);
  std::size_t n = 0;
  capstep_bench::AllocationMeter allocs;
  for (auto _ : state) {
    solver.JntToJac(b.cases[n].kdl_start, J);
    benchmark::DoNotOptimize(J.data.data());
    n = (n + 1) % kCases;
  }
  allocs.report(state);
}

void BM_jacobian_capstep(benchmark::State& state) {
  const LegBench& b = bench_leg();
  kin::FramePoses<double, 8> poses;
  kin::PoseJacobian<double, 6> J;
  std::size_t n = 0;
  capstep_bench::AllocationMeter allocs;
  for (auto _ : state) {
    (void)kin::forward_kinematics(b.tree, b.cases[n].q_start, poses);  // the Jacobian needs FK
    benchmark::DoNotOptimize(
        kin::jacobian_pose(b.tree, poses, b.frames.sole, 0, kin::Vector3<double>::Zero(), J));
    benchmark::DoNotOptimize(J.data());
    n = (n + 1) % kCases;
  }
  allocs.report(state);
}

/// The numeric solvers behind a common call: solve case n from its warm start into q, return
/// the iterations taken.
struct KdlSolve {
  explicit KdlSolve(const LegBench& b)
      : bench(b), fk(b.chain), vel(b.chain), solver(b.chain, fk, vel, kMaxIterations, kPositionTolerance) {}
  long operator()(std::size_t n) {
    const long before = vel.calls;
    benchmark::DoNotOptimize(solver.CartToJnt(bench.cases[n].kdl_start, bench.cases[n].kdl_target, q));
    return vel.calls - before;
  }
  Q result() const {
    Q out;
    for (int j = 0; j < 6; ++j) out[j] = q(j);
    return out;
  }
  const LegBench& bench;
  KDL::ChainFkSolverPos_recursive fk;
  CountingWdls vel;
  KDL::ChainIkSolverPos_NR solver;
  KDL::JntArray q{6};
};

/// capstep's solver on the sole pose task alone (Levels = 1) or with docs/library.md's posture task
/// below it (Levels = 2; posture reference: the zero pose).
template <int Levels>
struct CapstepSolve {
  explicit CapstepSolve(const LegBench& b) : bench(b) {
    (void)stack.add(ik::pose_task<double>(b.frames.sole, 0, b.cases[0].target));
    if (Levels == 2) (void)stack.add(ik::posture_task<double>(1, 0.01));
    options.max_iterations = kMaxIterations;
    options.position_tolerance = kPositionTolerance;
    options.orientation_tolerance = kOrientationTolerance;
  }
  long operator()(std::size_t n) {
    stack.tasks[0].target = bench.cases[n].target;
    q = bench.cases[n].q_start;
    const ik::IkResult<double> r = solver.solve(bench.tree, stack, q, options);
    benchmark::DoNotOptimize(q);
    return r.iterations;
  }
  Q result() const { return q; }
  const LegBench& bench;
  ik::IkSolver<double, 6, 8, Levels, 6> solver;
  ik::TaskStack<double, 6, Levels> stack;
  ik::SolveOptions<double> options;
  Q q;
};

struct AnalyticSolve {
  explicit AnalyticSolve(const LegBench& b) : bench(b) {}
  long operator()(std::size_t n) {
    q = leg::leg_ik(bench.params, leg::Side::left, bench.cases[n].target).q;
    benchmark::DoNotOptimize(q);
    return 1;
  }
  Q result() const { return q; }
  const LegBench& bench;
  Q q;
};

/// Times `solve` over the ring; `success` and `iterations` come from one untimed pass over all
/// cases first (the same deterministic solves the timed loop repeats).
template <typename Solve>
void run_solves(benchmark::State& state) {
  const LegBench& b = bench_leg();
  Solve solve(b);
  long successes = 0, iterations = 0;
  for (std::size_t n = 0; n < kCases; ++n) {
    iterations += solve(n);
    successes += b.solved(n, solve.result()) ? 1 : 0;
  }
  std::size_t n = 0;
  capstep_bench::AllocationMeter allocs;
  for (auto _ : state) {
    benchmark::DoNotOptimize(solve(n));
    n = (n + 1) % kCases;
  }
  allocs.report(state);
  state.counters["success"] = benchmark::Counter(double(successes) / double(kCases));
  state.counters["iterations"] = benchmark::Counter(double(iterations) / double(kCases));
}

void BM_ik_solve_kdl(benchmark::State& state) { run_solves<KdlSolve>(state); }
void BM_ik_solve_capstep(benchmark::State& state) { run_solves<CapstepSolve<1>>(state); }
void BM_ik_solve_capstep_posture(benchmark::State& state) { run_solves<CapstepSolve<2>>(state); }
void BM_ik_solve_analytic(benchmark::State& state) { run_solves<AnalyticSolve>(state); }

}  // namespace

BENCHMARK(BM_fk_kdl);
BENCHMARK(BM_fk_capstep);
BENCHMARK(BM_jacobian_kdl);
BENCHMARK(BM_jacobian_capstep);
BENCHMARK(BM_ik_solve_kdl);
BENCHMARK(BM_ik_solve_capstep);
BENCHMARK(BM_ik_solve_capstep_posture);
BENCHMARK(BM_ik_solve_analytic);
