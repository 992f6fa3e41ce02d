// Capture-step parameters (3.8-3.15) and reference (3.16-3.21), against an RK4 oracle.
#include <cmath>
#include <limits>
#include <type_traits>

#include <catch2/catch.hpp>

#include <capstep/capture_step/params.hpp>
#include <capstep/capture_step/reference.hpp>
#include <capstep/sim/pendulum_plant.hpp>

#include "alloc_counter.hpp"
#include "generators.hpp"

using namespace capstep;
using namespace capstep::capture_step;

namespace {

template <typename Scalar>
using Vec2 = Eigen::Matrix<Scalar, 2, 1>;

/// RK4 oracle (1D, ZMP at 0) from (x0, v0) over t with step 1e-4 s, in double.
lipm::PlanarStated rk4(double C, const lipm::PlanarStated& s, double t) {
  return sim::rk4_integrate(C, s, Vec2<double>::Zero().eval(), t, 1e-4);
}

template <typename Scalar>
Scalar tol();
template <>
float tol<float>() {
  return 2e-5f;
}
template <>
double tol<double>() {
  return 1e-9;
}

}  // namespace

TEMPLATE_TEST_CASE("params: defaults derive alpha / delta / tau / omega / sigma that the ODE confirms",
                   "[capture_step][params]", float, double) {
  using S = TestType;
  const Params<S> p = make_params<S>();
  REQUIRE(p.status == Status::ok);
  CHECK(p.alpha == S(0.02));
  CHECK(p.delta == S(0.037));
  // 3.8: from the apex (alpha, 0) the ODE reaches delta after tau.
  const double C = double(p.C);
  const auto at_tau = rk4(C, {Vec2<double>(0.0, double(p.alpha)), Vec2<double>::Zero()}, double(p.tau));
  CHECK(at_tau.position.y() == Approx(double(p.delta)).epsilon(50 * double(tol<S>())));
  // 3.12: and omega after tau_omega.
  const auto at_omega =
      rk4(C, {Vec2<double>(0.0, double(p.alpha)), Vec2<double>::Zero()}, double(p.tau_omega));
  CHECK(at_omega.position.y() == Approx(double(p.omega)).epsilon(50 * double(tol<S>())));
  // omega solves the corrected speed relation V = (omega - delta) / (tau + tau_omega).
  CHECK(double(p.limits.max_velocity_y) ==
        Approx((double(p.omega) - double(p.delta)) / (double(p.tau) + double(p.tau_omega)))
            .epsilon(100 * double(tol<S>())));
  // 3.14/3.15: a symmetric step from the sagittal apex with speed sigma covers tau V_x^max in tau.
  const auto sag = rk4(C, {Vec2<double>::Zero(), Vec2<double>(double(p.sigma), 0.0)}, double(p.tau));
  CHECK(sag.position.x() ==
        Approx(double(p.tau) * double(p.limits.max_velocity_x)).epsilon(50 * double(tol<S>())));
}

TEMPLATE_TEST_CASE(
    "params: the thesis speed relation (3.10 with t = 2 tau) doubles the omega offset "
    "rate",
    "[capture_step][params]", float, double) {
  using S = TestType;
  Limits<S> L;
  L.speed_relation = SpeedRelation::thesis;
  const Params<S> p = make_params(L);
  REQUIRE(p.status == Status::ok);
  // omega = delta + (t1 + t2) V with t_i = 2 tau_i (3.10, 3.13), solved by the bounded iteration.
  CHECK(double(p.omega) ==
        Approx(double(p.delta) + 2.0 * (double(p.tau) + double(p.tau_omega)) * double(L.max_velocity_y))
            .epsilon(100 * double(tol<S>())));
  CHECK(p.omega > make_params<S>().omega);
}

TEMPLATE_TEST_CASE("params: invalid limits give invalid_parameter and finite defaults",
                   "[capture_step][params]", float, double) {
  using S = TestType;
  const S bad[] = {S(0), S(-1), std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity()};
  for (int field = 0; field < 11; ++field) {
    for (S value : bad) {
      Limits<S> L;
      S* fields[] = {&L.com_height,  &L.max_velocity_x, &L.max_velocity_y, &L.lateral_offset,
                     &L.apex_offset, &L.zmp_x_max,      &L.zmp_y_max,      &L.step_x_max,
                     &L.step_y_min,  &L.step_y_max,     &L.gravity};
      *fields[field] = value;
      const Params<S> p = make_params(L);
      CAPTURE(field, value);
      CHECK(p.status == Status::invalid_parameter);
      CHECK(std::isfinite(p.C));
      CHECK(std::isfinite(p.tau));
      CHECK(std::isfinite(p.omega));
      CHECK(std::isfinite(p.sigma));
    }
  }
  Limits<S> L;
  L.apex_offset = L.lateral_offset;  // the apex must lie inside the exchange location
  CHECK(make_params(L).status == Status::invalid_parameter);
}

TEMPLATE_TEST_CASE("params: the omega fixed point reports non-convergence when bounded too tightly",
                   "[capture_step][params]", float, double) {
  using S = TestType;
  Limits<S> L;
  L.max_iterations = 2;
  const Params<S> p = make_params(L);
  CHECK(p.status == Status::not_converged);
  CHECK(std::isfinite(p.omega));
  CHECK(p.omega > p.delta);
  // With the bound relaxed, the same limits converge.
  L.max_iterations = 64;
  CHECK(make_params(L).status == Status::ok);
}

TEMPLATE_TEST_CASE("reference: commands beyond the limits are clamped and flagged and NaN is rejected",
                   "[capture_step][reference]", float, double) {
  using S = TestType;
  const Params<S> p = make_params<S>();
  const Reference<S> in = reference(p, Command<S>{S(0.1), S(0.02)}, Side::right);
  CHECK_FALSE(in.command_clamped);
  const Reference<S> fast = reference(p, Command<S>{S(1.0), S(0)}, Side::right);
  CHECK(fast.command_clamped);
  CHECK(fast.command.vx <= p.limits.max_velocity_x);
  CHECK(std::fabs(fast.footstep.x()) <= p.limits.step_x_max * S(1.0001));
  const Reference<S> side = reference(p, Command<S>{S(0), S(-0.2)}, Side::left);
  CHECK(side.command_clamped);
  CHECK(side.command.vy == -p.limits.max_velocity_y);
  CHECK(std::fabs(side.exchange.position.y()) == Approx(p.omega).epsilon(1e-5));
  // Full diagonal: the longer step would exceed step_x_max at V_x^max, so V_x is reduced.
  const Reference<S> diag = reference(p, Command<S>{S(0.3), S(0.05)}, Side::right);
  CHECK(diag.command_clamped);
  CHECK(diag.command.vx < S(0.3));
  CHECK(std::fabs(diag.footstep.x()) <= p.limits.step_x_max * S(1.0001));
  const Reference<S> nan = reference(p, Command<S>{std::numeric_limits<S>::quiet_NaN(), S(0)}, Side::right);
  CHECK(nan.status == Status::invalid_input);
  CHECK(nan.exchange.position.allFinite());
  CHECK(nan.exchange.velocity.allFinite());
  CHECK(nan.command.vx == S(0));
  // One command type with the walker (velocity_command.hpp): the turn rate passes on, and a
  // non-finite one is bad input too.
  const Reference<S> turning = reference(p, Command<S>{S(0.1), S(0), S(0.4)}, Side::right);
  CHECK(turning.status == Status::ok);
  CHECK(turning.command.vyaw == S(0.4));
  const Reference<S> bad_turn =
      reference(p, Command<S>{S(0.1), S(0), std::numeric_limits<S>::infinity()}, Side::right);
  CHECK(bad_turn.status == Status::invalid_input);
  CHECK(bad_turn.command.vx == S(0));
  CHECK(bad_turn.command.vyaw == S(0));
}

TEMPLATE_TEST_CASE("reference: allocation-free", "[capture_step][reference][alloc]", float, double) {
  using S = TestType;
  const Params<S> p = make_params<S>();
  Reference<S> r{};
  const auto n = capstep_test::count_allocations([&] {
    r = reference(p, Command<S>{S(0.1), S(0.03)}, Side::right);
  });
  CHECK(n == 0);
  CHECK(r.status == Status::ok);
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
// Properties (RapidCheck): skipped in a build without it (tests/support/CMakeLists.txt).

TEMPLATE_TEST_CASE("reference: s / s' are the ODE state tau_out after the apex (3.16-3.21)",
                   "[capture_step][reference]", float, double) {
  using S = TestType;
  const Params<S> p = make_params<S>();
  rc::prop("RK4 from the apex reaches the reference exchange state", [&] {
    const double vx = *rc::gen::inRange(-1000, 1001) / 1000.0 * double(p.limits.max_velocity_x);
    const double vy = *rc::gen::inRange(-1000, 1001) / 1000.0 * double(p.limits.max_velocity_y);
    const S lambda = *rc::gen::element(S(-1), S(1));
    const Reference<S> r = reference(p, Command<S>{S(vx), S(vy)}, support_from_swing_sign(lambda));
    RC_ASSERT(r.status == Status::ok);
    const double C = double(p.C);
    const auto s =
        rk4(C, {Vec2<double>(0.0, double(lambda * p.alpha)), Vec2<double>(double(r.apex_velocity_x), 0.0)},
            double(r.half_step_time));
    const double t = double(tol<S>()) * 100;
    RC_ASSERT(std::fabs(s.position.x() - double(r.exchange.position.x())) < t);
    RC_ASSERT(std::fabs(s.position.y() - double(r.exchange.position.y())) < t);
    RC_ASSERT(std::fabs(s.velocity.x() - double(r.exchange.velocity.x())) < 10 * t);
    RC_ASSERT(std::fabs(s.velocity.y() - double(r.exchange.velocity.y())) < 10 * t);
    // 3.17: s_y' = lambda C sqrt(s_y^2 - alpha^2), outward.
    const double sy = double(r.exchange.position.y());
    RC_ASSERT(std::fabs(double(r.exchange.velocity.y()) -
                        double(lambda) * C * std::sqrt(sy * sy - double(p.alpha * p.alpha))) < 10 * t);
    // 3.16: the exchange location is delta unless this step goes toward sgn(V_y).
    const bool toward = vy != 0.0 && (vy > 0) == (lambda > 0);
    if (!toward) RC_ASSERT(std::fabs(std::fabs(sy) - double(p.delta)) < t);
    if (toward) RC_ASSERT(std::fabs(sy) > double(p.delta));
    RC_ASSERT(std::fabs(sy) <= double(p.omega) + t);
  });
}

TEMPLATE_TEST_CASE("reference: the two-step limit cycle moves at the commanded velocity",
                   "[capture_step][reference]", float, double) {
  using S = TestType;
  const Params<S> p = make_params<S>();
  rc::prop("cycle displacement / cycle time == command", [&] {
    const double vx = *rc::gen::inRange(-1000, 1001) / 1000.0 * double(p.limits.max_velocity_x);
    const double vy = *rc::gen::inRange(-1000, 1001) / 1000.0 * double(p.limits.max_velocity_y);
    const Reference<S> a = reference(p, Command<S>{S(vx), S(vy)}, Side::right);
    const Reference<S> b = reference(p, Command<S>{S(vx), S(vy)}, Side::left);
    // Each step lasts tau_in + tau_out, tau_in being the other step's tau_out; steps are S = 2 s.
    const double cycle = 2.0 * (double(a.half_step_time) + double(b.half_step_time));
    const Vec2<double> moved = (a.footstep + b.footstep).template cast<double>();
    const double t = 1e-4 * (std::is_same<S, float>::value ? 10 : 1);
    RC_ASSERT(std::fabs(moved.x() / cycle - double(a.command.vx)) < t);
    RC_ASSERT(std::fabs(moved.y() / cycle - double(a.command.vy)) < t);
    if (!a.command_clamped) {
      RC_ASSERT(std::fabs(double(a.command.vx) - vx) < 1e-6);
      RC_ASSERT(std::fabs(double(a.command.vy) - vy) < 1e-6);
    }
  });
}

TEMPLATE_TEST_CASE("reference: left/right mirror symmetry", "[capture_step][reference]", float, double) {
  using S = TestType;
  const Params<S> p = make_params<S>();
  rc::prop("reference(vx, -vy, other side) mirrors reference(vx, vy, side)", [&] {
    const S vx = S(*rc::gen::inRange(-300, 301) / 1000.0);
    const S vy = S(*rc::gen::inRange(-50, 51) / 1000.0);
    const S lambda = *rc::gen::element(S(-1), S(1));
    const Reference<S> a = reference(p, Command<S>{vx, vy}, support_from_swing_sign(lambda));
    const Reference<S> b = reference(p, Command<S>{vx, -vy}, support_from_swing_sign(-lambda));
    RC_ASSERT(a.exchange.position.x() == b.exchange.position.x());
    RC_ASSERT(a.exchange.position.y() == -b.exchange.position.y());
    RC_ASSERT(a.exchange.velocity.x() == b.exchange.velocity.x());
    RC_ASSERT(a.exchange.velocity.y() == -b.exchange.velocity.y());
    RC_ASSERT(a.half_step_time == b.half_step_time);
  });
}

#endif  // CAPSTEP_HAVE_RAPIDCHECK
