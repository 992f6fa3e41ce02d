// LIPM closed forms against independent oracles: RK4 integration of x'' = C^2 (x - z) in long
// double, long-double evaluation, and the pendulum's invariants. Float and double throughout.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include <capstep/lipm.hpp>

#include "alloc_counter.hpp"
#include "generators.hpp"

namespace {

using capstep::Status;
using capstep::lipm::CrossingDirection;
using capstep::lipm::PendulumState;
#ifdef CAPSTEP_HAVE_RAPIDCHECK
using capstep_test::gen_real;
#endif  // CAPSTEP_HAVE_RAPIDCHECK
using Real = long double;

/// RK4 on (x, x') with x'' = C^2 (x - z): the oracle shares no code with the closed form.
struct Rk4Pendulum {
  Real C, zmp;
  Real x, v;
  void step(Real h) {
    auto acc = [&](Real pos) { return C * C * (pos - zmp); };
    const Real k1x = v, k1v = acc(x);
    const Real k2x = v + 0.5L * h * k1v, k2v = acc(x + 0.5L * h * k1x);
    const Real k3x = v + 0.5L * h * k2v, k3v = acc(x + 0.5L * h * k2x);
    const Real k4x = v + h * k3v, k4v = acc(x + h * k3x);
    x += h / 6.0L * (k1x + 2.0L * k2x + 2.0L * k3x + k4x);
    v += h / 6.0L * (k1v + 2.0L * k2v + 2.0L * k3v + k4v);
  }
  void integrate(Real t, int steps) {
    const Real h = t / steps;
    for (int i = 0; i < steps; ++i) step(h);
  }
};

/// RK4 from `state` over t with 2000 and 4000 steps; the difference bounds the oracle's own
/// truncation error (RK4's error falls as h^4, so twice the difference is a safe bound).
struct OracleResult {
  Real x, v, error_x, error_v;
};
inline OracleResult rk4_oracle(Real C, Real zmp, Real x0, Real v0, Real t) {
  Rk4Pendulum coarse{C, zmp, x0, v0};
  Rk4Pendulum fine = coarse;
  coarse.integrate(t, 2000);
  fine.integrate(t, 4000);
  return {fine.x, fine.v, 2 * std::fabs(fine.x - coarse.x), 2 * std::fabs(fine.v - coarse.v)};
}

template <typename Scalar>
constexpr Real eps() {
  return static_cast<Real>(std::numeric_limits<Scalar>::epsilon());
}

/// Random pendulum: CoM height 0.1-1 m (C 3.1-9.9 1/s), states and ZMP of walking size.
template <typename Scalar>
struct RandomCase {
  Scalar C;
  PendulumState<Scalar> state;
  Scalar zmp;
};

#ifdef CAPSTEP_HAVE_RAPIDCHECK
template <typename Scalar>
RandomCase<Scalar> random_case() {
  const Scalar height = *gen_real<Scalar>(0.1, 1.0);
  const Scalar C = capstep::lipm::pendulum_constant(height).C;
  return {C, {*gen_real<Scalar>(-0.1, 0.1), *gen_real<Scalar>(-0.6, 0.6)}, *gen_real<Scalar>(-0.05, 0.05)};
}
#endif  // CAPSTEP_HAVE_RAPIDCHECK

/// Size of the state in position units, |x - z| + |x'|/C: the scale rounding errors are relative to.
template <typename Scalar>
Real state_scale(const RandomCase<Scalar>& c) {
  return std::fabs(Real(c.state.position) - Real(c.zmp)) + std::fabs(Real(c.state.velocity) / Real(c.C)) +
         std::fabs(Real(c.zmp));
}

}  // namespace

TEMPLATE_TEST_CASE("lipm pendulum_constant is sqrt(g/h) and rejects bad heights", "[lipm]", float, double) {
  using S = TestType;
  const auto ok = capstep::lipm::pendulum_constant(S(0.25), S(9.81));
  REQUIRE(ok.status == Status::ok);
  REQUIRE(ok.C == Approx(std::sqrt(9.81 / 0.25)).epsilon(4 * eps<S>()));
  for (S bad : {S(0), S(-0.25), std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity()}) {
    CAPTURE(bad);
    const auto r = capstep::lipm::pendulum_constant(bad);
    REQUIRE(r.status == Status::invalid_parameter);
    REQUIRE(std::isfinite(r.C));
    REQUIRE(r.C > 0);
  }
  REQUIRE(capstep::lipm::pendulum_constant(S(0.25), S(0)).status == Status::invalid_parameter);
  REQUIRE(capstep::lipm::pendulum_constant(S(0.25), S(-9.81)).status == Status::invalid_parameter);
}

TEMPLATE_TEST_CASE("lipm earliest_crossing honours the direction filter", "[lipm][inverse]", float, double) {
  using S = TestType;
  const S C = capstep::lipm::pendulum_constant(S(0.25)).C;
  // Outside the target (5 cm > 3.7 cm) and moving inward: the first crossing is inward; the CoM
  // turns around at 1.4 cm (orbital energy < 0) and the outward crossing comes after the apex.
  const PendulumState<S> state{S(0.05), S(-0.3)};
  const auto roots = capstep::lipm::time_to_position(C, state, S(0), S(0.037));
  REQUIRE(roots.status == Status::ok);
  const auto inward = capstep::lipm::earliest_crossing(roots, CrossingDirection::velocity_negative);
  const auto outward = capstep::lipm::earliest_crossing(roots, CrossingDirection::velocity_positive);
  REQUIRE(inward.status == Status::ok);
  REQUIRE(inward.crossing.velocity < 0);
  const auto apex = capstep::lipm::velocity_apex(C, state, S(0));
  REQUIRE(apex.status == Status::ok);
  if (outward.status == Status::ok) {
    // the CoM turns around (orbital energy < 0) and comes back out through 3.7 cm
    REQUIRE(outward.crossing.velocity > 0);
    REQUIRE(outward.crossing.time > apex.crossing.time);
    REQUIRE(inward.crossing.time < apex.crossing.time);
  } else {
    REQUIRE(capstep::lipm::orbital_energy(C, state, S(0)) >= 0);
  }
  const auto any = capstep::lipm::earliest_crossing(roots);
  REQUIRE(any.crossing.time == inward.crossing.time);
  // a target beyond the turning point is never reached
  const PendulumState<S> slow{S(0.02), S(0)};
  REQUIRE(capstep::lipm::earliest_crossing(capstep::lipm::time_to_position(C, slow, S(0), S(0.01))).status ==
          Status::never_reached);
}

TEMPLATE_TEST_CASE("lipm numerics near t -> 0 and at large C*t", "[lipm][numerics]", float, double) {
  using S = TestType;
  const S C = capstep::lipm::pendulum_constant(S(0.25)).C;
  const PendulumState<S> state{S(0.02), S(0.3)};
  // Tiny steps: x(t) - x0 ~ x0' t must be resolved to relative precision (sinh without 1 - 1).
  for (S dt : {S(1e-7), S(1e-5), S(1e-3)}) {
    CAPTURE(dt);
    const auto out = capstep::lipm::propagate(C, state, S(0), dt);
    const Real exact_dx = Real(state.position) * (std::cosh(Real(C) * Real(dt)) - 1) +
                          Real(state.velocity) / Real(C) * std::sinh(Real(C) * Real(dt));
    const Real dx = Real(out.state.position) - Real(state.position);
    // the subtraction x(t) - x0 itself costs eps * |x0|
    REQUIRE(std::fabs(dx - exact_dx) <=
            8 * eps<S>() * (std::fabs(exact_dx) + std::fabs(Real(state.position))));
  }
  // Round trip for tiny times: the crossing time keeps an absolute error of a few eps/C.
  for (S dt : {S(1e-6), S(1e-4)}) {
    CAPTURE(dt);
    const auto out = capstep::lipm::propagate(C, state, S(0), dt);
    const auto back =
        capstep::lipm::earliest_crossing(capstep::lipm::time_to_position(C, state, S(0), out.state.position),
                                         CrossingDirection::velocity_positive);
    REQUIRE(back.status == Status::ok);
    REQUIRE(std::fabs(Real(back.crossing.time) - Real(dt)) <=
            16 * eps<S>() * (std::fabs(Real(state.position)) + Real(state.velocity) / Real(C)) /
                    Real(state.velocity) +
                8 * eps<S>() / Real(C));
  }
  // Large C*t: the result overflows only where the Scalar does, and then says so.
  const S long_time = S(20) / C;  // Ct = 20: e^20 ~ 5e8, fine in float
  const auto far = capstep::lipm::propagate(C, state, S(0), long_time);
  REQUIRE(far.status == Status::ok);
  const Real expected =
      Real(state.position) * std::cosh(Real(20)) + Real(state.velocity) / Real(C) * std::sinh(Real(20));
  REQUIRE(std::fabs(Real(far.state.position) - expected) <= 64 * eps<S>() * 21 * std::fabs(expected));
  const S huge = S(std::log(double(std::numeric_limits<S>::max()))) * S(1.5) / C;
  const auto overflow = capstep::lipm::propagate(C, state, S(0), huge);
  REQUIRE(overflow.status == Status::overflow);
  REQUIRE(std::isfinite(overflow.state.position));
  REQUIRE(std::isfinite(overflow.state.velocity));
  // On the stable manifold (c1 = 0) the CoM approaches the ZMP only asymptotically.
  const PendulumState<S> captured{S(0.02), -C * S(0.02)};
  const auto reach_zmp = capstep::lipm::time_to_position(C, captured, S(0), S(0));
  REQUIRE(capstep::lipm::earliest_crossing(reach_zmp).status == Status::never_reached);
}

TEMPLATE_TEST_CASE("lipm bad input gives a status and finite outputs", "[lipm][robustness]", float, double) {
  using S = TestType;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();
  const S C = capstep::lipm::pendulum_constant(S(0.25)).C;
  const PendulumState<S> good{S(0.01), S(0.1)};
  for (S bad : {nan, inf, -inf}) {
    CAPTURE(bad);
    const PendulumState<S> bad_pos{bad, S(0.1)}, bad_vel{S(0.01), bad};
    for (const auto& s : {bad_pos, bad_vel}) {
      const auto p = capstep::lipm::propagate(C, s, S(0), S(0.01));
      REQUIRE(p.status == Status::invalid_input);
      const auto tp = capstep::lipm::time_to_position(C, s, S(0), S(0.03));
      const auto tv = capstep::lipm::time_to_velocity(C, s, S(0), S(0.03));
      REQUIRE(tp.status == Status::invalid_input);
      REQUIRE(tv.status == Status::invalid_input);
      for (const auto& r : {tp.root[0], tp.root[1], tv.root[0], tv.root[1]}) {
        REQUIRE_FALSE(r.exists);
        REQUIRE(std::isfinite(r.time));
        REQUIRE(std::isfinite(r.position));
        REQUIRE(std::isfinite(r.velocity));
      }
      const auto pick = capstep::lipm::earliest_crossing(tp);
      REQUIRE(pick.status == Status::invalid_input);
      REQUIRE(std::isfinite(pick.crossing.time));
    }
    REQUIRE(capstep::lipm::propagate(C, good, bad, S(0.01)).status == Status::invalid_input);
    REQUIRE(capstep::lipm::propagate(C, good, S(0), bad).status == Status::invalid_input);
    REQUIRE(capstep::lipm::time_to_position(C, good, S(0), bad).status == Status::invalid_input);
    REQUIRE(capstep::lipm::time_to_velocity(C, good, S(0), bad).status == Status::invalid_input);
    const auto planar = capstep::lipm::propagate(C, capstep::lipm::PlanarState<S>{{bad, S(0)}, {S(0), S(0)}},
                                                 Eigen::Matrix<S, 2, 1>::Zero(), S(0.01));
    REQUIRE(planar.status == Status::invalid_input);
  }
  // A C from a bad height (or a zero / negative C) is refused, not divided by.
  for (S badC : {S(0), S(-1), nan, inf}) {
    CAPTURE(badC);
    const auto p = capstep::lipm::propagate(badC, good, S(0), S(0.01));
    REQUIRE(p.status == Status::invalid_parameter);
    REQUIRE(std::isfinite(p.state.position));
    REQUIRE(capstep::lipm::time_to_position(badC, good, S(0), S(0.03)).status == Status::invalid_parameter);
    REQUIRE(capstep::lipm::time_to_velocity(badC, good, S(0), S(0.03)).status == Status::invalid_parameter);
  }
  // At rest on the ZMP: nothing else is ever reached, the ZMP itself is reached now.
  const PendulumState<S> rest{S(0), S(0)};
  REQUIRE(capstep::lipm::time_to_position(C, rest, S(0), S(0.01)).status == Status::never_reached);
  const auto now = capstep::lipm::time_to_position(C, rest, S(0), S(0));
  REQUIRE(now.status == Status::ok);
  REQUIRE(now.root[0].time == S(0));
  REQUIRE(capstep::lipm::time_to_velocity(C, rest, S(0), S(0.1)).status == Status::never_reached);
}

TEMPLATE_TEST_CASE("lipm thesis 3.4 as printed is wrong: the corrected root is right", "[lipm][thesis]",
                   float, double) {
  using S = TestType;
  // A state whose velocity crossing we know by construction: propagate, then ask for x'(t).
  const S C = capstep::lipm::pendulum_constant(S(0.25)).C;
  const PendulumState<S> s0{S(0.03), S(-0.05)};
  const S t_true = S(0.3);
  const auto s1 = capstep::lipm::propagate(C, s0, S(0), t_true);
  const S c1 = s0.position + s0.velocity / C, c2 = s0.position - s0.velocity / C;
  const S v = s1.state.velocity;
  // printed 3.4: ln( v/(C c1) + sqrt(v^2/c1^2 + c2/c1) ) / C
  const S printed = std::log(v / (C * c1) + std::sqrt(v * v / (c1 * c1) + c2 / c1)) / C;
  // corrected: the root holds v^2 / (C^2 c1^2)
  const S corrected = std::log(v / (C * c1) + std::sqrt(v * v / (C * C * c1 * c1) + c2 / c1)) / C;
  CAPTURE(printed, corrected, t_true);
  REQUIRE(std::fabs(corrected - t_true) < S(1e-4));
  REQUIRE(std::fabs(printed - t_true) > S(1e-2));
  const auto lib = capstep::lipm::time_to_velocity(C, s0, S(0), v);
  REQUIRE(lib.status == Status::ok);
  REQUIRE((std::fabs(lib.root[0].time - t_true) < S(1e-4) || std::fabs(lib.root[1].time - t_true) < S(1e-4)));
}

TEMPLATE_TEST_CASE("lipm per-cycle functions allocate nothing", "[lipm][alloc]", float, double) {
  using S = TestType;
  const S C = capstep::lipm::pendulum_constant(S(0.25)).C;
  const PendulumState<S> s{S(0.02), S(0.1)};
  capstep::lipm::PlanarState<S> planar{{S(0.01), S(0.02)}, {S(0.1), S(-0.1)}};
  S sink = 0;
  const auto n = capstep_test::count_allocations([&] {
    sink += capstep::lipm::propagate(C, s, S(0), S(0.01)).state.position;
    sink += capstep::lipm::propagate(C, planar, Eigen::Matrix<S, 2, 1>::Zero(), S(0.01)).state.position.x();
    sink +=
        capstep::lipm::earliest_crossing(capstep::lipm::time_to_position(C, s, S(0), S(0.037))).crossing.time;
    sink += capstep::lipm::time_to_velocity(C, s, S(0), S(0.2)).root[0].time;
    sink += capstep::lipm::orbital_energy(C, s, S(0)) + capstep::lipm::capture_point(C, s);
    sink += capstep::lipm::velocity_apex(C, s, S(0)).crossing.time;
    sink += capstep::lipm::position_apex(C, s, S(0)).crossing.time;
  });
  REQUIRE(n == 0);
  REQUIRE(std::isfinite(sink));
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
// Properties (RapidCheck): skipped in a build without it (tests/support/CMakeLists.txt).

TEMPLATE_TEST_CASE("lipm propagate agrees with RK4 integration of the ODE", "[lipm][oracle]", float, double) {
  using S = TestType;
  rc::prop("propagate == RK4", [] {
    const auto c = random_case<S>();
    const S dt = *gen_real<S>(-1.0, 1.0);
    const auto out = capstep::lipm::propagate(c.C, c.state, c.zmp, dt);
    RC_ASSERT(out.status == Status::ok);
    const OracleResult rk =
        rk4_oracle(Real(c.C), Real(c.zmp), Real(c.state.position), Real(c.state.velocity), Real(dt));
    // Rounding: a few ulps per operation of the closed form, amplified by cosh(Ct) and by the
    // relative error eps*|Ct| of the exponential's argument.
    const Real Ct = std::fabs(Real(c.C) * Real(dt));
    const Real bound = 16 * eps<S>() * (1 + Ct) * state_scale(c) * std::cosh(Ct);
    RC_ASSERT(std::fabs(Real(out.state.position) - rk.x) <= bound + rk.error_x);
    RC_ASSERT(std::fabs(Real(out.state.velocity) - rk.v) <= Real(c.C) * bound + rk.error_v);
  });
}

TEMPLATE_TEST_CASE("lipm planar propagate equals two 1D propagations", "[lipm]", float, double) {
  using S = TestType;
  rc::prop("planar == per-axis", [] {
    const auto a = random_case<S>();
    const S y = *gen_real<S>(-0.1, 0.1), yd = *gen_real<S>(-0.6, 0.6), zy = *gen_real<S>(-0.05, 0.05);
    const S dt = *gen_real<S>(-1.0, 1.0);
    capstep::lipm::PlanarState<S> planar{{a.state.position, y}, {a.state.velocity, yd}};
    const auto out = capstep::lipm::propagate(a.C, planar, Eigen::Matrix<S, 2, 1>(a.zmp, zy), dt);
    const auto ox = capstep::lipm::propagate(a.C, a.state, a.zmp, dt);
    const auto oy = capstep::lipm::propagate(a.C, PendulumState<S>{y, yd}, zy, dt);
    RC_ASSERT(out.status == Status::ok);
    RC_ASSERT(out.state.position.x() == ox.state.position);
    RC_ASSERT(out.state.velocity.x() == ox.state.velocity);
    RC_ASSERT(out.state.position.y() == oy.state.position);
    RC_ASSERT(out.state.velocity.y() == oy.state.velocity);
  });
}

TEMPLATE_TEST_CASE("lipm propagation composes: p(t1 + t2) = p(t2) o p(t1)", "[lipm]", float, double) {
  using S = TestType;
  rc::prop("composition", [] {
    const auto c = random_case<S>();
    const S t1 = *gen_real<S>(-0.5, 0.5), t2 = *gen_real<S>(-0.5, 0.5);
    const auto direct = capstep::lipm::propagate(c.C, c.state, c.zmp, t1 + t2);
    const auto first = capstep::lipm::propagate(c.C, c.state, c.zmp, t1);
    const auto second = capstep::lipm::propagate(c.C, first.state, c.zmp, t2);
    const Real Ct = (std::fabs(Real(t1)) + std::fabs(Real(t2))) * Real(c.C);
    const Real bound = 32 * eps<S>() * (1 + Ct) * state_scale(c) * std::cosh(Ct);
    RC_ASSERT(std::fabs(Real(direct.state.position) - Real(second.state.position)) <= bound);
    RC_ASSERT(std::fabs(Real(direct.state.velocity) - Real(second.state.velocity)) <= Real(c.C) * bound);
  });
}

TEMPLATE_TEST_CASE("lipm orbital energy is invariant under propagation", "[lipm]", float, double) {
  using S = TestType;
  rc::prop("energy conserved", [] {
    const auto c = random_case<S>();
    const S dt = *gen_real<S>(-1.0, 1.0);
    const auto out = capstep::lipm::propagate(c.C, c.state, c.zmp, dt);
    const Real e0 = Real(capstep::lipm::orbital_energy(c.C, c.state, c.zmp));
    const Real e1 = Real(capstep::lipm::orbital_energy(c.C, out.state, c.zmp));
    // E is a difference of squares of terms that grow like e^{Ct}: its error scales with them.
    const Real Ct = std::fabs(Real(c.C) * Real(dt));
    const Real magnitude =
        Real(c.C) * Real(c.C) * state_scale(c) * state_scale(c) * std::cosh(Ct) * std::cosh(Ct);
    RC_ASSERT(std::fabs(e1 - e0) <= 64 * eps<S>() * (1 + Ct) * magnitude);
  });
}

TEMPLATE_TEST_CASE("lipm capture point moves as xi' = C (xi - z)", "[lipm]", float, double) {
  using S = TestType;
  rc::prop("xi(t) - z = (xi0 - z) e^{Ct}", [] {
    const auto c = random_case<S>();
    const S dt = *gen_real<S>(-1.0, 1.0);
    const auto out = capstep::lipm::propagate(c.C, c.state, c.zmp, dt);
    const Real xi0 = Real(capstep::lipm::capture_point(c.C, c.state));
    const Real xi1 = Real(capstep::lipm::capture_point(c.C, out.state));
    const Real Ct = Real(c.C) * Real(dt);
    const Real expected = Real(c.zmp) + (xi0 - Real(c.zmp)) * std::exp(Ct);
    RC_ASSERT(std::fabs(xi1 - expected) <=
              32 * eps<S>() * (1 + std::fabs(Ct)) * state_scale(c) * std::cosh(Ct));
    // and its rate, from capture_point_velocity, matches a central difference of xi(t)
    const S h = S(1e-3);
    const auto ahead = capstep::lipm::propagate(c.C, c.state, c.zmp, h);
    const auto behind = capstep::lipm::propagate(c.C, c.state, c.zmp, -h);
    const Real fd = (Real(capstep::lipm::capture_point(c.C, ahead.state)) -
                     Real(capstep::lipm::capture_point(c.C, behind.state))) /
                    (2 * Real(h));
    const Real rate = Real(capstep::lipm::capture_point_velocity(c.C, c.state, c.zmp));
    // FD truncation error C^3 h^2/6 |xi - z| plus rounding eps*scale/h.
    const Real fd_bound = Real(c.C) * Real(c.C) * Real(c.C) * Real(h) * Real(h) * state_scale(c) +
                          8 * eps<S>() * state_scale(c) / Real(h);
    RC_ASSERT(std::fabs(fd - rate) <= fd_bound);
  });
}

TEMPLATE_TEST_CASE("lipm mirror symmetry: negating state and ZMP negates the trajectory", "[lipm]", float,
                   double) {
  using S = TestType;
  rc::prop("mirror", [] {
    const auto c = random_case<S>();
    const S dt = *gen_real<S>(-1.0, 1.0);
    const S target = *gen_real<S>(-0.15, 0.15);
    const PendulumState<S> mirrored{-c.state.position, -c.state.velocity};
    const auto a = capstep::lipm::propagate(c.C, c.state, c.zmp, dt);
    const auto b = capstep::lipm::propagate(c.C, mirrored, -c.zmp, dt);
    RC_ASSERT(b.state.position == -a.state.position);
    RC_ASSERT(b.state.velocity == -a.state.velocity);
    const auto ta = capstep::lipm::time_to_position(c.C, c.state, c.zmp, target);
    const auto tb = capstep::lipm::time_to_position(c.C, mirrored, -c.zmp, -target);
    RC_ASSERT(ta.status == tb.status);
    for (int i = 0; i < 2; ++i) {
      RC_ASSERT(ta.root[i].exists == tb.root[i].exists);
      RC_ASSERT(ta.root[i].time == tb.root[i].time);
      RC_ASSERT(ta.root[i].velocity == -tb.root[i].velocity);
    }
  });
}

TEMPLATE_TEST_CASE("lipm time_to_position round trip: t(x(t)) = t with the right velocity", "[lipm][inverse]",
                   float, double) {
  using S = TestType;
  rc::prop("round trip position", [] {
    const auto c = random_case<S>();
    const S t = *gen_real<S>(0.0, 1.0);
    const auto later = capstep::lipm::propagate(c.C, c.state, c.zmp, t);
    const auto roots = capstep::lipm::time_to_position(c.C, c.state, c.zmp, later.state.position);
    RC_ASSERT(roots.status == Status::ok);
    // The crossing at t is the root whose crossing velocity has the sign of x'(t). Conditioning:
    // the time is ill-determined by dx / |x'| near a turning point, so the bound carries 1/|x'|.
    const Real v = Real(later.state.velocity);
    const Real Ct = Real(c.C) * Real(t);
    const Real scale = state_scale(c) * std::cosh(Ct);
    const Real bound = 64 * eps<S>() * (1 + Ct) * scale / std::max(std::fabs(v), Real(1e-30)) +
                       16 * eps<S>() * (Real(t) + 1 / Real(c.C));
    RC_PRE(bound < Real(0.05));  // leave out tangent crossings, where t is not determined
    bool found = false;
    for (const auto& r : roots.root) {
      if (!r.exists) continue;
      if (std::fabs(Real(r.time) - Real(t)) <= bound) {
        found = true;
        // velocity at the crossing, from energy conservation, matches the propagated one
        // a time error dt moves the velocity by x'' dt = C^2 (x - z) dt
        const Real u = Real(later.state.position) - Real(c.zmp);
        RC_ASSERT(std::fabs(Real(r.velocity) - v) <= 64 * eps<S>() * (1 + Ct) * Real(c.C) * scale +
                                                         Real(c.C) * Real(c.C) * std::fabs(u) * bound);
      }
    }
    RC_ASSERT(found);
  });
}

TEMPLATE_TEST_CASE("lipm time_to_velocity round trip: t(x'(t)) = t with the right position",
                   "[lipm][inverse]", float, double) {
  using S = TestType;
  rc::prop("round trip velocity", [] {
    const auto c = random_case<S>();
    const S t = *gen_real<S>(0.0, 1.0);
    const auto later = capstep::lipm::propagate(c.C, c.state, c.zmp, t);
    const auto roots = capstep::lipm::time_to_velocity(c.C, c.state, c.zmp, later.state.velocity);
    RC_ASSERT(roots.status == Status::ok);
    // dx'/dt = C^2 (x - z): the velocity determines t to within dv / (C^2 |x - z|).
    const Real u = Real(later.state.position) - Real(c.zmp);
    const Real Ct = Real(c.C) * Real(t);
    const Real scale = state_scale(c) * std::cosh(Ct);
    const Real bound = 64 * eps<S>() * (1 + Ct) * scale / std::max(Real(c.C) * std::fabs(u), Real(1e-30)) +
                       16 * eps<S>() * (Real(t) + 1 / Real(c.C));
    RC_PRE(bound < Real(0.05));
    bool found = false;
    for (const auto& r : roots.root) {
      if (r.exists && std::fabs(Real(r.time) - Real(t)) <= bound) {
        found = true;
        RC_ASSERT(std::fabs(Real(r.position) - Real(later.state.position)) <=
                  64 * eps<S>() * (1 + Ct) * scale +
                      std::fabs(Real(later.state.velocity)) * bound);  // dx = x' dt
      }
    }
    RC_ASSERT(found);
  });
}

TEMPLATE_TEST_CASE("lipm every reported crossing is a crossing of the closed form", "[lipm][inverse]", float,
                   double) {
  using S = TestType;
  rc::prop("roots are roots", [] {
    const auto c = random_case<S>();
    const S target = *gen_real<S>(-0.15, 0.15);
    const auto roots = capstep::lipm::time_to_position(c.C, c.state, c.zmp, target);
    for (const auto& r : roots.root) {
      if (!r.exists || std::fabs(r.time) > S(2)) continue;
      const OracleResult rk =
          rk4_oracle(Real(c.C), Real(c.zmp), Real(c.state.position), Real(c.state.velocity), Real(r.time));
      const Real Ct = std::fabs(Real(c.C) * Real(r.time));
      const Real bound = 64 * eps<S>() * (1 + Ct) * state_scale(c) * std::cosh(Ct);
      RC_ASSERT(std::fabs(rk.x - Real(target)) <= bound + rk.error_x);
      RC_ASSERT(std::fabs(rk.v - Real(r.velocity)) <= Real(c.C) * bound + rk.error_v);
    }
    RC_ASSERT(roots.root[0].exists || !roots.root[1].exists);  // earliest-first, missing last
    if (roots.root[0].exists && roots.root[1].exists) RC_ASSERT(roots.root[0].time <= roots.root[1].time);
  });
}

TEMPLATE_TEST_CASE("lipm 'never reached' exactly when RK4 never reaches the target", "[lipm][oracle]", float,
                   double) {
  using S = TestType;
  rc::prop("never reached <=> RK4 never crosses within a long horizon", [] {
    const auto c = random_case<S>();
    const S target = *gen_real<S>(-0.15, 0.15);
    const auto roots = capstep::lipm::time_to_position(c.C, c.state, c.zmp, target);
    const auto next = capstep::lipm::earliest_crossing(roots);
    // Integrate forward over 8 time constants and find the first sign change of x - target.
    const Real horizon = 8 / Real(c.C);
    const int steps = 8000;
    const Real h = horizon / steps;
    Rk4Pendulum rk{Real(c.C), Real(c.zmp), Real(c.state.position), Real(c.state.velocity)};
    Real first_cross = -1;
    Real min_gap = std::fabs(rk.x - Real(target));
    for (int i = 0; i < steps && first_cross < 0; ++i) {
      const Real before = rk.x - Real(target);
      rk.step(h);
      const Real after = rk.x - Real(target);
      min_gap = std::min(min_gap, std::fabs(after));
      if (before == 0 || (before < 0) != (after < 0)) first_cross = (i + 1) * h;
    }
    // Near-tangent targets (the turning point grazes the target) are decided by rounding; skip.
    RC_PRE(min_gap > Real(1e3) * eps<S>() * state_scale(c) || first_cross >= 0);
    if (next.status == Status::never_reached) {
      RC_ASSERT(first_cross < 0);
    } else {
      RC_ASSERT(next.status == Status::ok);
      if (Real(next.crossing.time) < horizon - 2 * h) {
        RC_ASSERT(first_cross >= 0);
        RC_ASSERT(std::fabs(first_cross - Real(next.crossing.time)) <= 2 * h);
      }
    }
  });
}

TEMPLATE_TEST_CASE("lipm apex helpers: velocity apex has x' = 0, position apex is over the ZMP", "[lipm]",
                   float, double) {
  using S = TestType;
  rc::prop("apexes", [] {
    const auto c = random_case<S>();
    const Real energy = Real(capstep::lipm::orbital_energy(c.C, c.state, c.zmp));
    const auto vapex = capstep::lipm::velocity_apex(c.C, c.state, c.zmp);
    const auto papex = capstep::lipm::position_apex(c.C, c.state, c.zmp);
    const Real scale = state_scale(c);
    const Real e_tol = 64 * eps<S>() * Real(c.C) * Real(c.C) * scale * scale;
    if (energy < -e_tol) {
      RC_ASSERT(vapex.status == Status::ok);
      RC_ASSERT(papex.status == Status::never_reached);
      RC_PRE(std::fabs(vapex.crossing.time) < S(2));
      const auto at = capstep::lipm::propagate(c.C, c.state, c.zmp, vapex.crossing.time);
      const Real Ct = std::fabs(Real(c.C) * Real(vapex.crossing.time));
      RC_ASSERT(std::fabs(Real(at.state.velocity)) <=
                64 * eps<S>() * (1 + Ct) * Real(c.C) * scale * std::cosh(Ct));
      RC_ASSERT(std::fabs(Real(at.state.position) - Real(vapex.crossing.position)) <=
                64 * eps<S>() * (1 + Ct) * scale * std::cosh(Ct) + std::sqrt(eps<S>()) * scale);
    } else if (energy > e_tol) {
      RC_ASSERT(papex.status == Status::ok);
      RC_ASSERT(vapex.status == Status::never_reached);
      RC_PRE(std::fabs(papex.crossing.time) < S(2));
      const auto at = capstep::lipm::propagate(c.C, c.state, c.zmp, papex.crossing.time);
      const Real Ct = std::fabs(Real(c.C) * Real(papex.crossing.time));
      RC_ASSERT(std::fabs(Real(at.state.position) - Real(c.zmp)) <=
                64 * eps<S>() * (1 + Ct) * scale * std::cosh(Ct));
      // speed at the apex from energy: |x'| = sqrt(2E)
      RC_ASSERT(std::fabs(std::fabs(Real(papex.crossing.velocity)) - std::sqrt(2 * energy)) <=
                64 * eps<S>() * Real(c.C) * scale + std::sqrt(e_tol));
    }
  });
}

#endif  // CAPSTEP_HAVE_RAPIDCHECK
