// The motion generator (include/capstep/gait/motion.hpp): boundary values, the CoM placement,
// continuity in the phase and across support exchange, the lift curves, bad input.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

#include "alloc_counter.hpp"
#include "generators.hpp"

#include "capstep/gait/motion.hpp"

using namespace capstep;
using namespace capstep::gait;

namespace {

template <typename S>
S tol() {
  return std::is_same<S, float>::value ? S(2e-5) : S(1e-12);
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
template <typename S>
MotionParams<S> random_params() {
  MotionParams<S> p;
  p.com_height = *capstep_test::gen_real<S>(0.15, 0.3);
  p.com_in_torso =
      Eigen::Matrix<S, 3, 1>(*capstep_test::gen_real<S>(-0.02, 0.02), *capstep_test::gen_real<S>(-0.01, 0.01),
                             *capstep_test::gen_real<S>(0.0, 0.08));
  p.step_height = *capstep_test::gen_real<S>(0.0, 0.05);
  p.push_depth = *capstep_test::gen_real<S>(0.0, 0.3);
  p.torso_pitch = *capstep_test::gen_real<S>(-0.2, 0.2);
  p.lift = *rc::gen::element(LiftCurve::sine, LiftCurve::push_into_ground);
  p.swing = *rc::gen::element(SwingCurve::smoothstep, SwingCurve::quintic, SwingCurve::sagittal);
  p.swing_begin = *capstep_test::gen_real<S>(0.0, 0.2);
  p.swing_end = *capstep_test::gen_real<S>(0.7, 1.0);
  return p;
}

template <typename S>
GroundPose<S> random_foot() {
  GroundPose<S> g;
  g.position =
      Eigen::Matrix<S, 2, 1>(*capstep_test::gen_real<S>(-0.1, 0.1), *capstep_test::gen_real<S>(-0.15, 0.15));
  g.yaw = *capstep_test::gen_real<S>(-0.5, 0.5);
  return g;
}

template <typename S>
MotionInput<S> random_input() {
  MotionInput<S> in;
  in.phase = *capstep_test::gen_real<S>(0, 1);
  in.swing_start = random_foot<S>();
  in.swing_target = random_foot<S>();
  in.com = Eigen::Matrix<S, 2, 1>(*capstep_test::gen_real<S>(-0.05, 0.05),
                                  *capstep_test::gen_real<S>(-0.08, 0.08));
  return in;
}
#endif  // CAPSTEP_HAVE_RAPIDCHECK

}  // namespace

TEST_CASE("motion: tilt feedback out of [0 1] or a NaN tilt error is refused", "[gait]") {
  MotionParamsd p;
  MotionInputd in;
  in.phase = 0.5;
  in.swing_target.position = Eigen::Vector2d(0.02, 0.074);
  in.swing_start.position = Eigen::Vector2d(-0.02, 0.074);
  p.tilt_feedback = Eigen::Vector2d(0.5, 1.5);
  CHECK(generate_motion(p, in).status == Status::invalid_parameter);
  p.tilt_feedback = Eigen::Vector2d(-0.1, 0.5);
  CHECK(generate_motion(p, in).status == Status::invalid_parameter);
  p.tilt_feedback = Eigen::Vector2d(0.5, 0.5);
  in.torso_tilt_error.x() = std::numeric_limits<double>::quiet_NaN();
  const MotionOutput<double> out = generate_motion(p, in);
  CHECK(out.status == Status::invalid_input);
  CHECK(out.torso_from_swing.translation.allFinite());
  CHECK(out.torso_from_support.translation.allFinite());
}

TEST_CASE("motion: push_into_ground dips below the ground before landing, sine does not", "[gait]") {
  MotionParamsd p;
  p.step_height = 0.03;
  p.push_depth = 0.2;
  MotionInputd in;
  in.swing_target.position = {0.05, 0.07};
  double lowest = 1, highest = -1, lowest_sine = 1;
  for (int k = 0; k <= 1000; ++k) {
    in.phase = k / 1000.0;
    p.lift = LiftCurve::push_into_ground;
    const double z = generate_motion(p, in).support_from_swing.translation.z();
    lowest = std::min(lowest, z);
    highest = std::max(highest, z);
    p.lift = LiftCurve::sine;
    lowest_sine = std::min(lowest_sine, generate_motion(p, in).support_from_swing.translation.z());
  }
  CHECK(highest == Approx(0.03).epsilon(1e-3));
  CHECK(lowest == Approx(-0.2 * 0.03).epsilon(1e-2));  // the trough is the push depth
  CHECK(lowest_sine >= 0.0);
}

TEMPLATE_TEST_CASE("motion: NaN input or bad parameters give a safe finite pose and a status", "[gait]",
                   float, double) {
  using S = TestType;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  MotionParams<S> p;
  MotionInput<S> in;
  in.com.x() = nan;
  const MotionOutput<S> a = generate_motion(p, in);
  CHECK(a.status == Status::invalid_input);
  CHECK(a.torso_from_support.all_finite());
  CHECK(a.torso_from_swing.all_finite());
  CHECK(a.support_from_torso.translation.z() == Approx(p.com_height));
  in = MotionInput<S>{};
  p.swing_begin = S(0.9);
  p.swing_end = S(0.1);
  const MotionOutput<S> b = generate_motion(p, in);
  CHECK(b.status == Status::invalid_parameter);
  CHECK(b.torso_from_swing.all_finite());
}

TEST_CASE("motion: allocates nothing", "[gait]") {
  MotionParamsd p;
  MotionInputd in;
  in.swing_target.position = {0.05, 0.074};
  double sink = 0;
  const std::size_t n = capstep_test::count_allocations([&] {
    for (int k = 0; k <= 100; ++k) {
      in.phase = k / 100.0;
      sink += generate_motion(p, in).torso_from_swing.translation.z();
    }
  });
  CHECK(n == 0);
  CHECK(std::isfinite(sink));
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
// Properties (RapidCheck): skipped in a build without it (tests/support/CMakeLists.txt).

TEMPLATE_TEST_CASE("motion: the whole-body CoM lands on the requested CoM, the support sole is flat",
                   "[gait]", float, double) {
  using S = TestType;
  rc::prop("random targets", [] {
    const MotionParams<S> p = random_params<S>();
    const MotionInput<S> in = random_input<S>();
    const MotionOutput<S> out = generate_motion(p, in);
    RC_ASSERT(out.status == Status::ok);
    const Eigen::Matrix<S, 3, 1> com = out.support_from_torso.apply(p.com_in_torso);
    RC_ASSERT(std::abs(com.x() - in.com.x()) < tol<S>());
    RC_ASSERT(std::abs(com.y() - in.com.y()) < tol<S>());
    RC_ASSERT(std::abs(com.z() - p.com_height) < tol<S>());
    // torso_from_support is the inverse: composing gives identity.
    const kinematics::Transform<S> id = out.support_from_torso * out.torso_from_support;
    RC_ASSERT((id.rotation - Eigen::Matrix<S, 3, 3>::Identity()).norm() < tol<S>());
    RC_ASSERT(id.translation.norm() < tol<S>());
    // The torso is pitched by torso_pitch and turned halfway to the swing foot.
    const Eigen::Matrix<S, 3, 3>& R = out.support_from_torso.rotation;
    RC_ASSERT(std::abs(std::asin(-R(2, 0)) - p.torso_pitch) < S(10) * tol<S>());
    const S swing_yaw =
        std::atan2(out.support_from_swing.rotation(1, 0), out.support_from_swing.rotation(0, 0));
    RC_ASSERT(std::abs(out.torso_yaw - S(0.5) * swing_yaw) < S(10) * tol<S>());
    // The swing sole stays level (its z axis vertical).
    RC_ASSERT(std::abs(out.support_from_swing.rotation(2, 2) - S(1)) < tol<S>());
    // Both sole poses in the torso frame agree with the support-frame ones.
    const kinematics::Transform<S> swing = out.support_from_torso * out.torso_from_swing;
    RC_ASSERT((swing.translation - out.support_from_swing.translation).norm() < S(10) * tol<S>());
  });
}

TEMPLATE_TEST_CASE("motion: the swing foot leaves its start and lands on its target", "[gait]", float,
                   double) {
  using S = TestType;
  rc::prop("phase 0 and 1, and the lift stays within [-push depth, step height]", [] {
    const MotionParams<S> p = random_params<S>();
    MotionInput<S> in = random_input<S>();
    in.phase = S(0);
    const MotionOutput<S> a = generate_motion(p, in);
    in.phase = S(1);
    const MotionOutput<S> b = generate_motion(p, in);
    const auto& ta = a.support_from_swing.translation;
    const auto& tb = b.support_from_swing.translation;
    RC_ASSERT((ta.template head<2>() - in.swing_start.position).norm() < tol<S>());
    RC_ASSERT((tb.template head<2>() - in.swing_target.position).norm() < tol<S>());
    RC_ASSERT(std::abs(ta.z()) < tol<S>());
    RC_ASSERT(std::abs(tb.z()) < tol<S>());
    in.phase = *capstep_test::gen_real<S>(0, 1);
    const S z = generate_motion(p, in).support_from_swing.translation.z();
    RC_ASSERT(z <= p.step_height * (1 + tol<S>()) + tol<S>());
    const S floor = p.lift == LiftCurve::sine ? S(0) : -p.push_depth * p.step_height;
    RC_ASSERT(z >= floor - tol<S>());
    // Before the horizontal window opens the foot has not moved sideways.
    in.phase = p.swing_begin * S(0.5);
    const auto early = generate_motion(p, in).support_from_swing.translation;
    RC_ASSERT((early.template head<2>() - in.swing_start.position).norm() < tol<S>());
  });
}

TEMPLATE_TEST_CASE("motion: tilt feedback lands the swing sole on its plan under a tilted torso", "[gait]",
                   float, double) {
  using S = TestType;
  using V3 = Eigen::Matrix<S, 3, 1>;
  rc::prop("the real torso (planned tilt plus the error) carries the swing sole to support_from_swing", [] {
    MotionParams<S> p = random_params<S>();
    MotionInput<S> in = random_input<S>();
    const S roll_error = *capstep_test::gen_real<S>(-0.15, 0.15);
    const S pitch_error = *capstep_test::gen_real<S>(-0.15, 0.15);
    in.torso_tilt_error = Eigen::Matrix<S, 2, 1>(roll_error, pitch_error);
    // The torso as it really stands, built with Eigen's angle-axis (not the library's rotations):
    // the planned heading and position, tilted by the error (Z-Y-X angles, as documented).
    const auto real_support_from_torso = [&](const MotionOutput<S>& out) {
      kinematics::Transform<S> t;
      t.rotation = (Eigen::AngleAxis<S>(out.torso_yaw, V3::UnitZ()) *
                    Eigen::AngleAxis<S>(p.torso_pitch + pitch_error, V3::UnitY()) *
                    Eigen::AngleAxis<S>(roll_error, V3::UnitX()))
                       .toRotationMatrix();
      t.translation = out.support_from_torso.translation;
      return t;
    };
    p.tilt_feedback = Eigen::Matrix<S, 2, 1>(S(1), S(1));
    const MotionOutput<S> fed = generate_motion(p, in);
    RC_ASSERT(fed.status == Status::ok);
    const kinematics::Transform<S> landed = real_support_from_torso(fed) * fed.torso_from_swing;
    const S miss = (landed.translation - fed.support_from_swing.translation).norm();
    const S turn = (landed.rotation - fed.support_from_swing.rotation).norm();
    RC_LOG() << "roll_error " << roll_error << " pitch_error " << pitch_error << " miss " << miss << "\n";
    RC_ASSERT(miss < S(20) * tol<S>());
    RC_ASSERT(turn < S(20) * tol<S>());
    // The support leg still aims at the planned torso, and the plan itself is unchanged.
    p.tilt_feedback.setZero();
    const MotionOutput<S> open = generate_motion(p, in);
    RC_ASSERT((open.torso_from_support.translation - fed.torso_from_support.translation).norm() < tol<S>());
    RC_ASSERT((open.support_from_swing.translation - fed.support_from_swing.translation).norm() < tol<S>());
    // Without feedback the tilted torso moves the swing sole by the tilt times its distance from
    // the torso, at least the 2 cm the torso stands above a lifted sole here (com_height >= 0.15,
    // com_in_torso z <= 0.08, step_height <= 0.05): what the feedback makes up.
    const kinematics::Transform<S> open_landed = real_support_from_torso(open) * open.torso_from_swing;
    const S open_miss = (open_landed.translation - open.support_from_swing.translation).norm();
    const S tilt = std::max(std::abs(roll_error), std::abs(pitch_error));
    if (tilt > S(0.01)) RC_ASSERT(open_miss > S(0.5) * tilt * S(0.02));
  });
}

TEMPLATE_TEST_CASE("motion: continuous in the phase", "[gait]", float, double) {
  using S = TestType;
  rc::prop("small phase steps move the feet and torso by a bounded amount", [] {
    const MotionParams<S> p = random_params<S>();
    MotionInput<S> in = random_input<S>();
    const S h = S(1e-3);
    in.phase = *capstep_test::gen_real<S>(0, 1 - 1e-3);
    const MotionOutput<S> a = generate_motion(p, in);
    in.phase += h;
    const MotionOutput<S> b = generate_motion(p, in);
    // |d swing / d phase| <= (curve slope <= 2.5 / window) * stride + lift slope * height.
    const S stride = (in.swing_target.position - in.swing_start.position).norm();
    const S window = p.swing_end - p.swing_begin;
    const S bound = h * (S(2.5) / window * stride + S(8) * p.step_height) + S(10) * tol<S>();
    RC_ASSERT((b.support_from_swing.translation - a.support_from_swing.translation).norm() <= bound);
    RC_ASSERT((b.torso_from_swing.translation - a.torso_from_swing.translation).norm() <=
              bound + h * S(2.5) / window * std::abs(in.swing_target.yaw - in.swing_start.yaw) * S(0.5));
  });
}

TEMPLATE_TEST_CASE("motion: continuous across support exchange", "[gait]", float, double) {
  using S = TestType;
  rc::prop("end of one step = start of the next, seen in the world", [] {
    const MotionParams<S> p = random_params<S>();
    // Step k in support frame A: the swing foot lands on `target`; step k+1 is in frame B = target.
    MotionInput<S> k = random_input<S>();
    k.phase = S(1);
    const MotionOutput<S> end = generate_motion(p, k);
    const kinematics::Transform<S> A_from_B{
        kinematics::rotation_z(k.swing_target.yaw),
        Eigen::Matrix<S, 3, 1>(k.swing_target.position.x(), k.swing_target.position.y(), S(0))};
    const kinematics::Transform<S> B_from_A = A_from_B.inverse();
    MotionInput<S> next;
    next.phase = S(0);
    next.swing_start.position = B_from_A.translation.template head<2>();  // the old support foot
    next.swing_start.yaw = -k.swing_target.yaw;
    next.swing_target = random_foot<S>();
    next.com = (B_from_A.apply(Eigen::Matrix<S, 3, 1>(k.com.x(), k.com.y(), S(0)))).template head<2>();
    const MotionOutput<S> start = generate_motion(p, next);
    const kinematics::Transform<S> torso_before = end.support_from_torso;
    const kinematics::Transform<S> torso_after = A_from_B * start.support_from_torso;
    RC_ASSERT((torso_before.translation - torso_after.translation).norm() < S(10) * tol<S>());
    RC_ASSERT((torso_before.rotation - torso_after.rotation).norm() < S(10) * tol<S>());
    const kinematics::Transform<S> old_support_after = A_from_B * start.support_from_swing;
    RC_ASSERT(old_support_after.translation.norm() < S(10) * tol<S>());
  });
}

#endif  // CAPSTEP_HAVE_RAPIDCHECK
