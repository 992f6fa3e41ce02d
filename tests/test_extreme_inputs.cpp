// Extreme finite inputs for every public function of lipm, capture_step and curves: outputs stay
// finite and the status is one the function documents. Plus the large-T^ balance (ratio form of
// 3.22 and the crossing at T^) against long-double evaluations of the direct forms, and the
// velocity apex's stated sign rule. Float and double throughout.
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>

#include <catch2/catch.hpp>

#include <capstep/capture_step/balance.hpp>
#include <capstep/capture_step/capturability.hpp>
#include <capstep/capture_step/controller.hpp>
#include <capstep/capture_step/observer.hpp>
#include <capstep/capture_step/params.hpp>
#include <capstep/capture_step/reference.hpp>
#include <capstep/curves.hpp>
#include <capstep/lipm.hpp>

#include "generators.hpp"

using namespace capstep;
using namespace capstep::capture_step;

namespace {

using Real = long double;

#ifdef CAPSTEP_HAVE_RAPIDCHECK
/// Any finite Scalar, weighted toward the extremes: 0, +-max, +-lowest normal, +-denorm_min,
/// +-m 10^k over the whole exponent range, and walking-sized values.
template <typename S>
rc::Gen<S> extreme() {
  return rc::gen::exec([] {
    using L = std::numeric_limits<S>;
    const S sign = *rc::gen::element(S(-1), S(1));
    switch (*rc::gen::inRange(0, 6)) {
      case 0: return sign * *rc::gen::element(S(0), L::max(), L::min(), L::denorm_min(), S(1));
      case 1: return *capstep_test::gen_real<S>(-1.0, 1.0);
      default: {
        const int lo = L::min_exponent10 - L::digits10, hi = L::max_exponent10;
        const int k = *rc::gen::inRange(lo, hi + 1);
        const Real m = Real(*capstep_test::gen_real<double>(1.0, 10.0));
        const Real v = m * std::pow(Real(10), Real(k));
        return sign * (v > Real(L::max()) ? L::max() : S(v));
      }
    }
  });
}

/// The same, but > 0 (a time, C, a height, a limit).
template <typename S>
rc::Gen<S> extreme_positive() {
  return rc::gen::map(extreme<S>(), [](S x) {
    const S a = std::fabs(x);
    return a > S(0) ? a : std::numeric_limits<S>::denorm_min();
  });
}

template <typename S>
Eigen::Matrix<S, 2, 1> extreme_vec() {
  return Eigen::Matrix<S, 2, 1>(*extreme<S>(), *extreme<S>());
}

template <typename S>
lipm::PlanarState<S> extreme_state() {
  return {extreme_vec<S>(), extreme_vec<S>()};
}
#endif  // CAPSTEP_HAVE_RAPIDCHECK

bool one_of(Status s, std::initializer_list<Status> allowed) {
  for (Status a : allowed) {
    if (s == a) return true;
  }
  return false;
}

template <typename S>
bool finite(const lipm::PlanarState<S>& s) {
  return s.position.allFinite() && s.velocity.allFinite();
}

template <typename S>
bool finite(const lipm::Crossing<S>& c) {
  return capstep::detail::all_finite(c.time, c.position, c.velocity);
}

template <typename S>
bool finite(const Viability<S>& v) {
  return capstep::detail::all_finite(v.margin, v.time_window);
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
/// Limits with each field, at random, the default or an extreme value of either sign.
template <typename S>
Limits<S> extreme_limits() {
  Limits<S> L;
  for (S* field :
       {&L.com_height, &L.max_velocity_x, &L.max_velocity_y, &L.lateral_offset, &L.apex_offset, &L.zmp_x_max,
        &L.zmp_y_max, &L.step_x_max, &L.step_y_min, &L.step_y_max, &L.gravity, &L.min_step_time}) {
    if (*rc::gen::inRange(0, 4) == 0) *field = *extreme<S>();
  }
  L.adjust_step_timing = *rc::gen::arbitrary<bool>();
  L.speed_relation = *rc::gen::element(SpeedRelation::corrected, SpeedRelation::thesis);
  return L;
}
#endif  // CAPSTEP_HAVE_RAPIDCHECK

template <typename S>
bool finite(const Params<S>& p) {
  return capstep::detail::all_finite(p.C, p.alpha, p.delta, p.omega, p.sigma, p.tau, p.tau_omega);
}

template <typename S>
bool finite(const Reference<S>& r) {
  return finite(r.exchange) && r.footstep.allFinite() &&
         capstep::detail::all_finite(r.half_step_time, r.apex_velocity_x, r.command.vx, r.command.vy);
}

/// 0 when finite, inside the foot's ZMP and the step limits, with a status balance() documents;
/// else the number of the first check that fails (shown by RC_ASSERT's expansion).
template <typename S>
int balance_defect(const Params<S>& p, S lambda, const Balance<S>& b) {
  const Limits<S>& L = p.limits;
  const bool checks[] = {b.zmp.allFinite(),
                         std::isfinite(b.remaining_time),
                         b.remaining_time >= S(0),
                         finite(b.end_of_step),
                         b.footstep_from_com.allFinite(),
                         b.footstep.allFinite(),
                         finite(b.viability),
                         std::fabs(b.zmp.x()) <= L.zmp_x_max,
                         std::fabs(b.zmp.y()) <= L.zmp_y_max,
                         std::fabs(b.footstep.x()) <= L.step_x_max,
                         lambda * b.footstep.y() >= L.step_y_min,
                         lambda * b.footstep.y() <= L.step_y_max,
                         one_of(b.status, {Status::ok, Status::step_overdue, Status::never_reached,
                                           Status::not_capturable, Status::overflow})};
  for (int i = 0; i < int(sizeof(checks) / sizeof(checks[0])); ++i) {
    if (!checks[i]) return i + 1;
  }
  return 0;
}

template <typename S>
bool finite(const ControllerOutput<S>& o) {
  return o.zmp.allFinite() && o.footstep.allFinite() && std::isfinite(o.remaining_time) &&
         finite(o.end_of_step) && finite(o.com_estimate) && o.phase >= S(0) && o.phase <= S(1) &&
         (o.support == Side::left || o.support == Side::right) && o.last_step.allFinite() &&
         std::isfinite(o.last_step_yaw) && finite(o.viability) &&
         one_of(o.status, {Status::ok, Status::step_overdue, Status::never_reached, Status::not_capturable,
                           Status::overflow, Status::invalid_input});
}

template <typename S>
bool finite(const curves::CurveSample<S>& c) {
  return capstep::detail::all_finite(c.value, c.first_derivative, c.second_derivative) &&
         one_of(c.status, {Status::ok, Status::invalid_parameter});
}

/// Params and the reference of a gait standing still (V = 0) on a step with support side lambda.
template <typename S>
struct Gait {
  Params<S> params;
  Reference<S> reference;
};

template <typename S>
Gait<S> standing_gait(const Params<S>& p = make_params<S>(), S lambda = S(1)) {
  return {p, reference(p, Command<S>{S(0), S(0)}, support_from_swing_sign(lambda))};
}

}  // namespace

TEMPLATE_TEST_CASE("extreme inputs: cosh_sinh saturates explicitly, tanh_sech never does", "[extreme][lipm]",
                   float, double) {
  using S = TestType;
  using L = std::numeric_limits<S>;
  const S log_max = std::log(L::max());
  for (S x : {S(1e6), S(-1e6), L::max(), -L::max(), log_max + S(1), -(log_max + S(1))}) {
    CAPTURE(x);
    const auto h = lipm::detail::cosh_sinh(x);
    CHECK(h.saturated);
    CHECK(h.cosh == L::max());
    CHECK(h.sinh == (x < 0 ? -L::max() : L::max()));
    const auto r = lipm::detail::tanh_sech(x);
    CHECK(r.tanh == (x < 0 ? S(-1) : S(1)));
    CHECK(r.sech >= S(0));  // 2 e^{-|x|}: denormal or 0 here
    CHECK(Real(r.sech) <= 2.001L * std::exp(-std::fabs(Real(x))));
  }
  // Between log(max) and log(2 max) e^{|x|} overflows but cosh does not: the true value.
  const S x = log_max + S(0.5);
  const auto h = lipm::detail::cosh_sinh(x);
  CHECK_FALSE(h.saturated);
  CHECK(std::isfinite(h.cosh));
  // e^{x - ln 2}: the rounding of x - ln 2 (half an ulp of x) and of exp.
  const double rel = 2 * double(L::epsilon()) * double(x) + 4 * double(L::epsilon());
  CHECK(double(Real(h.cosh) / std::cosh(Real(x))) == Approx(1.0).epsilon(rel));
  CHECK(h.sinh == h.cosh);
  // |C t| up to 1e6 through propagate: overflow, the input state, never a NaN.
  const S C = lipm::pendulum_constant(S(0.25)).C;
  const lipm::PendulumState<S> s{S(0.02), S(0.3)};
  for (S Ct : {S(100), S(709), S(710), S(1e4), S(1e6)}) {
    CAPTURE(Ct);
    for (S sign : {S(1), S(-1)}) {
      const auto out = lipm::propagate(C, s, S(0), sign * Ct / C);
      CHECK(std::isfinite(out.state.position));
      CHECK(std::isfinite(out.state.velocity));
      CHECK(one_of(out.status, {Status::ok, Status::overflow}));
      if (Ct > S(2) * log_max) CHECK(out.status == Status::overflow);
    }
  }
}

TEMPLATE_TEST_CASE("lipm orbital_energy: x - z beyond the Scalar's range, against long double",
                   "[extreme][lipm][oracle]", float, double) {
  using S = TestType;
  const S big = std::numeric_limits<S>::max();
  struct Case {
    S C, x, v, z;
  };
  // x - z overflows. C (x - z) of a few thousand: E in range (first two); E itself beyond the
  // range (last three, saturated).
  const S small_C = S(1e3) / big;
  for (const Case& k :
       {Case{small_C, big, S(0), -big}, Case{small_C, -big, S(3), big}, Case{small_C, big / 2, big / 4, -big},
        Case{S(1), big, S(0), -big}, Case{std::numeric_limits<S>::denorm_min(), -big, -big, big}}) {
    CAPTURE(k.C, k.x, k.v, k.z);
    const Real u = Real(k.x) - Real(k.z), v = Real(k.v), C = Real(k.C);
    const Real exact = (v * v - C * C * u * u) / 2;
    const S e = lipm::orbital_energy(k.C, lipm::PendulumState<S>{k.x, k.v}, k.z);
    REQUIRE(std::isfinite(e));
    if (std::fabs(exact) > Real(big)) {
      CHECK(e == (exact > 0 ? big : -big));  // saturated
    } else {
      CHECK(double(Real(e) / exact) == Approx(1.0).epsilon(8 * double(std::numeric_limits<S>::epsilon())));
    }
  }
}

TEMPLATE_TEST_CASE(
    "reference: an apex speed sigma V_x beyond the Scalar's range is clamped to the "
    "step limit, not NaN",
    "[extreme][capture_step][reference]", float, double) {
  using S = TestType;
  for (SpeedRelation relation : {SpeedRelation::thesis, SpeedRelation::corrected}) {
    CAPTURE(int(relation));
    Limits<S> L;
    L.speed_relation = relation;
    // sigma V_x^max ~ 0.8 (1.5)^2 max(): overflows (3.18) unless formed as sigma (V_x / V_x^max).
    L.max_velocity_x = S(1.5) * std::sqrt(std::numeric_limits<S>::max());
    const Params<S> huge = make_params(L);
    REQUIRE(huge.status == Status::ok);
    L.max_velocity_x = S(10);  // also far beyond what the step limit allows
    const Params<S> fast = make_params(L);
    REQUIRE(fast.status == Status::ok);
    for (S lambda : {S(1), S(-1)}) {
      const Reference<S> a =
          reference(huge, Command<S>{huge.limits.max_velocity_x, S(0)}, support_from_swing_sign(lambda));
      const Reference<S> b = reference(fast, Command<S>{S(10), S(0)}, support_from_swing_sign(lambda));
      CAPTURE(lambda, a.apex_velocity_x, b.apex_velocity_x);
      REQUIRE(finite(a));
      CHECK(a.status == Status::ok);
      CHECK(a.command_clamped);
      CHECK(b.command_clamped);
      // Both at the step limit: the same apex speed and exchange state, a step of step_x_max.
      CHECK(a.apex_velocity_x == b.apex_velocity_x);
      CHECK(a.apex_velocity_x > S(0));
      CHECK(a.exchange.position == b.exchange.position);
      CHECK(a.exchange.velocity == b.exchange.velocity);
      CHECK(double(a.footstep.x()) == Approx(double(L.step_x_max)).epsilon(1e-5));
    }
  }
}

TEMPLATE_TEST_CASE("balance: a nominal time of minutes gives the limit T^ -> inf, not NaN",
                   "[extreme][capture_step][balance]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 2, 1>;
  const auto [p, ref] = standing_gait<S>();
  // Falling toward the support side: under the inner ZMP limit it still never reaches s_y, so
  // the exchange is forced, for T^ = 100 s as for 120 s (the cosh(C T^) of the latter overflows).
  const lipm::PlanarState<S> falling{V(S(0), S(-0.01)), V(S(0), S(-0.1))};
  const Balance<S> at100 = balance(p, ref, falling, S(100), Side::right);
  for (S Th : {S(113), S(113.5), S(114), S(120), S(3600), S(1e30), std::numeric_limits<S>::max()}) {
    CAPTURE(Th);
    const Balance<S> b = balance(p, ref, falling, Th, Side::right);
    CHECK(b.status == Status::never_reached);
    CHECK(b.zmp.allFinite());
    CHECK(b.zmp.y() == -p.limits.zmp_y_max);
    CHECK(b.zmp.y() == at100.zmp.y());
    CHECK(b.remaining_time == S(0));
    CHECK(b.footstep == at100.footstep);
  }
}

TEMPLATE_TEST_CASE("balance: Z_y and T are continuous in T^ between 113 s and 114 s",
                   "[extreme][capture_step][balance]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 2, 1>;
  const auto [p, ref] = standing_gait<S>();
  const S xi_limit = p.limits.zmp_y_max;
  // Outward beyond the outer limit (Z_y = +limit), inside the limits (Z_y -> capture point),
  // falling inward (forced), and fast outward.
  const lipm::PlanarState<S> states[] = {{V(S(0), S(0.01)), V(S(0), S(0.1))},
                                         {V(S(0), S(0.02)), V(S(0), S(-0.05))},
                                         {V(S(0), S(-0.01)), V(S(0), S(-0.1))},
                                         {V(S(0), S(0)), V(S(0), S(0.2))}};
  for (const auto& c : states) {
    CAPTURE(c.position.y(), c.velocity.y());
    const Balance<S> first = balance(p, ref, c, S(113), Side::right);
    // T^ -> inf: Z_y tends to the lateral capture point, clamped to the foot.
    const S xi = lipm::capture_point(p.C, c).y();
    CHECK(Real(first.zmp.y()) ==
          Approx(double(capstep::detail::clamp(xi, -xi_limit, xi_limit))).margin(1e-6));
    for (int i = 0; i <= 100; ++i) {
      const S Th = S(113) + S(i) / S(100);
      CAPTURE(Th);
      const Balance<S> b = balance(p, ref, c, Th, Side::right);
      CHECK(b.status == first.status);
      CHECK(std::fabs(b.zmp.y() - first.zmp.y()) <= S(1e-6));
      CHECK(std::fabs(b.remaining_time - first.remaining_time) <= S(1e-4));
    }
  }
}

TEMPLATE_TEST_CASE("observer: the overflow-free gain equals the direct form and stays finite",
                   "[extreme][capture_step][observer][oracle]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 2, 1>;
  const S C = lipm::pendulum_constant(S(0.25)).C;
  const S w = S(60);
  for (S dt : {S(1e-4), S(1e-3), S(0.01), S(0.1), S(1), S(200), S(1e5), std::numeric_limits<S>::max()}) {
    CAPTURE(dt);
    MotionObserver<S> obs(w);
    obs.reset({V(S(0), S(0)), V(S(0), S(0))});
    obs.predict(C, V(S(0), S(0)), dt);  // at rest on the ZMP: the prediction stays at 0
    REQUIRE(obs.correct(V(S(1e-3), S(0))) == Status::ok);
    const Real x = Real(C) * Real(dt), r = std::exp(-Real(w) * Real(dt));
    // k2 = (r^2 Phi11 + Phi22 - 2 r) / Phi12 (observer.hpp), Phi from cosh/sinh in long double;
    // beyond long double's cosh range its limit C (1 + r^2).
    const Real k2 = x < 11000 ? (r * r * std::cosh(x) + std::cosh(x) - 2 * r) / (std::sinh(x) / Real(C))
                              : Real(C) * (1 + r * r);
    // The library's form has no cancellation: a few roundings of each of its two terms.
    const double rel = 64 * double(std::numeric_limits<S>::epsilon());
    CHECK(std::isfinite(obs.state().velocity.x()));
    CHECK(Real(obs.state().velocity.x()) == Approx(double(k2 * Real(1e-3))).epsilon(rel));
    CHECK(Real(obs.state().position.x()) == Approx(double((1 - r * r) * Real(1e-3))).epsilon(rel));
  }
}

TEMPLATE_TEST_CASE("capturability: the bounds in e^{-Ct} equal the direct forms and stay finite",
                   "[extreme][capture_step][capturability][oracle]", float, double) {
  using S = TestType;
  for (S t_min : {S(1e-6), S(0.05), S(0.2), S(1), S(20), S(1e4), std::numeric_limits<S>::max()}) {
    CAPTURE(t_min);
    Limits<S> L;
    L.min_step_time = t_min;
    const Params<S> p = make_params(L);
    REQUIRE(p.status == Status::ok);
    const CapturableBounds<S> b = capturable_bounds(p);
    CHECK(capstep::detail::all_finite(b.sagittal, b.toward_swing, b.toward_support));
    const Real x = Real(p.C) * Real(t_min);
    if (x > 11000) {  // e^x beyond long double: the limits z + 0
      CHECK(b.sagittal == L.zmp_x_max);
      CHECK(b.toward_swing == L.zmp_y_max);
      CHECK(b.toward_support == L.zmp_y_max);
      continue;
    }
    // The direct forms of the file comment, in long double.
    const Real E = std::exp(x), zx = Real(L.zmp_x_max), zy = Real(L.zmp_y_max);
    const Real sag = zx + Real(L.step_x_max) / (E - 1);
    const Real a = zy + (E * Real(L.step_y_max) - Real(L.step_y_min)) / ((E - 1) * (E + 1));
    const Real bb = zy + (a - Real(L.step_y_min) - zy) / E;
    const double rel = 1e3 * double(std::numeric_limits<S>::epsilon());
    CHECK(Real(b.sagittal) == Approx(double(sag)).epsilon(rel));
    CHECK(Real(b.toward_swing) == Approx(double(a)).epsilon(rel));
    CHECK(Real(b.toward_support) == Approx(double(bb)).epsilon(rel));
  }
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
// Properties (RapidCheck): skipped in a build without it (tests/support/CMakeLists.txt).

TEMPLATE_TEST_CASE(
    "extreme inputs: every lipm function keeps finite outputs and a documented "
    "status",
    "[extreme][lipm]", float, double) {
  using S = TestType;
  rc::prop("lipm", [] {
    // C from an extreme pendulum, or any finite value (also <= 0).
    const auto pc = lipm::pendulum_constant(*extreme<S>(), *extreme<S>());
    RC_ASSERT(std::isfinite(pc.C));
    RC_ASSERT(one_of(pc.status, {Status::ok, Status::invalid_parameter}));
    RC_ASSERT(pc.C > S(0));
    const S C = *rc::gen::arbitrary<bool>() ? pc.C : *extreme<S>();
    const lipm::PendulumState<S> s{*extreme<S>(), *extreme<S>()};
    const S zmp = *extreme<S>(), dt = *extreme<S>(), target = *extreme<S>();

    const auto p1 = lipm::propagate(C, s, zmp, dt);
    RC_ASSERT(capstep::detail::all_finite(p1.state.position, p1.state.velocity));
    RC_ASSERT(one_of(p1.status, {Status::ok, Status::invalid_parameter, Status::overflow}));
    const lipm::PlanarState<S> planar = extreme_state<S>();
    const Eigen::Matrix<S, 2, 1> planar_zmp = extreme_vec<S>();
    const auto p2 = lipm::propagate(C, planar, planar_zmp, dt);
    RC_ASSERT(finite(p2.state));
    RC_ASSERT(one_of(p2.status, {Status::ok, Status::invalid_parameter, Status::overflow}));
    // Through a PropagationCache, first filled then hit: the same result bit for bit.
    lipm::PropagationCache<S> cache;
    for (int pass = 0; pass < 2; ++pass) {
      const auto p3 = lipm::propagate(C, planar, planar_zmp, dt, &cache);
      RC_ASSERT(p3.status == p2.status);
      RC_ASSERT(p3.state.position == p2.state.position);
      RC_ASSERT(p3.state.velocity == p2.state.velocity);
    }

    const std::initializer_list<Status> inverse_status = {Status::ok, Status::never_reached,
                                                          Status::invalid_parameter, Status::overflow};
    for (const lipm::Crossings<S>& roots :
         {lipm::time_to_position(C, s, zmp, target), lipm::time_to_velocity(C, s, zmp, target)}) {
      RC_ASSERT(finite(roots.root[0]));
      RC_ASSERT(finite(roots.root[1]));
      RC_ASSERT(one_of(roots.status, inverse_status));
      RC_ASSERT((roots.status == Status::ok) == roots.root[0].exists);
      for (lipm::CrossingDirection d :
           {lipm::CrossingDirection::any, lipm::CrossingDirection::velocity_positive,
            lipm::CrossingDirection::velocity_negative, lipm::CrossingDirection::position_positive,
            lipm::CrossingDirection::position_negative}) {
        const auto e = lipm::earliest_crossing(roots, d, *extreme<S>());
        RC_ASSERT(finite(e.crossing));
        RC_ASSERT(one_of(e.status, inverse_status));
        RC_ASSERT(e.status != Status::ok || e.crossing.time >= S(0));
      }
    }
    for (const lipm::EarliestCrossing<S>& apex :
         {lipm::velocity_apex(C, s, zmp), lipm::position_apex(C, s, zmp)}) {
      RC_ASSERT(finite(apex.crossing));
      RC_ASSERT(one_of(apex.status, inverse_status));
    }
    RC_ASSERT(std::isfinite(lipm::orbital_energy(C, s, zmp)));
    RC_ASSERT(std::isfinite(lipm::capture_point(C, s)));
    RC_ASSERT(lipm::capture_point(C, planar).allFinite());
    RC_ASSERT(std::isfinite(lipm::capture_point_velocity(C, s, zmp)));
  });
}

TEMPLATE_TEST_CASE(
    "extreme inputs: params, reference, balance, viability and capturability stay "
    "finite",
    "[extreme][capture_step]", float, double) {
  using S = TestType;
  rc::prop("capture_step", [] {
    const Params<S> p = make_params(extreme_limits<S>());
    RC_ASSERT(finite(p));
    RC_ASSERT(one_of(p.status, {Status::ok, Status::invalid_parameter, Status::not_converged}));
    RC_ASSERT(p.C > S(0));
    const S side = *extreme<S>();
    const S lambda = capstep::detail::sign_nonzero(side);
    const Reference<S> ref =
        reference(p, Command<S>{*extreme<S>(), *extreme<S>()}, support_from_swing_sign(side));
    RC_ASSERT(finite(ref));
    RC_ASSERT(one_of(ref.status, {Status::ok, Status::not_converged}));

    const lipm::PlanarState<S> com = extreme_state<S>();
    const S T_nominal = *extreme<S>(), earliest = *extreme<S>();
    FootstepJacobian<S> J;
    TimeJacobian<S> JT;
    const Balance<S> b = balance(p, ref, com, T_nominal, support_from_swing_sign(side), earliest, &J, &JT);
    RC_ASSERT(balance_defect(p, lambda, b) == 0);
    RC_ASSERT(J.allFinite());
    RC_ASSERT(JT.allFinite());
    RC_ASSERT(balance_defect(p, lambda, balance(p, ref, com, T_nominal, support_from_swing_sign(side))) == 0);

    RC_ASSERT(finite(viability(p, com, support_from_swing_sign(side))));
    const CapturableBounds<S> cb = capturable_bounds(p, earliest);
    RC_ASSERT(capstep::detail::all_finite(cb.sagittal, cb.toward_swing, cb.toward_support));
    const CapturableBounds<S> cb0 = capturable_bounds(p);
    RC_ASSERT(capstep::detail::all_finite(cb0.sagittal, cb0.toward_swing, cb0.toward_support));
    const Capturability<S> cap = capturability(p, com, support_from_swing_sign(side), earliest);
    RC_ASSERT(capstep::detail::all_finite(cap.margin_x, cap.margin_y));
  });
}

TEMPLATE_TEST_CASE("extreme inputs: observer and controller stay finite over random call sequences",
                   "[extreme][capture_step]", float, double) {
  using S = TestType;
  rc::prop("observer", [] {
    MotionObserver<S> obs(*extreme<S>());
    RC_ASSERT(std::isfinite(obs.bandwidth()));
    obs.reset(extreme_state<S>());
    for (int i = 0; i < 8; ++i) {
      switch (*rc::gen::inRange(0, 7)) {
        case 0: obs.predict(*extreme<S>(), extreme_vec<S>(), *extreme<S>()); break;
        case 1: obs.predict_with_acceleration(extreme_vec<S>(), *extreme<S>()); break;
        case 2: obs.shift_origin(extreme_vec<S>()); break;
        case 3: RC_ASSERT(one_of(obs.correct(extreme_vec<S>()), {Status::ok, Status::overflow})); break;
        case 4: obs.turn_frame(*extreme<S>()); break;
        case 5:
          RC_ASSERT(one_of(obs.blend_position(extreme_vec<S>(), *extreme<S>()),
                           {Status::ok, Status::invalid_input, Status::overflow}));
          break;
        default: obs.set_measured(extreme_state<S>()); break;
      }
      RC_ASSERT(finite(obs.state()));
    }
  });
  rc::prop("controller", [] {
    const Params<S> p = make_params(extreme_limits<S>());
    ControllerConfig<S> cfg;
    cfg.balance = *rc::gen::arbitrary<bool>();
    cfg.observer_bandwidth = *extreme<S>();
    cfg.blend_position = *rc::gen::arbitrary<bool>();
    cfg.position_weight = *extreme<S>();
    Controller<S> ctl(p, cfg);
    RC_ASSERT(finite(ctl.reset(support_from_swing_sign(*extreme<S>()), extreme_state<S>(),
                               Command<S>{*extreme<S>(), *extreme<S>(), *extreme<S>()}, *extreme<S>(),
                               *extreme<S>())));
    for (int i = 0; i < 6; ++i) {
      Measurement<S> m;
      m.com_position = extreme_vec<S>();
      m.com_velocity = extreme_vec<S>();
      m.com_acceleration = extreme_vec<S>();
      m.com_in_swing_foot = extreme_vec<S>();
      m.has_velocity = *rc::gen::arbitrary<bool>();
      m.has_acceleration = *rc::gen::arbitrary<bool>();
      m.has_swing_foot = *rc::gen::arbitrary<bool>();
      ctl.set_footstep_yaw(*extreme<S>());
      const ControllerOutput<S> out =
          ctl.update(*extreme<S>(), m, Command<S>{*extreme<S>(), *extreme<S>(), *extreme<S>()});
      RC_ASSERT(finite(out));
      RC_ASSERT(std::isfinite(ctl.remaining_nominal_time()));
      RC_ASSERT(finite(ctl.current_reference()));
      RC_ASSERT(ctl.support() == Side::left || ctl.support() == Side::right);
      RC_ASSERT(finite(ctl.params()));
    }
  });
}

TEMPLATE_TEST_CASE("extreme inputs: every curve stays finite", "[extreme][curves]", float, double) {
  using S = TestType;
  rc::prop("curves", [] {
    const S phase = *extreme<S>(), a = *extreme<S>(), b = *extreme<S>();
    RC_ASSERT(finite(curves::smoothstep(phase)));
    RC_ASSERT(finite(curves::quintic(phase)));
    RC_ASSERT(finite(curves::linear_sine_blend(phase, a)));
    RC_ASSERT(finite(curves::sagittal(phase, a)));
    RC_ASSERT(finite(curves::sagittal(phase)));
    RC_ASSERT(finite(curves::lateral(phase)));
    RC_ASSERT(finite(curves::lift(phase)));
    RC_ASSERT(finite(curves::push_lift(phase, a, b)));
    RC_ASSERT(finite(curves::push_lift(phase, a)));
    const S touchdown = curves::push_lift_touchdown<S>(a);  // a phase, for any warp
    RC_ASSERT(touchdown >= S(0) && touchdown <= S(1));
  });
}

TEMPLATE_TEST_CASE(
    "balance: the ratio form of 3.22 and the crossing at T^ agree with the direct "
    "forms in long double",
    "[extreme][capture_step][balance][oracle]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 2, 1>;
  Limits<S> L;
  L.adjust_step_timing = false;  // T = T^ (capped) is the claim; no footstep-limit timing
  const Params<S> p = make_params(L);
  rc::prop("ratio form", [&p] {
    const S lambda = *rc::gen::element(S(-1), S(1));
    const Reference<S> ref = standing_gait(p, lambda).reference;
    // Capture point within the foot, so that Z_y (-> it for large T^) is mostly unclamped.
    const S y0 = lambda * *capstep_test::gen_real<S>(-0.01, 0.04);
    const S xi = lambda * *capstep_test::gen_real<S>(-0.012, 0.012);
    const lipm::PlanarState<S> c{V(S(0), y0), V(S(0), p.C * (xi - y0))};
    // C T^ up to 2000: cosh(C T^) fits in long double (not in double beyond 709.8).
    const S Th = std::pow(S(10), *capstep_test::gen_real<S>(0.5, std::log10(2000.0))) / p.C;
    const Balance<S> b = balance(p, ref, c, Th, support_from_swing_sign(lambda));
    RC_ASSERT(b.zmp.allFinite());
    const Real x = Real(p.C) * Real(Th), ch = std::cosh(x), sh = std::sinh(x);
    const Real cy = Real(c.position.y()), wy = Real(c.velocity.y()) / Real(p.C);
    const Real sy = Real(ref.exchange.position.y());
    const Real Z = (cy * ch + wy * sh - sy) / (ch - 1);  // 3.22 corrected, direct form
    RC_PRE(std::fabs(Z) < Real(p.limits.zmp_y_max) * Real(0.999));
    // Unclamped: the CoM under Z crosses s_y at T^ with y'(T^) = C ((c - Z) sh + w ch).
    const Real v = Real(p.C) * ((cy - Z) * sh + wy * ch);
    RC_PRE(Real(lambda) * v > Real(0.01));  // outward at T^: the balance keeps Z
    const Real tol = 64 * Real(std::numeric_limits<S>::epsilon()) *
                     (std::fabs(cy) + std::fabs(wy) + std::fabs(sy)) / (1 - 1 / ch);
    RC_ASSERT(!b.zmp_y_clamped);
    RC_ASSERT(std::fabs(Real(b.zmp.y()) - Z) <= tol);
    const S T_cap = S(30) / p.C;
    RC_ASSERT(b.remaining_time == (Th < T_cap ? Th : T_cap));
  });
}

TEMPLATE_TEST_CASE(
    "lipm velocity_apex: exists exactly for orbital energy < 0: ahead while moving "
    "toward the ZMP and behind while moving away",
    "[lipm][apex]", float, double) {
  using S = TestType;
  rc::prop("apex sign rule", [] {
    const S C = lipm::pendulum_constant(*capstep_test::gen_real<S>(0.1, 1.0)).C;
    const lipm::PendulumState<S> s{*capstep_test::gen_real<S>(-0.1, 0.1),
                                   *capstep_test::gen_real<S>(-0.6, 0.6)};
    const S zmp = *capstep_test::gen_real<S>(-0.05, 0.05);
    const Real u = Real(s.position) - Real(zmp), v = Real(s.velocity);
    const Real energy = (v * v - Real(C) * Real(C) * u * u) / 2;  // long double, own formula
    const Real scale = std::fabs(u) * Real(C) + std::fabs(v);
    const Real tol = 64 * Real(std::numeric_limits<S>::epsilon()) * scale * scale;
    RC_PRE(std::fabs(energy) > tol);
    const auto apex = lipm::velocity_apex(C, s, zmp);
    RC_ASSERT((apex.status == Status::ok) == (energy < 0));
    if (energy > 0) return;
    RC_PRE(s.velocity != S(0));
    const bool toward = u * v < 0;
    RC_ASSERT((apex.crossing.time > S(0)) == toward);
    RC_ASSERT((apex.crossing.time < S(0)) == !toward);
    // The apex is where the orbit turns: |x - z| = sqrt(-2E)/C, on the CoM's side.
    RC_ASSERT(std::fabs(Real(apex.crossing.position) - Real(zmp) -
                        (u > 0 ? 1 : -1) * std::sqrt(-2 * energy) / Real(C)) <=
              1e3 * Real(std::numeric_limits<S>::epsilon()) * (std::fabs(u) + std::fabs(v) / Real(C)) +
                  std::sqrt(tol) / Real(C));
  });
}

// capstep::detail::all_finite (scalar.hpp), used by every finiteness check of the library,
// against Eigen's allFinite() as the oracle: matrices of extreme finite values with an infinity
// or NaN injected at a random coefficient, scalars mixed in.
TEMPLATE_TEST_CASE("extreme inputs: all_finite agrees with Eigen's allFinite", "[extreme][scalar]", float,
                   double) {
  using S = TestType;
  rc::prop("all_finite", [] {
    using L = std::numeric_limits<S>;
    Eigen::Matrix<S, 3, 4> m;
    for (int k = 0; k < m.size(); ++k) m(k) = *extreme<S>();
    const int injected = *rc::gen::inRange(-1, static_cast<int>(m.size()));  // -1: none
    if (injected >= 0) m(injected) = *rc::gen::element(L::infinity(), -L::infinity(), L::quiet_NaN());
    const S scalar = *extreme<S>();
    RC_ASSERT(capstep::detail::all_finite(m) == m.allFinite());
    RC_ASSERT(capstep::detail::all_finite(m.col(1)) == m.col(1).allFinite());
    RC_ASSERT(capstep::detail::all_finite(m.template topRows<2>()) == m.template topRows<2>().allFinite());
    RC_ASSERT(capstep::detail::all_finite(scalar, m, Eigen::Matrix<S, 2, 1>(scalar, S(0))) == m.allFinite());
    const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> dynamic = m;
    RC_ASSERT(capstep::detail::all_finite(dynamic) == (injected < 0));
  });
}

#endif  // CAPSTEP_HAVE_RAPIDCHECK
