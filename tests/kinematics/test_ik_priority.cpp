// Strict priority in the prioritised IK (ik/solver.hpp, thesis 2.3): a lower level (here the
// posture task) never spoils the top one. The README's stack - the left sole's pose at priority
// 0, ik::posture_task(1, w) - on the README body (two legs from the torso), double only.
//   - the fixed case where the posture once parked the knee on its limit and the pose ended
//     `unreachable`, and the same body without explicit limits (leg::add_leg's default knee
//     limit keeps leg::leg_ik's branch);
//   - a property over random stacks (posture weight and reference, joint limits, warm start,
//     knees on their limits): the stack ends `ok` and its top error is no worse than the pose
//     task's alone, in about as many iterations.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iomanip>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <catch2/catch.hpp>

#include <capstep/ik/solver.hpp>
#include <capstep/leg/leg_ik.hpp>
#include <capstep/leg/leg_model.hpp>

#include "generators.hpp"
#include "random.hpp"

namespace kin = capstep::kinematics;
namespace ik = capstep::ik;
namespace leg = capstep::leg;
using capstep::Status;

namespace {

using Q = Eigen::Matrix<double, 12, 1>;
using Q6 = Eigen::Matrix<double, 6, 1>;

/// The README body: 12 joints, 15 frames, the torso as root; add_leg's default limits.
struct Body {
  kin::KinematicTree<double, 12, 15> tree;
  leg::LegParametersd params;
  leg::LegFrames left, right;
  Body()
      : left(leg::add_leg(tree, 0, params, leg::Side::left)),
        right(leg::add_leg(tree, 0, params, leg::Side::right)) {}
  kin::Transform<double> left_sole(const Q& q) const {
    kin::FramePoses<double, 15> poses;
    (void)kin::forward_kinematics(tree, q, poses);
    return poses.root_from_frame[left.sole];
  }
};

struct Solved {
  ik::IkResult<double> result;
  Q q;
  double position_error;     // of the sole pose at the returned q [m]
  double orientation_error;  // [rad]
};

/// Solves the left sole's pose (priority 0), with the posture task at priority 1 when
/// posture_weight > 0.
Solved solve(const Body& body, const kin::Transform<double>& target, const Q& start, double posture_weight,
             const Q& reference = Q::Zero(), const ik::SolveOptions<double>& options = {}) {
  ik::TaskStack<double, 12, 4> stack;
  (void)stack.add(ik::pose_task<double>(body.left.sole, 0, target, 0));
  if (posture_weight > 0) (void)stack.add(ik::posture_task<double>(1, posture_weight));
  stack.posture_reference = reference;
  ik::IkSolver<double, 12, 15> solver;
  Solved s{{}, start, 0, 0};
  s.result = solver.solve(body.tree, stack, s.q, options);
  const kin::Transform<double> X = body.left_sole(s.q);
  s.position_error = (X.translation - target.translation).norm();
  s.orientation_error = kin::rotation_log<double>(target.rotation * X.rotation.transpose()).norm();
  return s;
}

/// The left sole's 6 x 6 Jacobian at the left leg's angles q6: its smallest singular value and
/// trace(J J^T).
struct SoleJacobian {
  double sigma_min, trace;
};
SoleJacobian sole_jacobian(const Body& body, const Q6& q6) {
  Q q = Q::Zero();
  q.head<6>() = q6;
  kin::FramePoses<double, 15> poses;
  (void)kin::forward_kinematics(body.tree, q, poses);
  kin::PoseJacobian<double, 12> J;
  (void)kin::jacobian_pose(body.tree, poses, body.left.sole, 0, kin::Vector3<double>::Zero(), J);
  const Eigen::Matrix<double, 6, 6> J_left = J.leftCols<6>();
  return {Eigen::JacobiSVD<Eigen::Matrix<double, 6, 6>>(J_left).singularValues()[5], J_left.squaredNorm()};
}

/// Largest joint-angle distance the sole's pose error allows from the closed form's angles:
/// |dq| <= |dx| / sigma_min of the sole Jacobian there (twice, for the linearisation).
double joint_bound(const Body& body, const Q6& analytic, const Solved& s) {
  return 2 * (s.position_error + s.orientation_error) / sole_jacobian(body, analytic).sigma_min + 1e-12;
}

Q left_leg(double yaw, double roll, double pitch, double knee, double ankle_pitch, double ankle_roll) {
  Q q = Q::Zero();
  q.head<6>() << yaw, roll, pitch, knee, ankle_pitch, ankle_roll;
  return q;
}

}  // namespace

TEST_CASE("ik priority: the posture at priority 1 leaves the pose at priority 0 its knee", "[ik][priority]") {
  Body body;
  for (const leg::LegFrames& f : {body.left, body.right}) {
    REQUIRE(body.tree.set_joint_limits(f.first_joint + leg::knee, 0.0, 2.3) == Status::ok);
  }
  // The knee needs 0.11 rad; the posture reference (0) pulls it onto its limit (0), where the
  // knee has no first-order effect on the leg length.
  const Q q_true = left_leg(-0.36, 0.07, -1.08, 0.11, -0.46, -0.37);
  const kin::Transform<double> target = body.left_sole(q_true);
  Q start = q_true;
  start[leg::knee] = 0.21;
  const Solved alone = solve(body, target, start, 0);
  const Solved stacked = solve(body, target, start, 0.01);
  INFO("alone: " << capstep::to_string(alone.result.status) << " in " << alone.result.iterations
                 << ", stacked: " << capstep::to_string(stacked.result.status) << " in "
                 << stacked.result.iterations << ", knee " << stacked.q[leg::knee] << ", error "
                 << stacked.position_error);
  REQUIRE(alone.result.status == Status::ok);
  CHECK(stacked.result.status == Status::ok);
  CHECK(stacked.position_error <= 1e-6);
  CHECK(stacked.orientation_error <= 1e-5);
  // The same leg angles as the closed form (the leg is not redundant), in as many iterations as
  // the pose alone: with the right leg already at its reference the posture has nothing to do.
  const leg::LegIkResult<double> analytic = leg::leg_ik(body.params, leg::Side::left, target);
  REQUIRE(analytic.status == Status::ok);
  CHECK((stacked.q.head<6>() - analytic.q).cwiseAbs().maxCoeff() <= joint_bound(body, analytic.q, stacked));
  CHECK(stacked.q.tail<6>().cwiseAbs().maxCoeff() == 0.0);
  CHECK(stacked.result.iterations <= alone.result.iterations);
  // Strictly: the posture's steps lie in the pose's null space, so the left leg takes the pose
  // task's own path, up to the projector's factorisation shift eps trace(J J^T) (dls.hpp): it
  // leaves the fraction shift / sigma_min^2 of the posture's pull (here 0.21 rad on the knee)
  // per iteration in the pose's weakest direction.
  const SoleJacobian J = sole_jacobian(body, analytic.q);
  const double leak = stacked.result.iterations * std::numeric_limits<double>::epsilon() * J.trace /
                      (J.sigma_min * J.sigma_min) * 0.21;
  CAPTURE((stacked.q - alone.q).transpose(), J.sigma_min, leak);
  CHECK((stacked.q - alone.q).cwiseAbs().maxCoeff() <= leak);
}

TEST_CASE("ik priority: leg::add_leg's default knee limit keeps the numeric IK on leg_ik's branch",
          "[ik][priority]") {
  const Body body;  // no explicit limits
  for (const leg::LegFrames& f : {body.left, body.right}) {
    CHECK(body.tree.lower_limits()[f.first_joint + leg::knee] == 0.0);
    CHECK(body.tree.upper_limits()[f.first_joint + leg::knee] ==
          Approx(3.14159265358979323846).epsilon(1e-15));
  }
  const Q q_true = left_leg(-0.36, 0.07, -1.08, 0.11, -0.46, -0.37);
  const kin::Transform<double> target = body.left_sole(q_true);
  Q start = q_true;
  start[leg::knee] = 0.21;
  const Solved stacked = solve(body, target, start, 0.01);
  const leg::LegIkResult<double> analytic = leg::leg_ik(body.params, leg::Side::left, target);
  INFO(capstep::to_string(stacked.result.status)
       << " knee " << stacked.q[leg::knee] << " leg_ik knee " << analytic.q[leg::knee]);
  CHECK(stacked.result.status == Status::ok);
  CHECK(stacked.q[leg::knee] >= 0.0);
  CHECK((stacked.q.head<6>() - analytic.q).cwiseAbs().maxCoeff() <= joint_bound(body, analytic.q, stacked));
}

TEST_CASE("ik priority: a knee on a narrow limit is released for the pose (seeded property failures)",
          "[ik][priority]") {
  // Two cases the random stacks below found, each `unreachable` before the fix.
  struct Case {
    const char* what;
    Q q_true, lower, upper, start;
  };
  const Q inf = Q::Constant(10.0);
  Case cases[2];
  // (1) The hip pitch fixed by its limits, the knee limited to [0, 1.1e-5] and needed at 0: the
  // minimum-norm step bends the hip and ankle, not the stretched knee, and pushes the knee a
  // rounding-sized 5e-9 up; clamping every joint the step overshoots clamped the knee with the
  // hip, and it stayed on its upper limit (1e-6 m short). One clamp per pass: the hip, then the
  // knee moves down.
  cases[0].what = "hip pitch fixed, knee in [0, 1.1e-5] needed at 0";
  cases[0].q_true = left_leg(-0.8, -0.5, -1.2, 0, -1, -0.5);
  cases[0].lower = -inf;
  cases[0].upper = inf;
  cases[0].lower.head<6>() << -0.8, -0.52427635192871092, -1.2, 0, -1.0858577251434327, -0.5;
  cases[0].upper.head<6>() << -0.8, -0.49999996423721316, -1.2, 1.0764598846435547e-05, -1,
      -0.49995729923248289;
  cases[0].start = left_leg(-0.8, -0.52427635192871092, -1.2, 0, -1.0858577132225036, -0.5);
  // (2) The knee limited to [0, 0.031] and needed at 0.031, starting stretched on 0: no
  // first-order effect there, and the escape from a singular limit skipped ranges narrower than
  // twice SolveOptions::limit_escape (0.2 rad). It now moves such a joint to its range's middle.
  cases[1].what = "knee in [0, 0.031] needed at 0.031, starting stretched";
  cases[1].q_true =
      left_leg(-0.258800770, -0.356988594, -0.864878291, 0.030742877, -0.209608402, -0.491632364);
  cases[1].lower = -inf;
  cases[1].upper = inf;
  cases[1].lower.head<6>() << -0.681192234, -0.874781628, -0.864878291, 0, -0.765605980, -0.573928338;
  cases[1].upper.head<6>() << 0.097119753, -0.333120264, -0.620614431, 0.030742877, 0.282653187, -0.151790195;
  cases[1].start = left_leg(-0.305706400, -0.369111686, -0.817089216, 0, -0.146372828, -0.535365929);
  for (const Case& c : cases) {
    Body body;
    for (int j = 0; j < 12; ++j) REQUIRE(body.tree.set_joint_limits(j, c.lower[j], c.upper[j]) == Status::ok);
    const kin::Transform<double> target = body.left_sole(c.q_true);
    for (const double weight : {0.0, 0.01}) {
      const Solved s = solve(body, target, c.start, weight, c.q_true);
      INFO(c.what << ", posture weight " << weight << ": " << capstep::to_string(s.result.status) << " in "
                  << s.result.iterations << ", error " << s.position_error << " m, knee " << s.q[leg::knee]);
      CHECK(s.result.status == Status::ok);
      CHECK(s.position_error <= 1e-6);
      CHECK(s.orientation_error <= 1e-5);
    }
  }
}

namespace {

/// One random stack of the property below: every choice is one of 96 uniforms in [0, 1].
struct RandomStack {
  Body body;
  Q q_true, lo, hi, reference, start;
  double weight = 0;
  kin::Transform<double> target;
};
constexpr std::size_t random_stack_uniforms = 96;

RandomStack random_stack(const std::vector<double>& u) {
  std::size_t k = 0;
  const auto draw = [&](double lo, double hi) { return lo + (hi - lo) * u.at(k++); };
  RandomStack c;
  // Target angles: both legs in a human-like range; one left knee in four within 0.05 rad of
  // stretched, one in ten exactly stretched.
  const double lo_range[6] = {-0.8, -0.5, -1.2, 0.05, -1.0, -0.5};
  const double hi_range[6] = {0.8, 0.5, 0.8, 2.3, 1.0, 0.5};
  for (int j = 0; j < 12; ++j) c.q_true[j] = draw(lo_range[j % 6], hi_range[j % 6]);
  const double knee_kind = draw(0, 1);
  if (knee_kind < 0.25) c.q_true[leg::knee] = knee_kind < 0.1 ? 0.0 : draw(0, 0.05);
  // Limits around them: each side 0 to 0.6 rad away (0: the target needs the joint on its
  // limit), the knee never below 0.
  for (int j = 0; j < 12; ++j) {
    const double below = draw(0, 1) < 0.15 ? 0.0 : draw(0, 0.6);
    const double above = draw(0, 1) < 0.15 ? 0.0 : draw(0, 0.6);
    c.lo[j] = c.q_true[j] - below;
    c.hi[j] = c.q_true[j] + above;
    if (j % 6 == leg::knee) c.lo[j] = std::max(0.0, c.lo[j]);
    (void)c.body.tree.set_joint_limits(j, c.lo[j], c.hi[j]);  // lo <= hi by construction
  }
  // Posture: a random in-limit reference, weight log-uniform in [1e-3, 1].
  for (int j = 0; j < 12; ++j) c.reference[j] = draw(c.lo[j], c.hi[j]);
  c.weight = std::pow(10.0, draw(-3, 0));
  // Warm start: the target angles +-0.1 rad within the limits; the right leg anywhere within
  // them. One in four: the left knee on its lower limit, where the reference may push it.
  for (int j = 0; j < 12; ++j) {
    c.start[j] = j < 6 ? c.q_true[j] + draw(-0.1, 0.1) : draw(c.lo[j], c.hi[j]);
    c.start[j] = std::min(c.hi[j], std::max(c.lo[j], c.start[j]));
  }
  if (draw(0, 1) < 0.25) c.start[leg::knee] = c.lo[leg::knee];
  c.target = c.body.left_sole(c.q_true);
  return c;
}

/// The sole's pose error e at q (position [m], rotation [rad]) and the left leg's columns of its
/// Jacobian; returns g = J^T e, the descent direction of |e|^2 / 2.
Q6 pose_gradient(const RandomStack& c, const Q& q, Eigen::Matrix<double, 6, 1>& e,
                 Eigen::Matrix<double, 6, 6>& J_left) {
  kin::FramePoses<double, 15> poses;
  (void)kin::forward_kinematics(c.body.tree, q, poses);
  kin::PoseJacobian<double, 12> J;
  (void)kin::jacobian_pose(c.body.tree, poses, c.body.left.sole, 0, kin::Vector3<double>::Zero(), J);
  const kin::Transform<double>& X = poses.root_from_frame[c.body.left.sole];
  e.head<3>() = c.target.translation - X.translation;
  e.tail<3>() = kin::rotation_log<double>(c.target.rotation * X.rotation.transpose());
  J_left = J.leftCols<6>();
  return J_left.transpose() * e;
}

/// Whether the left leg's q is a local minimum of the bounded least-squares problem the pose
/// task poses, min |e(q)|^2 over lo <= q <= hi.
/// First order (Karush-Kuhn-Tucker): the descent direction g = J^T e vanishes on the free
/// joints and points out of the limit on a joint resting on one. Up to the stall: a damped step
/// lowers |e|^2 by at least |g|^2 / (sigma_max^2 + lambda^2) (lambda^2 <= 16 lambda_max^2, the
/// trust region's largest), and the solver stops once that is below progress_tolerance |e|^2,
/// so |g| <= sqrt(progress_tolerance (sigma_max^2 + lambda^2)) |e|.
/// Second order: the Hessian of |e|^2 / 2 over the joints no limit holds (free, or on a limit
/// with |g_j| within that bound) is positive semidefinite (central differences of g, which
/// are accurate to ~1e-12 here): a saddle also passes the first-order test, and is no excuse.
bool at_bounded_local_minimum(const RandomStack& c, const Q& q) {
  Eigen::Matrix<double, 6, 1> e;
  Eigen::Matrix<double, 6, 6> J_left;
  const Q6 g = pose_gradient(c, q, e, J_left);
  const ik::SolveOptions<double> o;
  const double sigma_max = Eigen::JacobiSVD<Eigen::Matrix<double, 6, 6>>(J_left).singularValues()[0];
  const double lambda2 = 16 * o.damping.max_damping * o.damping.max_damping;
  const double bound = std::sqrt(o.progress_tolerance * (sigma_max * sigma_max + lambda2)) * e.norm();
  bool held[6] = {};  // by a limit: fixed, or on a limit with g pointing out of it
  for (int j = 0; j < 6; ++j) {
    held[j] = !(c.hi[j] > c.lo[j]) || (q[j] <= c.lo[j] && g[j] < -bound) || (q[j] >= c.hi[j] && g[j] > bound);
    if (held[j]) continue;
    if (q[j] <= c.lo[j] && g[j] <= bound) continue;  // on its limit, g within the bound
    if (q[j] >= c.hi[j] && g[j] >= -bound) continue;
    if (std::abs(g[j]) > bound) return false;
  }
  const double h = 1e-6;  // [rad]
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Identity();
  for (int j = 0; j < 6; ++j) {
    if (held[j]) continue;
    Q plus = q, minus = q;
    plus[j] += h;
    minus[j] -= h;
    Eigen::Matrix<double, 6, 1> e_h;
    Eigen::Matrix<double, 6, 6> J_h;
    const Q6 dg = pose_gradient(c, plus, e_h, J_h) - pose_gradient(c, minus, e_h, J_h);
    for (int i = 0; i < 6; ++i) {
      if (!held[i]) H(i, j) = -dg[i] / (2 * h);  // the Hessian of |e|^2 / 2 is -dg/dq
    }
  }
  H = (0.5 * (H + H.transpose())).eval();
  const double min_eigenvalue =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>>(H).eigenvalues()[0];
  return min_eigenvalue >= -1e-9 * H.trace();
}

/// The pose alone ends ok, or unreachable at a local minimum of its bounded problem (a limit the
/// target needs exactly and a near-singular leg: no descent method leaves it).
bool alone_as_required(const RandomStack& c, const Solved& alone) {
  return alone.result.status == Status::ok ||
         (alone.result.status == Status::unreachable && at_bounded_local_minimum(c, alone.q));
}

/// A census case, replayed from its levels (uniform = level / 2^24), which the census prints.
struct CensusCase {
  const char* what;
  std::array<std::int32_t, random_stack_uniforms> levels;
};

/// Solves each case's stack, the pose alone and with the posture, and hands them to
/// check(stack, alone, stacked) (with the statuses in the message).
template <std::size_t N, typename Check>
void replay(const CensusCase (&cases)[N], Check check) {
  for (const CensusCase& k : cases) {
    std::vector<double> u(random_stack_uniforms);
    for (std::size_t i = 0; i < u.size(); ++i) u[i] = static_cast<double>(k.levels[i]) / double(1 << 24);
    const RandomStack c = random_stack(u);
    const Solved alone = solve(c.body, c.target, c.start, 0);
    const Solved stacked = solve(c.body, c.target, c.start, c.weight, c.reference);
    INFO(k.what << ": alone " << capstep::to_string(alone.result.status) << " in " << alone.result.iterations
                << ", error " << alone.position_error << " m, knee " << alone.q[leg::knee] << "; stacked "
                << capstep::to_string(stacked.result.status) << " in " << stacked.result.iterations
                << ", error " << stacked.position_error << " m, knee " << stacked.q[leg::knee]);
    check(c, alone, stacked);
  }
}

/// Ended ok, within the tolerances, in fewer than `iterations`.
void check_ok(const Solved& s, int iterations) {
  CHECK(s.result.status == Status::ok);
  CHECK(s.position_error <= 1e-6);
  CHECK(s.orientation_error <= 1e-5);
  CHECK(s.result.iterations < iterations);
}

}  // namespace

// Three stacks of the census that ended `not_converged`: the target needs the left knee on its
// limit at the stretched singularity (0, or 5e-5 above it) and the posture's reference bends
// it. Within 1e-4 rad of stretched, the posture leaks into the pose's near-singular direction
// (the projector's shift is within a decade of sigma_min^2 there) and bends the knee by ~1e-5
// rad a step; the pose straightens it again, one step later, from its second-order error. The
// exchange alternates (a 2-cycle, never a step below lower_step_tolerance), both errors at
// their floors; before the stop rule of an exchange (solver.hpp) each ran out of iterations.
TEST_CASE("ik priority: the posture bending a knee the pose needs stretched on its limit ends ok",
          "[ik][priority]") {
  const CensusCase cases[] = {
      {"CAPSTEP_SEED=4, case 9592",
       {8362458,  1072544,  2752160,  14490930, 10169300, 640096,   15094954, 5750350,  15174637, 10479920,
        7593758,  15684268, 1521735,  16585118, 13619213, 6977801,  1964840,  3750238,  14257859, 8622920,
        731151,   12401902, 5445150,  2746227,  13107165, 3471781,  13019798, 3531750,  15650117, 4799486,
        1634461,  4552528,  11070679, 10212583, 2265675,  4913408,  4840920,  10565124, 9702578,  13301448,
        12075921, 4463145,  10265978, 6157307,  9362876,  15001107, 9422984,  15650486, 11030251, 14540745,
        200570,   3966673,  15879949, 4623332,  16126527, 775168,   2091121,  6248393,  16171084, 3708937,
        14707900, 14077049, 9845705,  12978412, 6750562,  860293,   9306459,  9906787,  5787650,  10110385,
        11188934, 3126581,  6501643,  14235191, 6248747,  2183202,  16383214, 9092949,  15667520, 3356724,
        16286334, 8879327,  346010,   4578982,  8893691,  7146685,  4700098,  7331680,  9314656,  11449199,
        3146238,  2507806,  9515809,  11299422, 13873439, 1107365}},
      {"CAPSTEP_SEED=5, case 83364",
       {3851162,  1634604,  15399540, 15234531, 8929642,  14763488, 15795569, 10318566, 5616178,  13470189,
        5134612,  8434769,  2996564,  17419,    12551671, 8327423,  13264900, 13217205, 6905454,  8219409,
        3592636,  963736,   12022484, 324683,   16381136, 8964120,  1677383,  15482689, 10583262, 15044988,
        3728090,  16200396, 6167068,  12678412, 3014492,  6202103,  9573016,  11072801, 14079667, 456195,
        14724407, 611797,   2013101,  14725051, 13189099, 10739989, 483597,   15372732, 3264630,  3515979,
        383957,   5608772,  12499688, 2384963,  11417233, 14095702, 7710653,  6910998,  6717131,  1465106,
        5177225,  8228422,  949898,   1493442,  7711491,  16049599, 181030,   14265905, 851676,   9525492,
        5101815,  12005114, 8474924,  10440090, 2057203,  12491025, 6165524,  16439262, 4325085,  13507900,
        14647618, 4399658,  14575511, 10297368, 2430346,  529315,   5693400,  14854711, 10153861, 7208399,
        7772004,  102841,   3900052,  3702501,  13230741, 12345378}},
      {"CAPSTEP_SEED=8, case 33670",
       {16304618, 2946027,  1772312,  277574,   12924052, 15062979, 10720742, 5301244,  13714199, 11677956,
        459610,   1163459,  1071748,  13619914, 4709815,  6479440,  12041698, 3910868,  4384822,  12325547,
        11939355, 11894734, 13932122, 2880259,  7569551,  15359656, 5661891,  11225679, 9982479,  8954104,
        696584,   7055017,  8775737,  7788747,  14723841, 1645137,  909588,   6595616,  8105511,  8923084,
        685581,   6538135,  8179014,  11302610, 2311748,  13299183, 7187927,  1436820,  4196489,  4987904,
        1733829,  2297412,  7341142,  3329320,  13440691, 10368262, 6316936,  13312840, 9866335,  4972600,
        13900811, 1577456,  12975760, 9579720,  15616524, 9268033,  12927097, 16082640, 1504403,  15738978,
        11615839, 7061254,  2424243,  16676402, 11322462, 6547308,  12116238, 14347488, 3443352,  3491693,
        13958213, 1950338,  10830433, 14000963, 15496842, 11307722, 12730981, 654277,   3338558,  549721,
        10004393, 3118787,  2967334,  5383110,  15677628, 3149417}},
  };
  replay(cases, [](const RandomStack& c, const Solved& alone, const Solved& stacked) {
    REQUIRE(c.q_true[leg::knee] == c.lo[leg::knee]);  // the knee needed on its limit
    REQUIRE(alone.result.status == Status::ok);
    check_ok(stacked, ik::SolveOptions<double>{}.max_iterations);
  });
}

// The three census targets where the pose alone stalled at a local minimum of its error with
// metres and radians counted equally (each checked: zero gradient on the free joints, the limit
// joints pushing out, a positive definite Hessian, no lower point among 200,000 random feasible
// ones around it). The tolerances, 1e-6 m and 1e-5 rad, weigh them otherwise: resumed with the
// rotation rows weighted (1e-6 / 1e-5)^2 (SolveOptions::reweight_rotation), each ends ok.
TEST_CASE(
    "ik priority: a stall at a local minimum of the metre-radian error is resumed in the tolerances' units",
    "[ik][priority]") {
  const CensusCase cases[] = {
      {"CAPSTEP_SEED=3, case 86100",
       {1852113,  2013642,  846875,   15958752, 12507347, 6316950,  5611765,  9698981,  15559700, 741016,
        14801287, 3437782,  12226212, 14816304, 2349226,  15995595, 6253160,  410925,   11427504, 3323020,
        4859447,  12728716, 15607422, 6011342,  4355448,  16675496, 4800004,  9150500,  504873,   10486607,
        13737770, 2995488,  6120238,  1090037,  15687051, 5972623,  12149457, 1701339,  2173413,  4709043,
        3719485,  14501473, 9235924,  238396,   1554109,  12554841, 7365556,  6832921,  4582956,  8810465,
        14430320, 10883014, 8360927,  2354064,  5634762,  1630923,  14402043, 6986591,  12533238, 5713187,
        3444725,  1918068,  12088016, 14818585, 5104098,  13868003, 7918742,  6050279,  2983412,  3887217,
        10293281, 7574049,  3756376,  627803,   660739,   15530262, 15801521, 11860681, 11726752, 809126,
        3238686,  3408373,  12653678, 12295367, 9487849,  10542622, 11762496, 13013772, 4319577,  5826299,
        10836669, 13271247, 12133666, 11118585, 7171604,  9199178}},
      {"CAPSTEP_SEED=7, case 38969",
       {12019880, 4142357,  703016,   16063781, 12568820, 7224217,  15466021, 13632019, 16322317, 6061486,
        8374775,  6635363,  10828169, 16361563, 4109556,  7949323,  6744688,  1979004,  14679417, 5730930,
        14984491, 14742175, 4857730,  14581297, 13165882, 9732277,  13972646, 7502100,  2886812,  15001987,
        174865,   15790975, 9975622,  3052559,  9019122,  11440048, 12369499, 1622388,  15986616, 5036676,
        3451497,  4627514,  1848084,  542448,   14781071, 11663769, 8844228,  10819850, 3098911,  8231614,
        10185210, 8671941,  4376693,  3647899,  16056866, 13979642, 3644012,  11939675, 470260,   8808487,
        3838268,  15896742, 14866663, 4166863,  626413,   5339340,  5856737,  16523339, 13997231, 9814079,
        4922257,  1867886,  16631468, 7877911,  86699,    1591046,  8962191,  9285358,  14315270, 1451260,
        1315033,  4174609,  6297863,  6264247,  2087323,  12486474, 5864009,  2199363,  15944220, 7302097,
        8308896,  5426089,  14804362, 12727096, 6304037,  5283314}},
      {"CAPSTEP_SEED=8, case 44317",
       {10962633, 11205445, 1861677,  14246299, 13336113, 12715801, 12158541, 4724295,  6060456,  2317369,
        8607627,  11331633, 5710968,  8876172,  2218278,  8024387,  1489193,  543049,   2214415,  9432187,
        4932768,  2972,     11651520, 14824595, 11989055, 1738977,  8900802,  8636502,  3216664,  10143866,
        91394,    4608073,  12235153, 12451870, 6266475,  9927014,  1695060,  14760313, 769687,   1081466,
        513472,   9961716,  1700856,  696127,   2822617,  7846574,  9467412,  3787350,  14971340, 663338,
        5460018,  1900376,  9158364,  735908,   4674496,  13943872, 6042416,  8371572,  15383714, 12440800,
        8074065,  8897817,  14322893, 10910639, 16501972, 4454411,  3054812,  7122409,  8841247,  9556479,
        14686245, 9836087,  16448118, 12281044, 5783290,  7488478,  5071329,  1937984,  16270547, 10741998,
        16554199, 16726699, 3855615,  271063,   1390754,  1109252,  1439219,  4929009,  5392945,  6914456,
        10806920, 9513791,  509795,   2228176,  14976141, 11188517}},
  };
  ik::SolveOptions<double> without;
  without.reweight_rotation = false;
  replay(cases, [&](const RandomStack& c, const Solved& alone, const Solved& stacked) {
    const Solved before = solve(c.body, c.target, c.start, 0, Q::Zero(), without);
    INFO("without " << capstep::to_string(before.result.status));
    CHECK(before.result.status == Status::unreachable);
    CHECK(at_bounded_local_minimum(c, before.q));
    check_ok(alone, 2 * ik::SolveOptions<double>{}.max_iterations);
    check_ok(stacked, 2 * ik::SolveOptions<double>{}.max_iterations);
  });
}

// The census target where the pose alone ended `unreachable` away from any minimum: the target
// needs the knee on its upper limit 0.011 (sigma_min 4e-4) and the hip yaw and roll on theirs,
// and the warm start has the knee stretched on its lower limit 0. The pose converged with the
// knee stretched (2.8e-6 m short, a saddle: the leg length is stationary there), and the limit
// escape moved every joint resting on a limit, the hip yaw and roll 0.1 rad with the knee:
// from that far, the damped steps took the knee back onto 0 and the iteration stalled at the
// same saddle. The escape now moves only the joints whose move the others compensate to first
// order within the error (the knee, not the hip): from there the knee bends to its limit.
TEST_CASE("ik priority: the limit escape leaves the joints the target holds on their limits",
          "[ik][priority]") {
  const CensusCase cases[] = {
      {"CAPSTEP_SEED=18, case 91354",
       {1672740,  11458017, 9202053,  10240900, 7463263,  14767938, 1694,     1215388,  15062610, 12107812,
        13124943, 8929862,  2529990,  3663685,  3577955,  7104845,  342663,   12944332, 14539822, 2038104,
        521607,   9458717,  3922243,  9483575,  7894144,  139943,   2377473,  8950831,  13831232, 9178965,
        11129498, 7489150,  11127641, 12346213, 11910872, 7957987,  4619245,  10046604, 11363480, 986138,
        5297918,  7927832,  1075095,  15464364, 6786571,  2947276,  2546825,  5603035,  7016464,  1589336,
        13983143, 4865254,  7645960,  13826971, 6660497,  2202651,  13230850, 16632304, 4979877,  2883791,
        14101331, 3622621,  12029730, 5629263,  11776107, 2456166,  241285,   4033369,  478866,   3434942,
        3251547,  9631061,  16340928, 3667346,  7546063,  226856,   14214081, 6339346,  15666144, 3049345,
        3651027,  16323841, 8513477,  15024354, 9546980,  5937008,  11379561, 9561710,  7858061,  14272380,
        3651675,  406767,   9704088,  4854721,  14680865, 12581178}},
  };
  replay(cases, [](const RandomStack& c, const Solved& alone, const Solved& stacked) {
    REQUIRE(c.q_true[leg::knee] == c.hi[leg::knee]);  // the knee needed on its upper limit
    REQUIRE(c.start[leg::knee] == c.lo[leg::knee]);   // starting stretched on its lower one
    check_ok(alone, ik::SolveOptions<double>{}.max_iterations);
    check_ok(stacked, ik::SolveOptions<double>{}.max_iterations);
  });
}

// The property's stacks from a seeded std::mt19937_64 instead of RapidCheck (the same mapping
// from uniforms), counting the statuses over many cases; hidden (minutes at 1e5 cases):
//   CAPSTEP_SEED=1 CAPSTEP_CASES=100000 build/dev/tests/test_ik_priority "[census]"
TEST_CASE("ik priority: census of the random stacks (hidden)", "[.][census]") {
  const char* env = std::getenv("CAPSTEP_CASES");
  const long cases = env != nullptr ? std::strtol(env, nullptr, 10) : 100000;
  std::mt19937_64 rng = capstep_test::seeded_rng(12);
  // The property's 2^24 + 1 levels in [0, 1] (capstep_test::gen_real).
  std::uniform_int_distribution<std::int32_t> level(0, 1 << 24);
  long alone_not_ok = 0, stacked_not_ok = 0, iterations_alone = 0, iterations_stacked = 0;
  long alone_failed = 0, stacked_failed = 0;  // not as the property requires
  std::vector<double> u(random_stack_uniforms);
  std::vector<std::int32_t> levels(random_stack_uniforms);
  for (long n = 0; n < cases; ++n) {
    for (std::size_t i = 0; i < u.size(); ++i) {
      levels[i] = level(rng);
      u[i] = static_cast<double>(levels[i]) / double(1 << 24);
    }
    const RandomStack c = random_stack(u);
    const Solved alone = solve(c.body, c.target, c.start, 0);
    const Solved stacked = solve(c.body, c.target, c.start, c.weight, c.reference);
    iterations_alone += alone.result.iterations;
    iterations_stacked += stacked.result.iterations;
    if (alone.result.status == Status::ok && stacked.result.status == Status::ok) continue;
    alone_not_ok += alone.result.status != Status::ok;
    stacked_not_ok += stacked.result.status != Status::ok;
    const bool minimum = alone_as_required(c, alone);
    alone_failed += !minimum;
    stacked_failed += alone.result.status == Status::ok && stacked.result.status != Status::ok;
    std::printf("case %ld: alone %s in %d%s, stacked %s in %d, knee %.3f, sigma_min %.3g\n", n,
                capstep::to_string(alone.result.status), alone.result.iterations,
                alone.result.status == Status::ok ? ""
                : minimum                         ? " (a bounded local minimum)"
                                                  : " (not a minimum)",
                capstep::to_string(stacked.result.status), stacked.result.iterations, c.q_true[leg::knee],
                sole_jacobian(c.body, c.q_true.head<6>()).sigma_min);
    // The case's levels (uniform = level / 2^24), exactly: a regression test replays them.
    std::printf("  levels (CAPSTEP_SEED=%llu, case %ld):",
                static_cast<unsigned long long>(capstep_test::test_seed()), n);
    for (const std::int32_t l : levels) std::printf(" %d", l);
    std::printf("\n");
  }
  std::printf(
      "%ld cases: pose alone not ok %ld, stack not ok %ld; not as required: %ld alone, %ld stacked; mean "
      "iterations %.2f alone, %.2f stacked (%ld, %ld in all)\n",
      cases, alone_not_ok, stacked_not_ok, alone_failed, stacked_failed,
      double(iterations_alone) / double(cases), double(iterations_stacked) / double(cases), iterations_alone,
      iterations_stacked);
  CHECK(alone_failed == 0);
  CHECK(stacked_failed == 0);
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
// Properties (RapidCheck): skipped in a build without it (tests/support/CMakeLists.txt).

TEST_CASE(
    "ik priority: a lower priority never raises the top task's error (random stacks, limits, warm starts)",
    "[ik][priority]") {
  rc::prop("pose (priority 0) + posture (priority 1) + joint limits on a reachable target", [] {
    // Every random choice is one of these uniforms in [0, 1] (printed on failure).
    const std::vector<double> u =
        *rc::gen::container<std::vector<double>>(random_stack_uniforms, capstep_test::gen_real<double>(0, 1));
    const RandomStack c = random_stack(u);
    const Body& body = c.body;
    const Q &q_true = c.q_true, &lo = c.lo, &hi = c.hi, &reference = c.reference, &start = c.start;
    const double weight = c.weight;
    const kin::Transform<double>& target = c.target;
    const Solved alone = solve(body, target, start, 0);
    const Solved stacked = solve(body, target, start, weight, reference);
    RC_LOG() << std::setprecision(17) << "q_true " << q_true.transpose() << "\nlower " << lo.transpose()
             << "\nupper " << hi.transpose() << "\nreference " << reference.transpose() << " weight "
             << weight << "\nstart " << start.transpose() << "\nalone "
             << capstep::to_string(alone.result.status) << " it " << alone.result.iterations << " error "
             << alone.position_error << " m " << alone.orientation_error << " rad\nstacked "
             << capstep::to_string(stacked.result.status) << " it " << stacked.result.iterations << " error "
             << stacked.position_error << " m " << stacked.orientation_error << " rad, q "
             << stacked.q.transpose() << "\n";
    const ik::SolveOptions<double> o;
    // The pose alone converges, near-singular targets included (geodesic acceleration), unless
    // its warm start leads it to a local minimum of the bounded problem away from the target
    // (about 4 in 1e6 of these, each with a joint on a limit the target needs exactly and a
    // near-singular leg). Where it converges, so does the stack; elsewhere it must do no worse.
    RC_ASSERT(alone_as_required(c, alone));
    if (alone.result.status == Status::ok) RC_ASSERT(stacked.result.status == Status::ok);
    RC_TAG(alone.result.status == Status::ok ? "pose alone ok" : "pose alone at a bounded local minimum");
    // No worse: within the tolerances where the pose alone is, and otherwise at a squared pose
    // error (what the iteration minimises, unit weights) no larger, up to the relative progress
    // below which both iterations stop (SolveOptions::progress_tolerance).
    if (alone.result.status == Status::ok) {
      RC_ASSERT(stacked.position_error <= o.position_tolerance);
      RC_ASSERT(stacked.orientation_error <= o.orientation_tolerance);
    } else {
      const auto squared = [](const Solved& x) {
        return x.position_error * x.position_error + x.orientation_error * x.orientation_error;
      };
      RC_ASSERT(squared(stacked) <= squared(alone) * (1 + 2 * o.progress_tolerance));
    }
    RC_ASSERT((stacked.q.array() >= lo.array()).all());
    RC_ASSERT((stacked.q.array() <= hi.array()).all());
  });
}

#endif  // CAPSTEP_HAVE_RAPIDCHECK
