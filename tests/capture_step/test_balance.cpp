// Capture-step balance (3.22-3.32), viability and Jacobians, against an RK4 oracle, brute force
// and finite differences; the thesis' printed formulas are shown to fail the same oracle.
#include <cmath>
#include <limits>
#include <ostream>
#include <random>
#include <tuple>
#include <type_traits>

#include <catch2/catch.hpp>

#include <capstep/capture_step/balance.hpp>
#include <capstep/sim/pendulum_plant.hpp>

#include "alloc_counter.hpp"
#include "generators.hpp"
#include "random.hpp"

using namespace capstep;
using namespace capstep::capture_step;

namespace {

using Vec2d = Eigen::Matrix<double, 2, 1>;
using Vec4d = Eigen::Matrix<double, 4, 1>;

/// Everything one balance case needs.
template <typename S>
struct Case {
  lipm::PlanarState<S> com;
  S remaining;  // T^
  S lambda;
  Command<S> command;
};

template <typename S>
std::ostream& operator<<(std::ostream& os, const Case<S>& c) {
  return os << "{c=(" << c.com.position.x() << ", " << c.com.position.y() << ") c'=(" << c.com.velocity.x()
            << ", " << c.com.velocity.y() << ") T^=" << c.remaining << " lambda=" << c.lambda << " cmd=("
            << c.command.vx << ", " << c.command.vy << ")}";
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
/// States around the gait: half of them near the nominal trajectory of a random command (so the
/// ZMP is rarely saturated), half anywhere on the swing side, moving either way.
template <typename S>
rc::Gen<Case<S>> gait_case(const Params<S>& p) {
  return rc::gen::exec([p] {
    const S lambda = *rc::gen::element(S(-1), S(1));
    auto u = [](int lo, int hi, double scale) { return *rc::gen::inRange(lo, hi + 1) * scale; };
    Case<S> c;
    c.lambda = lambda;
    c.command = {S(u(-300, 300, 1e-3)), S(u(-50, 50, 1e-3))};
    if (*rc::gen::arbitrary<bool>()) {
      // The reference step, t after its apex (negative: before), perturbed a little.
      const Reference<S> ref = reference(p, c.command, support_from_swing_sign(lambda));
      const S t = S(u(-1000, 950, 1e-3)) * ref.half_step_time;
      const lipm::PlanarState<S> apex{Eigen::Matrix<S, 2, 1>(S(0), lambda * p.alpha),
                                      Eigen::Matrix<S, 2, 1>(ref.apex_velocity_x, S(0))};
      c.com = lipm::propagate(p.C, apex, Eigen::Matrix<S, 2, 1>::Zero().eval(), t).state;
      c.com.position += Eigen::Matrix<S, 2, 1>(S(u(-3, 3, 1e-3)), S(u(-3, 3, 1e-3)));
      c.com.velocity += Eigen::Matrix<S, 2, 1>(S(u(-30, 30, 1e-3)), S(u(-30, 30, 1e-3)));
      c.remaining = ref.half_step_time - t + S(u(-30, 30, 1e-3));
      if (c.remaining < S(0.01)) c.remaining = S(0.01);
      return c;
    }
    c.com.position = Eigen::Matrix<S, 2, 1>(S(u(-60, 60, 1e-3)), lambda * S(u(0, 70, 1e-3)));
    c.com.velocity = Eigen::Matrix<S, 2, 1>(S(u(-600, 600, 1e-3)), S(u(-500, 500, 1e-3)));
    c.remaining = S(u(20, 450, 1e-3));
    return c;
  });
}
#endif  // CAPSTEP_HAVE_RAPIDCHECK

lipm::PlanarStated to_double(const lipm::PlanarStatef& s) {
  return {s.position.cast<double>(), s.velocity.cast<double>()};
}
const lipm::PlanarStated& to_double(const lipm::PlanarStated& s) { return s; }

/// RK4 oracle (double, 1e-4 s steps) under a held ZMP.
lipm::PlanarStated rk4(double C, const lipm::PlanarStated& s, const Vec2d& zmp, double t) {
  return sim::rk4_integrate(C, s, zmp, t, 1e-3);  // local error ~ (C h)^5 / 120 ~ 1e-13
}

/// Lateral apex distance |y| of the next step by RK4 (ZMP at the new foot): integrate until y'
/// changes sign (coarse 1 ms steps, then 10 us steps over the last one; near the apex y is
/// stationary, so stopping within 10 us of it errs by C^2 y h^2 / 2 < 1e-10). -1: no apex in 1 s.
double rk4_apex_distance(double C, lipm::PlanarStated s) {
  const Vec2d zero = Vec2d::Zero();
  for (int i = 0; i < 1000; ++i) {
    const lipm::PlanarStated n = sim::rk4_step(C, s, zero, 1e-3);
    if ((n.velocity.y() >= 0) != (s.velocity.y() >= 0)) {
      for (int j = 0; j < 101; ++j) {
        const lipm::PlanarStated f = sim::rk4_step(C, s, zero, 1e-5);
        if ((f.velocity.y() >= 0) != (s.velocity.y() >= 0)) return std::fabs(f.position.y());
        s = f;
      }
      return std::fabs(n.position.y());
    }
    s = n;
  }
  return -1;
}

template <typename S>
double pos_tol() {
  return std::is_same<S, float>::value ? 5e-5 : 1e-7;
}

}  // namespace

TEST_CASE("balance: the thesis' printed 3.22 / 3.24 / 3.26/3.28 and 3.31 fail the RK4 oracle",
          "[capture_step][balance][thesis]") {
  Limits<double> L;
  L.adjust_step_timing = false;
  const Paramsd p = make_params(L);
  const double C = p.C;
  auto rng = capstep_test::seeded_rng(322);
  std::uniform_real_distribution<double> ux(-0.04, 0.04), uy(0.0, 0.06), vx(-0.4, 0.4), vy(-0.4, 0.4),
      rem(0.05, 0.4);
  int n322 = 0, n324 = 0, bad324 = 0, n328 = 0, n331 = 0;
  for (int i = 0; i < 400; ++i) {
    const double lambda = i % 2 == 0 ? 1.0 : -1.0;
    const lipm::PlanarStated c{Vec2d(ux(rng), lambda * uy(rng)), Vec2d(vx(rng), vy(rng))};
    const double Th = rem(rng);
    const Referenced ref = reference(p, Commandd{0.1, 0.0}, support_from_swing_sign(lambda));
    const Balanced b = balance(p, ref, c, Th, support_from_swing_sign(lambda));
    const double s = ref.exchange.position.y();
    const double cy = c.position.y(), dcy = c.velocity.y();
    CAPTURE(i, cy, dcy, Th);
    // 3.22 as printed.
    const double e = std::exp(C * Th);
    const double printed322 =
        (s * 2 * C * e - cy * C * (1 + e * e) + dcy * (1 - e * e)) / (C * (e * e - 2 * e + 1));
    const double derived =
        (s - cy * std::cosh(C * Th) - dcy / C * std::sinh(C * Th)) / (1 - std::cosh(C * Th));
    CHECK(printed322 == Approx(-derived).epsilon(1e-9).margin(1e-12));  // the sign error
    if (!b.zmp_y_clamped && std::fabs(derived) > 1e-3) {
      ++n322;
      const double miss_printed = rk4(C, c, Vec2d(0, printed322), Th).position.y() - s;
      const double miss_derived = rk4(C, c, Vec2d(0, derived), Th).position.y() - s;
      CHECK(std::fabs(miss_derived) < 1e-7);
      CHECK(std::fabs(miss_printed) > 1e-4);
    }
    if (b.status != Status::ok || b.remaining_time <= 0) continue;
    const double Z = b.zmp.y();
    // 3.24 as printed: the square root closes before "- c2/c1".
    const double c1 = cy - Z + dcy / C, c2 = cy - Z - dcy / C;
    const double a = (s - Z) / c1;
    const double printed324 = std::log(a + std::sqrt(a * a) - c2 / c1) / C;
    ++n324;
    const bool misses = !std::isfinite(printed324) || printed324 < 0 || printed324 > 5 ||
                        std::fabs(rk4(C, c, b.zmp, printed324).position.y() - s) > 1e-4;
    if (misses) ++bad324;
    const lipm::PlanarStated end = rk4(C, c, b.zmp, b.remaining_time);
    const double T = b.remaining_time;
    // 3.28 as printed (c_y/C instead of c_y'/C), and 3.26/3.28 without the ZMP offset.
    const double printed328 = (cy - Z) * std::cosh(C * T) + cy / C * std::sinh(C * T);
    // Its error is (c_y' - c_y)/C sinh(CT): visible whenever that exceeds 1 mm.
    if (std::fabs(dcy - cy) / C * std::sinh(C * T) > 1e-3) {
      ++n328;
      CHECK(std::fabs(printed328 + Z - end.position.y()) > 1e-4);
    }
    const double printed326 =
        (c.position.x() - b.zmp.x()) * std::cosh(C * T) + c.velocity.x() / C * std::sinh(C * T);
    CHECK(std::fabs(printed326 + b.zmp.x() - end.position.x()) < 1e-6);  // relative to the ZMP
    // 3.31 as printed: lambda (sqrt(c''^2/C^2) + alpha^2) puts the next apex elsewhere.
    if (!b.footstep_clamped) {
      ++n331;
      const double dv = end.velocity.y();
      const double printed331 = lambda * (std::sqrt(dv * dv / (C * C)) + p.alpha * p.alpha);
      const lipm::PlanarStated next{Vec2d(0, -printed331), Vec2d(0, dv)};
      const double apex = rk4_apex_distance(C, next);
      CHECK(std::fabs(apex - p.alpha) > 1e-3);
    }
  }
  CHECK(n322 > 30);
  CHECK(n328 > 20);
  CHECK(n331 > 20);
  REQUIRE(n324 > 50);
  // The printed 3.24 misses the crossing (or is undefined) in almost every case.
  CHECK(bad324 > 0.9 * n324);
}

TEMPLATE_TEST_CASE("balance: overdue / vanishing and negative remaining time stay finite",
                   "[capture_step][balance]", float, double) {
  using S = TestType;
  const Params<S> p = make_params<S>();
  const S lambda = S(1);
  const Reference<S> ref = reference(p, Command<S>{S(0), S(0)}, support_from_swing_sign(lambda));
  // Just after the apex, far from s_y: the ZMP must drive the CoM outward, saturated.
  const lipm::PlanarState<S> c{Eigen::Matrix<S, 2, 1>(S(0), S(0.021)), Eigen::Matrix<S, 2, 1>(S(0), S(0.02))};
  for (S Th : {S(1e-3), S(1e-5), S(1e-7), S(1e-12), S(0), -S(1e-6), S(-0.2), S(-5)}) {
    CAPTURE(Th);
    const Balance<S> b = balance(p, ref, c, Th, support_from_swing_sign(lambda));
    CHECK(b.zmp.allFinite());
    CHECK(std::isfinite(b.remaining_time));
    CHECK(b.footstep.allFinite());
    CHECK(b.zmp_y_clamped);
    CHECK(b.zmp.y() == -p.limits.zmp_y_max);  // inner edge: accelerates the CoM outward
    CHECK(b.remaining_time > S(0));
    if (Th <= S(0))
      CHECK(b.status == Status::step_overdue);
    else
      CHECK(b.status == Status::ok);
  }
}

TEMPLATE_TEST_CASE("balance: NaN or Inf input gives invalid_input and finite outputs",
                   "[capture_step][balance]", float, double) {
  using S = TestType;
  const Params<S> p = make_params<S>();
  const Reference<S> ref = reference(p, Command<S>{S(0.1), S(0)}, Side::right);
  const S bad[] = {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity(),
                   -std::numeric_limits<S>::infinity()};
  for (int field = 0; field < 5; ++field) {
    for (S v : bad) {
      lipm::PlanarState<S> c{Eigen::Matrix<S, 2, 1>(S(0), S(0.03)), Eigen::Matrix<S, 2, 1>(S(0.1), S(0.1))};
      S Th = S(0.2);
      if (field < 2)
        c.position(field) = v;
      else if (field < 4)
        c.velocity(field - 2) = v;
      else
        Th = v;
      FootstepJacobian<S> J;
      TimeJacobian<S> JT;
      const Balance<S> b = balance(p, ref, c, Th, Side::right, S(0), &J, &JT);
      CAPTURE(field, v);
      CHECK(b.status == Status::invalid_input);
      CHECK(b.zmp.allFinite());
      CHECK(b.footstep.allFinite());
      CHECK(b.footstep_from_com.allFinite());
      CHECK(std::isfinite(b.remaining_time));
      CHECK(b.end_of_step.position.allFinite());
      CHECK(J.allFinite());
      CHECK(JT.allFinite());
      CHECK_FALSE(b.viability.viable);
    }
  }
}

TEMPLATE_TEST_CASE(
    "balance: the remaining time picks the outward crossing and handles the "
    "never-reached cases",
    "[capture_step][balance]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 2, 1>;
  Limits<S> L;
  L.adjust_step_timing = false;
  const Params<S> p = make_params(L);
  const double C = double(p.C);
  for (S lambda : {S(1), S(-1)}) {
    CAPTURE(lambda);
    const Reference<S> ref = reference(p, Command<S>{S(0), S(0)}, support_from_swing_sign(lambda));
    // Entering the step (moving inward, outside s_y): the earliest root is the inward crossing;
    // the exchange is the later, outward one.
    const lipm::PlanarState<S> entering{V(S(0), lambda * S(0.037)), V(S(0), -lambda * S(0.195))};
    const Balance<S> b = balance(p, ref, entering, S(2) * p.tau, support_from_swing_sign(lambda));
    CHECK(b.status == Status::ok);
    CHECK(b.remaining_time == Approx(S(2) * p.tau).epsilon(1e-3));
    // Falling back over the foot: never reached, step at once to the inner limit.
    const lipm::PlanarState<S> falling{V(S(0), lambda * S(0.005)), V(S(0), -lambda * S(0.5))};
    const Balance<S> f = balance(p, ref, falling, S(0.2), support_from_swing_sign(lambda));
    CHECK((f.status == Status::never_reached || f.status == Status::not_capturable));
    CHECK(f.remaining_time == S(0));
    CHECK(f.exchange_now);
    CHECK(f.footstep.y() == Approx(lambda * L.step_y_min));
    CHECK(f.footstep_clamped);
    // Beyond s_y, moving outward: due now, not an error.
    const lipm::PlanarState<S> beyond{V(S(0), lambda * S(0.047)), V(S(0), lambda * S(0.3))};
    const Balance<S> o = balance(p, ref, beyond, S(0.1), support_from_swing_sign(lambda));
    CHECK(o.status == Status::ok);
    CHECK(o.remaining_time == S(0));
    // Beyond s_y moving inward but turning before it: the exchange is at that apex (y' = 0).
    const lipm::PlanarState<S> turning{V(S(0), lambda * S(0.06)), V(S(0), -lambda * S(0.05))};
    const Balance<S> t = balance(p, ref, turning, S(0.1), support_from_swing_sign(lambda));
    CHECK(t.remaining_time > S(0));
    const lipm::PlanarStated end =
        rk4(C, to_double(turning), t.zmp.template cast<double>(), double(t.remaining_time));
    CHECK(std::fabs(end.velocity.y()) < 1e-4);
    CHECK(t.footstep.y() == Approx(t.end_of_step.position.y() + lambda * p.alpha).margin(1e-5));
  }
}

TEMPLATE_TEST_CASE("balance: footstep clamp is flagged and stepping earlier keeps S inside the limits",
                   "[capture_step][balance]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 2, 1>;
  Limits<S> plain_limits;
  plain_limits.adjust_step_timing = false;
  const Params<S> plain = make_params(plain_limits);
  Limits<S> timed_limits;
  timed_limits.min_step_time = S(0.2);  // the example robot's shortest step
  const Params<S> timed = make_params(timed_limits);
  const double C = double(timed.C);
  const S lambda = S(1);
  const Reference<S> ref = reference(timed, Command<S>{S(0), S(0)}, support_from_swing_sign(lambda));
  // Pushed forward at the start of a step (0.6 m/s).
  const lipm::PlanarState<S> pushed{V(S(0), lambda * S(0.037)), V(S(0.6), -lambda * S(0.195))};
  const Balance<S> a = balance(plain, ref, pushed, S(2) * timed.tau, support_from_swing_sign(lambda));
  CHECK(a.footstep_clamped);
  CHECK(a.footstep.x() == plain.limits.step_x_max);
  const Balance<S> b = balance(timed, ref, pushed, S(2) * timed.tau, support_from_swing_sign(lambda));
  CHECK(b.remaining_time < a.remaining_time);
  CHECK(b.remaining_time > S(0));
  CHECK(b.footstep.x() <= timed.limits.step_x_max);
  CHECK(b.footstep.x() == Approx(timed.limits.step_x_max).epsilon(1e-3));
  CHECK(b.viability.margin > a.viability.margin);
  CHECK(b.viability.viable);
  CHECK_FALSE(a.viability.viable);
  // The earlier step is still the ODE's: c' is the RK4 state at T'.
  const lipm::PlanarStated end =
      rk4(C, to_double(pushed), b.zmp.template cast<double>(), double(b.remaining_time));
  CHECK((end.position - b.end_of_step.position.template cast<double>()).norm() < 20 * pos_tol<S>());
}

TEST_CASE("viability: agrees with a brute-force search over step time and ZMP",
          "[capture_step][balance][viability]") {
  for (double t_min : {0.0, 0.2}) {  // no shortest step (the default), the example robot's
    CAPTURE(t_min);
    Limitsd limits;
    limits.min_step_time = t_min;
    const Paramsd p = make_params(limits);
    const Limitsd& L = p.limits;
    const double C = p.C;
    auto rng = capstep_test::seeded_rng(77);
    std::uniform_real_distribution<double> pos(-0.1, 0.1), vel(-0.8, 0.8);
    int viable = 0, not_viable = 0;
    for (int i = 0; i < 1500; ++i) {
      const double lambda = i % 2 == 0 ? 1.0 : -1.0;
      const lipm::PlanarStated s{Vec2d(pos(rng), pos(rng)), Vec2d(vel(rng), vel(rng))};
      const Viability<double> v = viability(p, s, support_from_swing_sign(lambda));
      if (std::fabs(v.time_window) < 5e-3 || std::fabs(v.margin) < 1e-4) continue;  // near the edge
      const Vec2d d = s.position + s.velocity / C;
      bool found = false;
      for (double t = L.min_step_time; t <= 30 / C && !found; t += 1e-3) {
        const double E = std::exp(C * t);
        // d(t) over |z| <= z_max is the interval [d E - z_max (E-1), d E + z_max (E-1)].
        const double xlo = d.x() * E - L.zmp_x_max * (E - 1), xhi = d.x() * E + L.zmp_x_max * (E - 1);
        const double e = lambda * d.y();
        const double ylo = e * E - L.zmp_y_max * (E - 1), yhi = e * E + L.zmp_y_max * (E - 1);
        const bool x_ok = xhi >= -(L.step_x_max + L.zmp_x_max) && xlo <= L.step_x_max + L.zmp_x_max;
        const bool y_ok = yhi >= L.step_y_min - L.zmp_y_max && ylo <= L.step_y_max + L.zmp_y_max;
        found = x_ok && y_ok;
      }
      CAPTURE(i, s.position.x(), s.position.y(), s.velocity.x(), s.velocity.y(), lambda, v.margin,
              v.time_window);
      CHECK(v.viable == found);
      (found ? viable : not_viable)++;
    }
    CHECK(viable > 50);
    CHECK(not_viable > 50);
  }
}

TEST_CASE("balance: Jacobians of the footstep and of the remaining time match finite differences",
          "[capture_step][balance][jacobian]") {
  for (bool timing : {false, true}) {
    Limits<double> L;
    L.adjust_step_timing = timing;
    const Paramsd p = make_params(L);
    auto rng = capstep_test::seeded_rng(timing ? 91 : 90);
    std::uniform_real_distribution<double> ux(-0.05, 0.05), uy(0.0, 0.065), vx(-0.9, 0.9), vy(-0.4, 0.4),
        rem(0.05, 0.4);
    int checked = 0, total = 0;
    for (int i = 0; i < 500; ++i) {
      const double lambda = i % 2 == 0 ? 1.0 : -1.0;
      const lipm::PlanarStated c{Vec2d(ux(rng), lambda * uy(rng)), Vec2d(vx(rng), vy(rng))};
      const double Th = rem(rng);
      const Referenced ref = reference(p, Commandd{0.1, 0.02}, support_from_swing_sign(lambda));
      FootstepJacobian<double> J;
      TimeJacobian<double> JT;
      const Balanced b = balance(p, ref, c, Th, support_from_swing_sign(lambda), 0.0, &J, &JT);
      ++total;
      // The mode (clamps, branch) must not change within the stencil, or FD is meaningless.
      auto mode = [&](const Balanced& x) {
        return std::make_tuple(x.zmp_x_clamped, x.zmp_y_clamped, x.footstep_clamped, x.exchange_now, x.status,
                               std::fabs(x.footstep.x()) >= L.step_x_max - 1e-9,
                               lambda * x.footstep.y() >= L.step_y_max - 1e-9);
      };
      // Richardson-extrapolated central differences (error O(h^4)): near a tangent crossing the
      // remaining time is strongly curved (dT/dy ~ 1e3 s/m), and a plain central difference at
      // h = 1e-6 is off by its truncation error h^2 f'''/6, ~1e-5 relative (seen on aarch64,
      // where such states pass the mode filter; the analytic value is what FD converges to).
      const double h = 1e-6;
      bool same = true;
      Eigen::Matrix<double, 2, 4> fd;
      Eigen::Matrix<double, 1, 4> fdT;
      for (int k = 0; k < 4 && same; ++k) {
        Vec2d step_fd[2];
        double time_fd[2];
        for (int r = 0; r < 2 && same; ++r) {
          const double hr = (r + 1) * h;
          Vec4d dx = Vec4d::Zero();
          dx(k) = hr;
          const lipm::PlanarStated cp{c.position + dx.head<2>(), c.velocity + dx.tail<2>()};
          const lipm::PlanarStated cm{c.position - dx.head<2>(), c.velocity - dx.tail<2>()};
          const Balanced bp = balance(p, ref, cp, Th, support_from_swing_sign(lambda));
          const Balanced bm = balance(p, ref, cm, Th, support_from_swing_sign(lambda));
          same = mode(bp) == mode(b) && mode(bm) == mode(b);
          step_fd[r] = (bp.footstep - bm.footstep) / (2 * hr);
          time_fd[r] = (bp.remaining_time - bm.remaining_time) / (2 * hr);
        }
        fd.col(k) = (4 * step_fd[0] - step_fd[1]) / 3;
        fdT(k) = (4 * time_fd[0] - time_fd[1]) / 3;
      }
      if (!same) continue;
      ++checked;
      CAPTURE(timing, i, c.position.x(), c.position.y(), c.velocity.x(), c.velocity.y(), Th, lambda);
      CAPTURE(J, fd, JT, fdT);
      CHECK((J - fd).cwiseAbs().maxCoeff() <= 1e-5 * (1 + J.cwiseAbs().maxCoeff()));
      CHECK((JT - fdT).cwiseAbs().maxCoeff() <= 1e-5 * (1 + JT.cwiseAbs().maxCoeff()));
    }
    CAPTURE(timing, checked, total);
    CHECK(checked > total / 2);
  }
}

TEMPLATE_TEST_CASE("balance: allocation-free / with and without Jacobians", "[capture_step][balance][alloc]",
                   float, double) {
  using S = TestType;
  const Params<S> p = make_params<S>();
  const Reference<S> ref = reference(p, Command<S>{S(0.1), S(0.02)}, Side::right);
  const lipm::PlanarState<S> c{Eigen::Matrix<S, 2, 1>(S(0.01), S(0.03)),
                               Eigen::Matrix<S, 2, 1>(S(0.2), S(0.1))};
  FootstepJacobian<S> J;
  TimeJacobian<S> JT;
  Balance<S> a{}, b{};
  const auto n = capstep_test::count_allocations([&] {
    a = balance(p, ref, c, S(0.2), Side::right);
    b = balance(p, ref, c, S(0.2), Side::right, S(0), &J, &JT);
  });
  CHECK(n == 0);
  CHECK(a.status == Status::ok);
  CHECK(b.remaining_time == a.remaining_time);
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
// Properties (RapidCheck): skipped in a build without it (tests/support/CMakeLists.txt).

TEMPLATE_TEST_CASE("balance: every closed form agrees with RK4 of the ODE", "[capture_step][balance]", float,
                   double) {
  using S = TestType;
  Limits<S> L;
  L.adjust_step_timing = false;  // the plain corrected formulas; the lever has its own test
  const Params<S> p = make_params(L);
  int checked_zy = 0, checked_T = 0, checked_zx = 0, checked_F = 0;
  rc::prop("Z_y, T, Z_x, c', F against RK4", [&] {
    const Case<S> k = *gait_case<S>(p);
    const Reference<S> ref = reference(p, k.command, support_from_swing_sign(k.lambda));
    const Balance<S> b = balance(p, ref, k.com, k.remaining, support_from_swing_sign(k.lambda));
    const double C = double(p.C);
    const lipm::PlanarStated c = to_double(k.com);
    const Vec2d Z = b.zmp.template cast<double>();
    const double tol = pos_tol<S>();
    // 3.22 (corrected): under the unclamped lateral ZMP the CoM is at s_y after T^.
    if (!b.zmp_y_clamped) {
      ++checked_zy;
      const lipm::PlanarStated at = rk4(C, c, Z, double(k.remaining));
      RC_ASSERT(std::fabs(at.position.y() - double(ref.exchange.position.y())) < tol);
    }
    const double T = double(b.remaining_time);
    const lipm::PlanarStated end = rk4(C, c, Z, T);
    if (b.status == Status::ok && T > 0) {
      const double lam = double(k.lambda), sy = double(ref.exchange.position.y());
      const bool crosses = std::fabs(end.position.y() - sy) < tol && lam * end.velocity.y() > 0;
      if (!crosses) {
        // Only allowed when the CoM, beyond s_y and moving inward, turns around before reaching
        // it: then the exchange is at that lateral apex, still beyond s_y.
        RC_ASSERT(lam * (c.position.y() - sy) >= 0);
        RC_ASSERT(lam * c.velocity.y() < 0);
        RC_ASSERT(std::fabs(end.velocity.y()) < 100 * tol);
        RC_ASSERT(lam * (end.position.y() - sy) > 0);
        return;
      }
      // 3.24 (corrected): at T the CoM crosses s_y moving outward.
      ++checked_T;
      // 3.25: under the unclamped sagittal ZMP the capture point meets the reference's.
      if (!b.zmp_x_clamped) {
        ++checked_zx;
        const double xi = end.position.x() + end.velocity.x() / C;
        const double xi_ref = double(ref.exchange.position.x()) + double(ref.exchange.velocity.x()) / C;
        RC_ASSERT(std::fabs(xi - xi_ref) < 20 * tol);
      }
    }
    // 3.26-3.29 (corrected): the end-of-step state is the propagated state, relative to the foot.
    RC_ASSERT((end.position - b.end_of_step.position.template cast<double>()).cwiseAbs().maxCoeff() <
              20 * tol);
    RC_ASSERT((end.velocity - b.end_of_step.velocity.template cast<double>()).cwiseAbs().maxCoeff() <
              100 * tol);
    // 3.30, 3.31 (corrected): from the new foot, the next lateral apex is at alpha and the
    // sagittal apex (x over the foot) comes tau_out after the exchange.
    if (!b.footstep_clamped && b.status == Status::ok) {
      ++checked_F;
      const Vec2d S_ = b.footstep.template cast<double>();
      const lipm::PlanarStated next{end.position - S_, end.velocity};
      const double apex = rk4_apex_distance(C, next);
      RC_ASSERT(std::fabs(apex - double(p.alpha)) < 50 * tol);
      const lipm::PlanarStated later = rk4(C, next, Vec2d::Zero(), double(ref.half_step_time));
      RC_ASSERT(std::fabs(later.position.x()) < 50 * tol);
      // 3.32: S = F + c'.
      RC_ASSERT(((b.footstep_from_com + b.end_of_step.position) - b.footstep).cwiseAbs().maxCoeff() <=
                S(1e-6));
    }
  });
  // The generator must exercise every branch, or the property says nothing.
  CHECK(checked_zy > 20);
  CHECK(checked_T > 20);
  CHECK(checked_zx > 20);
  CHECK(checked_F > 20);
}

TEMPLATE_TEST_CASE("balance: outputs stay finite and inside the ZMP and step limits for any state",
                   "[capture_step][balance]", float, double) {
  using S = TestType;
  const Params<S> p = make_params<S>();
  const Limits<S>& L = p.limits;
  rc::prop("limits hold", [&] {
    auto wide = [](int range, double scale) { return S(*rc::gen::inRange(-range, range + 1) * scale); };
    const S lambda = *rc::gen::element(S(-1), S(1));
    const lipm::PlanarState<S> c{Eigen::Matrix<S, 2, 1>(wide(300, 1e-3), wide(300, 1e-3)),
                                 Eigen::Matrix<S, 2, 1>(wide(3000, 1e-3), wide(3000, 1e-3))};
    const S remaining = wide(1000, 1e-3);
    const Reference<S> ref =
        reference(p, Command<S>{wide(300, 1e-3), wide(50, 1e-3)}, support_from_swing_sign(lambda));
    FootstepJacobian<S> J;
    TimeJacobian<S> JT;
    const Balance<S> b = balance(p, ref, c, remaining, support_from_swing_sign(lambda), S(0), &J, &JT);
    RC_ASSERT(b.zmp.allFinite());
    RC_ASSERT(b.footstep.allFinite());
    RC_ASSERT(b.footstep_from_com.allFinite());
    RC_ASSERT(b.end_of_step.position.allFinite());
    RC_ASSERT(b.end_of_step.velocity.allFinite());
    RC_ASSERT(std::isfinite(b.remaining_time));
    RC_ASSERT(std::isfinite(b.viability.margin));
    RC_ASSERT(J.allFinite());
    RC_ASSERT(JT.allFinite());
    RC_ASSERT(b.remaining_time >= S(0));
    RC_ASSERT(std::fabs(b.zmp.x()) <= L.zmp_x_max);
    RC_ASSERT(std::fabs(b.zmp.y()) <= L.zmp_y_max);
    RC_ASSERT(std::fabs(b.footstep.x()) <= L.step_x_max);
    RC_ASSERT(lambda * b.footstep.y() >= L.step_y_min * S(0.99999));
    RC_ASSERT(lambda * b.footstep.y() <= L.step_y_max * S(1.00001));
    RC_ASSERT(b.exchange_now == (b.remaining_time == S(0)));
  });
}

TEMPLATE_TEST_CASE("balance: left/right mirror symmetry", "[capture_step][balance]", float, double) {
  using S = TestType;
  const Params<S> p = make_params<S>();
  rc::prop("mirrored state and command give mirrored outputs", [&] {
    const Case<S> k = *gait_case<S>(p);
    const Reference<S> ra = reference(p, k.command, support_from_swing_sign(k.lambda));
    const Reference<S> rb =
        reference(p, Command<S>{k.command.vx, -k.command.vy}, support_from_swing_sign(-k.lambda));
    lipm::PlanarState<S> m = k.com;
    m.position.y() = -m.position.y();
    m.velocity.y() = -m.velocity.y();
    const Balance<S> a = balance(p, ra, k.com, k.remaining, support_from_swing_sign(k.lambda));
    const Balance<S> b = balance(p, rb, m, k.remaining, support_from_swing_sign(-k.lambda));
    // Equal up to rounding: the root formulas take mirrored branches.
    const S e = std::is_same<S, float>::value ? S(2e-5) : S(1e-11);
    RC_ASSERT(a.status == b.status);
    RC_ASSERT(std::fabs(a.remaining_time - b.remaining_time) <= e * (S(1) + a.remaining_time));
    RC_ASSERT(std::fabs(a.zmp.x() - b.zmp.x()) <= e);
    RC_ASSERT(std::fabs(a.zmp.y() + b.zmp.y()) <= e);
    RC_ASSERT(std::fabs(a.footstep.x() - b.footstep.x()) <= e);
    RC_ASSERT(std::fabs(a.footstep.y() + b.footstep.y()) <= e);
    RC_ASSERT(std::fabs(a.viability.margin - b.viability.margin) <= e);
  });
}

#endif  // CAPSTEP_HAVE_RAPIDCHECK
