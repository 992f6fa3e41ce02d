// Capturability (capture_step/capturability.hpp), the rule behind "fell": its bounds checked
// against the best strategy integrated with RK4 (sim::rk4_step, independent of lipm's closed
// forms), the mid-step bounds, bad input; and in closed loop, that pushes beyond the bound are
// reported as falls while the controller recovers pushes just inside it at the hardest phase.
#include <cmath>
#include <limits>

#include <catch2/catch.hpp>

#include <capstep/capture_step/capturability.hpp>
#include <capstep/sim/lipm_walk.hpp>
#include <capstep/sim/pendulum_plant.hpp>

using namespace capstep;
using namespace capstep::capture_step;

namespace {

using Vec2d = Eigen::Matrix<double, 2, 1>;

/// RK4 (1 kHz, last step exact) of the planar pendulum under a fixed ZMP for t [s].
lipm::PlanarStated integrate(double C, lipm::PlanarStated s, const Vec2d& zmp, double t) {
  const int n = static_cast<int>(std::ceil(t / 1e-3));
  for (int i = 0; i < n; ++i) s = sim::rk4_step(C, s, zmp, t / n);
  return s;
}

/// A lateral state (at rest-free velocity v) whose capture point toward lambda is e [m].
lipm::PlanarStated with_capture_point(double C, double lambda, double e) {
  const double y = lambda * 0.01;  // any position: the capture point is what counts
  return {Vec2d(0, y), Vec2d(0, (lambda * e - y) * C)};
}

/// The best lateral strategy from a state falling toward the swing side lambda: ZMP at the limit
/// toward the fall, step after t1 (wide, l_max), then after t_min the inner step (l_min); returns
/// the capture point toward the swing side at the following exchange.
double wide_then_inner(const Paramsd& p, lipm::PlanarStated s, double lambda, double t1) {
  const Limitsd& L = p.limits;
  s = integrate(p.C, s, Vec2d(0, lambda * L.zmp_y_max), t1);
  s.position.y() -= lambda * L.step_y_max;  // new support foot, swing side -lambda
  s = integrate(p.C, s, Vec2d(0, lambda * L.zmp_y_max), L.min_step_time);
  s.position.y() += lambda * L.step_y_min;  // inner step to -lambda; swing side lambda again
  return lambda * lipm::capture_point(p.C, s).y();
}

}  // namespace

TEST_CASE("capturability: the exchange bounds are periodic orbits of the best strategy (RK4)",
          "[capture_step][capturability]") {
  const Paramsd p = make_params(sim::walk_limits<double>());
  const Limitsd& L = p.limits;
  const CapturableBounds<double> b = capturable_bounds(p);
  REQUIRE(std::isfinite(b.sagittal));
  for (double lambda : {1.0, -1.0}) {
    CAPTURE(lambda);
    // Toward the swing side: wide step, inner step, back to e_A* exactly; inside it shrinks,
    // outside it grows.
    for (double offset : {0.0, -1e-3, 1e-3}) {
      CAPTURE(offset);
      const double e = b.toward_swing + offset;
      const double e2 = wide_then_inner(p, with_capture_point(p.C, lambda, e), lambda, L.min_step_time);
      if (offset == 0.0) CHECK(e2 == Approx(e).margin(1e-9));
      if (offset < 0.0) CHECK(e2 < e - 1e-3);
      if (offset > 0.0) CHECK(e2 > e + 1e-3);
    }
    // Toward the support side: the inner step first lands it on e_A* of the next foot.
    lipm::PlanarStated s = with_capture_point(p.C, lambda, -b.toward_support);
    s = integrate(p.C, s, Vec2d(0, -lambda * L.zmp_y_max), L.min_step_time);
    s.position.y() -= lambda * L.step_y_min;  // swing side lambda: the inner step
    CHECK(-lambda * lipm::capture_point(p.C, s).y() == Approx(b.toward_swing).margin(1e-9));
  }
  // Sagittal: ZMP at the limit, the longest step every t_min keeps d_x* where it is.
  lipm::PlanarStated s{Vec2d(0.01, 0), Vec2d((b.sagittal - 0.01) * p.C, 0)};
  s = integrate(p.C, s, Vec2d(L.zmp_x_max, 0), L.min_step_time);
  s.position.x() -= L.step_x_max;
  CHECK(lipm::capture_point(p.C, s).x() == Approx(b.sagittal).margin(1e-9));
}

TEST_CASE("capturability: mid-step bounds reduce to the exchange bounds and match one RK4 step",
          "[capture_step][capturability]") {
  const Paramsd p = make_params(sim::walk_limits<double>());
  const Limitsd& L = p.limits;
  const CapturableBounds<double> at_exchange = capturable_bounds(p);
  const CapturableBounds<double> same = capturable_bounds(p, L.min_step_time);
  CHECK(same.sagittal == at_exchange.sagittal);
  CHECK(same.toward_swing == at_exchange.toward_swing);
  CHECK(same.toward_support == at_exchange.toward_support);
  double previous = 0;
  for (double t1 : {0.15, 0.1, 0.05, 0.0}) {
    CAPTURE(t1);
    const CapturableBounds<double> b = capturable_bounds(p, t1);
    CHECK(b.toward_support > previous);  // a sooner first step captures more
    previous = b.toward_support;
    for (double lambda : {1.0, -1.0}) {
      // Just inside / outside the mid-step bound, the best first step ends inside / outside the
      // exchange bounds of the next foot.
      for (double offset : {-1e-4, 1e-4}) {
        CAPTURE(lambda, offset);
        lipm::PlanarStated s = with_capture_point(p.C, lambda, -(b.toward_support + offset));
        s = integrate(p.C, s, Vec2d(0, -lambda * L.zmp_y_max), t1);
        s.position.y() -= lambda * L.step_y_min;
        CHECK(capturability(p, s, support_from_swing_sign(-lambda)).capturable == (offset < 0));
        lipm::PlanarStated w = with_capture_point(p.C, lambda, b.toward_swing + offset);
        w = integrate(p.C, w, Vec2d(0, lambda * L.zmp_y_max), t1);
        w.position.y() -= lambda * L.step_y_max;
        CHECK(capturability(p, w, support_from_swing_sign(-lambda)).capturable == (offset < 0));
      }
    }
  }
}

TEMPLATE_TEST_CASE("capturability: bad input and no shortest step give finite margins",
                   "[capture_step][capturability]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 2, 1>;
  const Params<S> p = make_params(sim::walk_limits<S>());
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const Capturability<S> bad = capturability(p, lipm::PlanarState<S>{V(nan, S(0)), V::Zero()}, Side::right);
  CHECK_FALSE(bad.capturable);
  CHECK(std::isfinite(bad.margin_x));
  CHECK(std::isfinite(bad.margin_y));
  const Capturability<S> rest =
      capturability(p, lipm::PlanarState<S>{V(S(0), p.alpha), V::Zero()}, Side::right);
  CHECK(rest.capturable);
  CHECK(rest.margin_y > S(0));
  const Limits<S> L;  // min_step_time 0 by default
  const Params<S> instant = make_params(L);
  const Capturability<S> any =
      capturability(instant, lipm::PlanarState<S>{V(S(0), S(0)), V(S(3), S(-3))}, Side::right);
  CHECK(any.capturable);
  CHECK(std::isfinite(any.margin_x));
  CHECK(std::isfinite(any.margin_y));
  // float and double agree on the bounds.
  const CapturableBounds<S> bs = capturable_bounds(p);
  const CapturableBounds<double> bd = capturable_bounds(make_params(sim::walk_limits<double>()));
  CHECK(double(bs.toward_swing) == Approx(bd.toward_swing).epsilon(1e-5));
  CHECK(double(bs.toward_support) == Approx(bd.toward_support).epsilon(1e-5));
  CHECK(double(bs.sagittal) == Approx(bd.sagittal).epsilon(1e-5));
}

TEST_CASE(
    "capturability: in closed loop pushes beyond the bound fall and just inside it the "
    "controller recovers at the hardest phase",
    "[capture_step][capturability][closed_loop]") {
  const Paramsd p = make_params(sim::walk_limits<double>());
  const double C = p.C, tau = p.tau, t_min = p.limits.min_step_time;
  // Walking in place from the apex (half a step elapsed) the loop follows the limit cycle:
  // lateral y = lambda alpha cosh(C (elapsed - tau)) in each step.
  auto bound_at = [&](double t) {
    const double since = t + tau;
    const int k = static_cast<int>(std::floor(since / (2 * tau)));
    const double elapsed = since - k * 2 * tau;
    const double lambda = k % 2 ? -1.0 : 1.0;
    const double y = lambda * p.alpha * std::cosh(C * (elapsed - tau));
    const double v = lambda * p.alpha * C * std::sinh(C * (elapsed - tau));
    const CapturableBounds<double> b = capturable_bounds(p, std::fmax(0.0, t_min - elapsed));
    const double e0 = lambda * (y + v / C);  // largest +y push that stays capturable:
    return lambda > 0 ? C * (b.toward_swing - e0) : C * (b.toward_support + e0);
  };
  auto run = [&](double t, double dvy) {
    sim::WalkConfig<double> cfg;
    cfg.command = {0, 0};
    cfg.add_push(t, 0, dvy);
    cfg.duration = t + 12 * 2 * tau;
    return sim::run_walk(cfg);
  };
  for (int phase = 0; phase < 8; ++phase) {
    const double t = 2 + 2 * 2 * tau * phase / 8.0;
    const double bound = bound_at(t);
    CAPTURE(phase, t, bound);
    if (bound < 2.0) CHECK(run(t, 1.02 * bound).fell);
  }
  // The hardest phase: just after an exchange, pushed toward the support side (the swing foot
  // may not cross and cannot land for t_min): the controller gets within 10 % of the bound.
  const double t_hard = 2 + 2 * 2 * tau * 6 / 8.0;
  const double hard = bound_at(t_hard);
  CAPTURE(hard);
  CHECK(hard < 0.3);
  const sim::WalkResult<double> r = run(t_hard, 0.9 * hard);
  CHECK_FALSE(r.fell);
  CHECK(r.recovered);
}
