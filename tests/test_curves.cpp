// Interpolation curves (thesis 4.4-4.6): every curve against its documented boundary values and
// range, central finite differences of its value and first derivative, continuity across its
// internal branch points, symmetry, monotonicity, the thesis' own formulation evaluated in long
// double, clamping, NaN handling, invalid parameters and allocations. Float and double.
//
// Finite-difference tolerances are derived, not tuned. For a central difference with step h of a
// function evaluated with absolute rounding error <= R:
//     |(f(p+h) - f(p-h)) / 2h - f'(p)| <= M3 h^2 / 6 + R / h          (M3 >= |f'''|)
// minimised at h = cbrt(3 R / M3). When f is only C^2 with a piecewise bounded f''' (the push
// curve's quintic weight blend), the difference of the first derivative obeys
//     |(f'(p+h) - f'(p-h)) / 2h - f''(p)| <= M3 h / 2 + R / h,   h = sqrt(2 R / M3).
// R = 16 eps S, where S bounds the largest intermediate term of the evaluation: each value is a
// handful (< 10) of rounded operations plus sin/cos within 1-2 ulp. The tolerance adds the
// closed form's own rounding (16 eps S') and the shift of the rounded stencil's centre (<= eps).
#include <array>
#include <capstep/capstep.hpp>
#include <capstep/curves.hpp>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>

#include "alloc_counter.hpp"
#include "generators.hpp"
#include "random.hpp"

// From curves_float_only.cpp (compiled with -Wdouble-promotion -Wconversion).
float curves_float_only_sum(float phase, float parameter) noexcept;
double curves_double_sum(double phase, double parameter) noexcept;

// Checks inside hot loops: CAPTURE only on failure (Catch's CAPTURE formats on every pass).
#define CURVE_REQUIRE(condition, ...) \
  do {                                \
    if (!(condition)) {               \
      CAPTURE(__VA_ARGS__);           \
      REQUIRE(condition);             \
    }                                 \
  } while (false)

namespace {

namespace cv = capstep::curves;
using capstep::Status;
using LD = long double;

constexpr LD kPi = 3.141592653589793238462643383279502884L;

/// The push curve's constants, computed here independently of the header's literals.
struct PushReference {
  LD theta = LD(1.7) * kPi;
  LD kappa = -std::sin(LD(1.7) * kPi);
  LD s_peak = std::acos(-kappa / theta) / theta;                          // h'(s) = 0, h'' < 0
  LD s_trough = (2 * kPi - std::acos(-kappa / theta)) / theta;            // h'(s) = 0, h'' > 0
  LD h(LD s) const { return std::sin(theta * s) - s * std::sin(theta); }  // the thesis' form
  LD h_max() const { return h(s_peak); }
  LD natural_depth() const { return -h(s_trough) / h_max(); }
};
const PushReference kPush{};

/// Phase at which the warped argument s = p + k p (1 - p) equals s.
LD unwarp(LD s, LD k) {
  if (std::fabs(k) < LD(1e-12)) return s;
  return ((1 + k) - std::sqrt((1 + k) * (1 + k) - 4 * k * s)) / (2 * k);
}

struct Boundary {
  LD f0, f1, d0, d1, dd0, dd1;  // f, f', f'' at phase 0 and 1, as the doc comments state them
};

enum class Symmetry { none, point, mirror };  // point: f(1-p) = 1 - f(p); mirror: f(1-p) = f(p)

/// S0, S1, S2: largest intermediate term of value / first / second derivative (rounding scale).
/// M1..M4: bounds of |f'| .. |f''''| over phase and valid parameters; c3: f is C^3.
struct Bounds {
  LD S0, S1, S2, M1, M2, M3, M4;
  bool c3;
};

template <typename S>
struct Case {
  const char* name;
  cv::CurveSample<S> (*eval)(S phase, S a, S b);
  int parameters;
  LD a_lo, a_hi, a_fallback, b_lo, b_hi, b_fallback;
  LD (*range_lo)(LD a, LD b);
  LD (*range_hi)(LD a, LD b);
  Boundary (*boundary)(LD a, LD b);
  Symmetry symmetry;
  bool monotone;
  Bounds bounds;
};

LD zero(LD, LD) { return 0; }
LD one(LD, LD) { return 1; }

template <typename S>
std::array<Case<S>, 7> cases() {
  // The header's own float/double bounds, so clamping to them can be compared exactly.
  const LD r_max = LD(cv::detail::pi<S> / (cv::detail::pi<S> - S(2)));
  const LD pi2 = kPi * kPi, pi3 = pi2 * kPi, pi4 = pi3 * kPi;
  return {{
      {"smoothstep",
       [](S p, S, S) { return cv::smoothstep(p); },
       0,
       0,
       0,
       0,
       0,
       0,
       0,
       zero,
       one,
       [](LD, LD) { return Boundary{0, 1, 0, 0, 6, -6}; },
       Symmetry::point,
       true,
       {1, 1.5L, 6, 1.5L, 6, 12, 0, true}},
      {"quintic",
       [](S p, S, S) { return cv::quintic(p); },
       0,
       0,
       0,
       0,
       0,
       0,
       0,
       zero,
       one,
       [](LD, LD) { return Boundary{0, 1, 0, 0, 0, 0}; },
       Symmetry::point,
       true,
       {2, 2, 6, 1.875L, 5.78L, 60, 360, true}},
      {"linear_sine_blend",
       [](S p, S a, S) { return cv::linear_sine_blend(p, a); },
       1,
       -1,
       1,
       1,
       0,
       0,
       0,
       zero,
       one,
       [](LD w, LD) { return Boundary{0, 1, 1 - w, 1 - w, 0, 0}; },
       Symmetry::point,
       true,
       {1, 2, 2 * kPi, 2, 2 * kPi, 4 * pi2, 8 * pi3, true}},
      {"sagittal",
       [](S p, S a, S) { return cv::sagittal(p, a); },
       1,
       0,
       r_max,
       2,
       0,
       0,
       0,
       zero,
       one,
       [](LD r, LD) { return Boundary{0, 1, r, r, -(r - 1) * kPi * kPi / 2, (r - 1) * kPi * kPi / 2}; },
       Symmetry::point,
       true,
       {3, 5.5L, 8.7L, 2.76L, 8.7L, 27.2L, 85.4L, true}},
      {"lateral",
       [](S p, S, S) { return cv::lateral(p); },
       0,
       0,
       0,
       0,
       0,
       0,
       0,
       zero,
       one,
       [](LD, LD) { return Boundary{0, 0, kPi, -kPi, 0, 0}; },
       Symmetry::mirror,
       false,
       {1, kPi, pi2, kPi, pi2, pi3, pi4, true}},
      {"lift",
       [](S p, S, S) { return cv::lift(p); },
       0,
       0,
       0,
       0,
       0,
       0,
       0,
       zero,
       one,
       [](LD, LD) { return Boundary{0, 0, 0, 0, 2 * kPi * kPi, 2 * kPi * kPi}; },
       Symmetry::mirror,
       false,
       {1, kPi, 2 * pi2, kPi, 2 * pi2, 4 * pi3, 8 * pi4, true}},
      // M1..M3 of the push curve: dense sampling of a scratch double implementation over
      // depth in {0, d0, 0.5, 1} x warp in {-1, -0.5, 0, 0.5, 1} gave 26.4, 619, 45429 (largest
      // at depth 1, |warp| 1), rounded up by ~10%. S*: |m| <= 4.2, |h| <= 1.25, |m'| <= 30,
      // |m''| <= 470, s' <= 2, see the chain rule in push_lift().
      {"push_lift",
       [](S p, S a, S b) { return cv::push_lift(p, a, b); },
       2,
       0,
       1,
       LD(cv::push_lift_thesis_depth<S>),
       -1,
       1,
       0.5L,
       [](LD d, LD) { return -d; },
       one,
       [](LD d, LD w) {
         const LD hm = kPush.h_max(), th = kPush.theta, ka = kPush.kappa;
         const LD K1 = (th + ka) / hm, K2 = (th * std::cos(th) + ka) / hm, K3 = ka * th * th / hm;
         const LD mu = d / kPush.natural_depth();
         return Boundary{
             0, 0, (1 + w) * K1, mu * (1 - w) * K2, -2 * w * K1, mu * ((1 - w) * (1 - w) * K3 - 2 * w * K2)};
       },
       Symmetry::none,
       false,
       {5, 100, 4000, 30, 700, 50000, 0, false}},
  }};
}

template <typename S>
LD eps() {
  return LD(std::numeric_limits<S>::epsilon());
}

/// Random valid parameters (a, b) for a case; every fourth draw sits on a range end.
template <typename S, typename Rng>
std::array<S, 2> random_parameters(const Case<S>& c, Rng& rng) {
  std::uniform_real_distribution<LD> u(0, 1);
  std::uniform_int_distribution<int> pick(0, 7);
  auto draw = [&](LD lo, LD hi) {
    const int k = pick(rng);
    if (k == 0) return S(lo);
    if (k == 1) return S(hi);
    return S(lo + (hi - lo) * u(rng));
  };
  return {draw(c.a_lo, c.a_hi), draw(c.b_lo, c.b_hi)};
}

struct FdTolerance {
  LD step;
  LD tolerance;
};

/// First derivative vs central differences of the value (see the file comment).
template <typename S>
FdTolerance first_derivative_tolerance(const Bounds& b) {
  const LD R0 = 16 * eps<S>() * b.S0;
  const LD h = std::cbrt(3 * R0 / b.M3);
  return {h, b.M3 * h * h / 6 + R0 / h + 16 * eps<S>() * b.S1 + b.M2 * eps<S>()};
}

/// Second derivative vs central differences of the first derivative.
template <typename S>
FdTolerance second_derivative_tolerance(const Bounds& b) {
  const LD R1 = 16 * eps<S>() * b.S1;
  const LD extra = 16 * eps<S>() * b.S2 + b.M3 * eps<S>();
  if (b.c3) {
    const LD M4 = b.M4 > 1 ? b.M4 : LD(1);  // M4 = 0 (cubic): any h is exact; keep it finite
    const LD h = std::cbrt(3 * R1 / M4);
    return {h, M4 * h * h / 6 + R1 / h + extra};
  }
  const LD h = std::sqrt(2 * R1 / b.M3);
  return {h, b.M3 * h / 2 + R1 / h + extra};
}

LD abs_err(LD a, LD b) { return std::fabs(a - b); }

}  // namespace

TEMPLATE_TEST_CASE("curves hit their documented boundary values and derivatives", "[curves]", float, double) {
  using S = TestType;
  auto rng = capstep_test::seeded_rng(101);
  for (const Case<S>& c : cases<S>()) {
    for (int i = 0; i < 50; ++i) {
      const auto ab = random_parameters(c, rng);
      const Boundary want = c.boundary(LD(ab[0]), LD(ab[1]));
      const cv::CurveSample<S> s0 = c.eval(S(0), ab[0], ab[1]);
      const cv::CurveSample<S> s1 = c.eval(S(1), ab[0], ab[1]);
      CAPTURE(c.name, ab[0], ab[1], s0.value, s0.first_derivative, s0.second_derivative, s1.value,
              s1.first_derivative, s1.second_derivative);
      // The values at the ends are exact, not merely close.
      REQUIRE(LD(s0.value) == want.f0);
      REQUIRE(LD(s1.value) == want.f1);
      const LD tol1 = 16 * eps<S>() * c.bounds.S1, tol2 = 16 * eps<S>() * c.bounds.S2;
      REQUIRE(abs_err(s0.first_derivative, want.d0) <= tol1);
      REQUIRE(abs_err(s1.first_derivative, want.d1) <= tol1);
      REQUIRE(abs_err(s0.second_derivative, want.dd0) <= tol2);
      REQUIRE(abs_err(s1.second_derivative, want.dd1) <= tol2);
      REQUIRE(s0.status == Status::ok);
      REQUIRE(s1.status == Status::ok);
    }
  }
}

TEMPLATE_TEST_CASE("curves stay within their documented ranges", "[curves]", float, double) {
  using S = TestType;
  auto rng = capstep_test::seeded_rng(102);
  std::uniform_real_distribution<LD> u(0, 1);
  for (const Case<S>& c : cases<S>()) {
    const LD slack = 16 * eps<S>() * c.bounds.S0;  // rounding only
    for (int i = 0; i < 20000; ++i) {
      const auto ab = random_parameters(c, rng);
      const S p = S(u(rng));
      const cv::CurveSample<S> s = c.eval(p, ab[0], ab[1]);
      const LD lo = c.range_lo(LD(ab[0]), LD(ab[1])), hi = c.range_hi(LD(ab[0]), LD(ab[1]));
      CURVE_REQUIRE(LD(s.value) >= lo - slack, c.name, p, ab[0], ab[1], s.value, lo, hi);
      CURVE_REQUIRE(LD(s.value) <= hi + slack, c.name, p, ab[0], ab[1], s.value, lo, hi);
      CURVE_REQUIRE(s.status == Status::ok, c.name, p, ab[0], ab[1], s.value, lo, hi);
    }
  }
}

namespace {

/// Derivative `order` (1 or 2) against central differences of derivative order - 1, over random
/// phases and valid parameters, with the tolerance derived in the file comment.
template <typename S>
void check_against_differences(int order, std::uint64_t salt) {
  auto rng = capstep_test::seeded_rng(salt);
  for (const Case<S>& c : cases<S>()) {
    const FdTolerance fd =
        order == 1 ? first_derivative_tolerance<S>(c.bounds) : second_derivative_tolerance<S>(c.bounds);
    std::uniform_real_distribution<LD> u(2 * fd.step, 1 - 2 * fd.step);
    for (int i = 0; i < 5000; ++i) {
      const auto ab = random_parameters(c, rng);
      auto below = [&](S x) {  // the derivative one order lower
        const cv::CurveSample<S> s = c.eval(x, ab[0], ab[1]);
        return LD(order == 1 ? s.value : s.first_derivative);
      };
      const S p = S(u(rng)), h = S(fd.step);
      const S hi = p + h, lo = p - h;
      const LD diff = (below(hi) - below(lo)) / (LD(hi) - LD(lo));
      const cv::CurveSample<S> s = c.eval(p, ab[0], ab[1]);
      const S d = order == 1 ? s.first_derivative : s.second_derivative;
      CURVE_REQUIRE(abs_err(d, diff) <= fd.tolerance, c.name, order, p, ab[0], ab[1], d, diff, fd.step,
                    fd.tolerance);
    }
  }
}

}  // namespace

TEMPLATE_TEST_CASE("curve first derivatives match central finite differences", "[curves]", float, double) {
  check_against_differences<TestType>(1, 103);
}

TEMPLATE_TEST_CASE("curve second derivatives match central differences of the first", "[curves]", float,
                   double) {
  check_against_differences<TestType>(2, 104);
}

TEMPLATE_TEST_CASE("curves are continuous (value, first and second derivative)", "[curves]", float, double) {
  using S = TestType;
  auto rng = capstep_test::seeded_rng(105);
  std::uniform_real_distribution<LD> u(0, 1), step(0, LD(1e-3));
  for (const Case<S>& c : cases<S>()) {
    const Bounds& b = c.bounds;
    // Lipschitz bounds plus rounding: |g(q) - g(p)| <= M |q - p| + 2 R for g = f, f', f''.
    auto check = [&](S p, S q, S a, S bb) {
      const cv::CurveSample<S> sp = c.eval(p, a, bb), sq = c.eval(q, a, bb);
      const LD dist = std::fabs(LD(q) - LD(p));
      CURVE_REQUIRE(abs_err(sp.value, sq.value) <= b.M1 * dist + 32 * eps<S>() * b.S0, c.name, p, q, a, bb,
                    sp.value, sq.value, sp.first_derivative, sq.first_derivative, sp.second_derivative,
                    sq.second_derivative);
      CURVE_REQUIRE(abs_err(sp.first_derivative, sq.first_derivative) <= b.M2 * dist + 32 * eps<S>() * b.S1,
                    c.name, p, q, a, bb, sp.value, sq.value, sp.first_derivative, sq.first_derivative,
                    sp.second_derivative, sq.second_derivative);
      CURVE_REQUIRE(abs_err(sp.second_derivative, sq.second_derivative) <= b.M3 * dist + 32 * eps<S>() * b.S2,
                    c.name, p, q, a, bb, sp.value, sq.value, sp.first_derivative, sq.first_derivative,
                    sp.second_derivative, sq.second_derivative);
    };
    auto straddle = [&](LD at, S a, S bb) {  // a few ulps either side of a branch point
      S lo = S(at), hi = S(at);
      for (int k = 0; k < 16; ++k) {
        lo = std::nextafter(lo, S(0));
        hi = std::nextafter(hi, S(1));
      }
      check(lo, hi, a, bb);
    };
    for (int i = 0; i < 2000; ++i) {
      const auto ab = random_parameters(c, rng);
      const S p = S(u(rng) * (1 - LD(1e-3)));
      check(p, S(LD(p) + step(rng)), ab[0], ab[1]);
      straddle(LD(0.5), ab[0], ab[1]);  // reflection / polynomial branch switch
      if (c.parameters == 2) {          // push_lift: the weight blend and the form switch
        straddle(unwarp(LD(0.5), LD(ab[1])), ab[0], ab[1]);
        straddle(unwarp(LD(0.7), LD(ab[1])), ab[0], ab[1]);
      }
    }
  }
}

TEMPLATE_TEST_CASE("0 -> 1 curves are monotone for valid parameters", "[curves]", float, double) {
  using S = TestType;
  auto rng = capstep_test::seeded_rng(106);
  for (const Case<S>& c : cases<S>()) {
    if (!c.monotone) continue;
    for (int i = 0; i < 40; ++i) {
      const auto ab = random_parameters(c, rng);
      S previous = c.eval(S(0), ab[0], ab[1]).value;
      constexpr int n = 512;
      for (int k = 1; k <= n; ++k) {
        const S p = S(LD(k) / n);
        const cv::CurveSample<S> s = c.eval(p, ab[0], ab[1]);
        CURVE_REQUIRE(LD(s.value) >= LD(previous) - 16 * eps<S>() * c.bounds.S0, c.name, p, ab[0], ab[1],
                      s.value, previous, s.first_derivative);
        CURVE_REQUIRE(LD(s.first_derivative) >= -16 * eps<S>() * c.bounds.S1, c.name, p, ab[0], ab[1],
                      s.value, previous, s.first_derivative);
        previous = s.value;
      }
    }
  }
}

TEMPLATE_TEST_CASE("curves have their symmetries", "[curves]", float, double) {
  using S = TestType;
  auto rng = capstep_test::seeded_rng(107);
  std::uniform_real_distribution<LD> u(0, 1);
  for (const Case<S>& c : cases<S>()) {
    if (c.symmetry == Symmetry::none) continue;
    for (int i = 0; i < 5000; ++i) {
      const auto ab = random_parameters(c, rng);
      const S p = S(u(rng));
      const S q = S(1) - p;  // exact for p in [0.5, 1]; close otherwise
      const cv::CurveSample<S> sp = c.eval(p, ab[0], ab[1]), sq = c.eval(q, ab[0], ab[1]);
      const LD shift = std::fabs(LD(q) - (1 - LD(p)));  // rounding of 1 - p
      const LD sign = c.symmetry == Symmetry::point ? -1 : 1;
      const LD offset = c.symmetry == Symmetry::point ? 1 : 0;
      CURVE_REQUIRE(abs_err(sq.value, offset + sign * LD(sp.value)) <=
                        c.bounds.M1 * shift + 32 * eps<S>() * c.bounds.S0,
                    c.name, p, q, ab[0], ab[1], sp.value, sq.value);
      // f'(1 - p) = -sign f'(p)... differentiate f(1 - p) = offset + sign f(p).
      REQUIRE(abs_err(sq.first_derivative, -sign * LD(sp.first_derivative)) <=
              c.bounds.M2 * shift + 32 * eps<S>() * c.bounds.S1);
      REQUIRE(abs_err(sq.second_derivative, sign * LD(sp.second_derivative)) <=
              c.bounds.M3 * shift + 32 * eps<S>() * c.bounds.S2);
    }
  }
}

TEMPLATE_TEST_CASE("curve phases outside [0, 1] clamp, with zero derivatives", "[curves]", float, double) {
  using S = TestType;
  auto rng = capstep_test::seeded_rng(108);
  std::uniform_real_distribution<LD> u(0, 1), big(1, 1e6);
  const S inf = std::numeric_limits<S>::infinity();
  for (const Case<S>& c : cases<S>()) {
    for (int i = 0; i < 500; ++i) {
      const auto ab = random_parameters(c, rng);
      const S start = c.eval(S(0), ab[0], ab[1]).value, end = c.eval(S(1), ab[0], ab[1]).value;
      // Each out-of-range phase with the end it clamps to.
      const std::array<std::array<S, 2>, 10> outside{{
          {-std::numeric_limits<S>::denorm_min(), start},
          {S(-u(rng)), start},
          {S(-big(rng)), start},
          {std::numeric_limits<S>::lowest(), start},
          {-inf, start},
          {std::nextafter(S(1), S(2)), end},
          {S(1 + u(rng)), end},
          {S(big(rng)), end},
          {std::numeric_limits<S>::max(), end},
          {inf, end},
      }};
      for (const auto& pe : outside) {
        const cv::CurveSample<S> s = c.eval(pe[0], ab[0], ab[1]);
        const bool ok = s.value == pe[1] && s.first_derivative == S(0) && s.second_derivative == S(0) &&
                        s.status == Status::ok;
        CURVE_REQUIRE(ok, c.name, pe[0], pe[1], ab[0], ab[1], s.value, s.first_derivative,
                      s.second_derivative, capstep::to_string(s.status));
      }
    }
  }
}

TEMPLATE_TEST_CASE("a NaN phase gives invalid_input, the start value and zero derivatives", "[curves]", float,
                   double) {
  using S = TestType;
  auto rng = capstep_test::seeded_rng(109);
  const S nans[] = {std::numeric_limits<S>::quiet_NaN(), -std::numeric_limits<S>::quiet_NaN(),
                    std::numeric_limits<S>::signaling_NaN()};
  for (const Case<S>& c : cases<S>()) {
    for (int i = 0; i < 50; ++i) {
      const auto ab = random_parameters(c, rng);
      for (const S p : nans) {
        const cv::CurveSample<S> s = c.eval(p, ab[0], ab[1]);
        CAPTURE(c.name, ab[0], ab[1], s.value, s.first_derivative, s.second_derivative);
        REQUIRE(s.status == Status::invalid_input);
        REQUIRE(s.value == c.eval(S(0), ab[0], ab[1]).value);
        REQUIRE(s.first_derivative == S(0));
        REQUIRE(s.second_derivative == S(0));
      }
    }
  }
}

TEMPLATE_TEST_CASE("invalid curve parameters are clamped and reported", "[curves]", float, double) {
  using S = TestType;
  auto rng = capstep_test::seeded_rng(110);
  std::uniform_real_distribution<LD> u(0, 1), beyond(LD(1e-3), 10);
  const S nan = std::numeric_limits<S>::quiet_NaN(), inf = std::numeric_limits<S>::infinity();
  for (const Case<S>& c : cases<S>()) {
    if (c.parameters == 0) continue;
    for (int i = 0; i < 500; ++i) {
      const auto ab = random_parameters(c, rng);
      const S p = S(u(rng));
      auto same = [](const cv::CurveSample<S>& x, const cv::CurveSample<S>& y) {
        return x.value == y.value && x.first_derivative == y.first_derivative &&
               x.second_derivative == y.second_derivative;
      };
      // Parameter a out of range / NaN: the sample of the clamped / fallback value.
      const S a_low = S(c.a_lo - beyond(rng)), a_high = S(c.a_hi + beyond(rng));
      const std::array<std::array<S, 2>, 4> bad_a{
          {{a_low, S(c.a_lo)}, {a_high, S(c.a_hi)}, {-inf, S(c.a_lo)}, {nan, S(c.a_fallback)}}};
      for (const auto& bad : bad_a) {
        const cv::CurveSample<S> s = c.eval(p, bad[0], ab[1]);
        CAPTURE(c.name, p, bad[0], bad[1], ab[1], s.value);
        REQUIRE(s.status == Status::invalid_parameter);
        REQUIRE(same(s, c.eval(p, bad[1], ab[1])));
        REQUIRE(c.eval(p, bad[1], ab[1]).status == Status::ok);
      }
      if (c.parameters == 2) {
        const std::array<std::array<S, 2>, 3> bad_b{{{S(c.b_lo - beyond(rng)), S(c.b_lo)},
                                                     {S(c.b_hi + beyond(rng)), S(c.b_hi)},
                                                     {nan, S(c.b_fallback)}}};
        for (const auto& bad : bad_b) {
          const cv::CurveSample<S> s = c.eval(p, ab[0], bad[0]);
          CAPTURE(c.name, p, ab[0], bad[0], bad[1], s.value);
          REQUIRE(s.status == Status::invalid_parameter);
          REQUIRE(same(s, c.eval(p, ab[0], bad[1])));
        }
      }
      // A NaN phase outranks a bad parameter.
      REQUIRE(c.eval(nan, nan, nan).status == Status::invalid_input);
    }
  }
}

TEMPLATE_TEST_CASE("curves equal the thesis' own formulation (long double)", "[curves]", float, double) {
  using S = TestType;
  auto rng = capstep_test::seeded_rng(111);
  std::uniform_real_distribution<LD> u(0, 1), wu(-1, 1), ru(0, kPi / (kPi - 2));
  for (int i = 0; i < 5000; ++i) {
    const S p = S(u(rng));
    const LD x = LD(p);
    CAPTURE(p);
    // Sagittal: linear plus a cosine on [-pi, 0], f = a x + b cos(pi x - pi) + c with f(0) = 0,
    // f(1) = 1 and f'(0) = r: b = -(r - 1) / 2, c = b, a = r.
    const S r = S(ru(rng));
    const LD b = -(LD(r) - 1) / 2;
    CAPTURE(r);
    REQUIRE(abs_err(cv::sagittal(p, r).value, LD(r) * x + b * std::cos(kPi * x - kPi) + b) <=
            16 * eps<S>() * 3);
    // Lateral: a sine on [0, pi].
    REQUIRE(abs_err(cv::lateral(p).value, std::sin(kPi * x)) <= 16 * eps<S>());
    // Lift: a sine on [-pi/2, 3pi/2], shifted and scaled to [0, 1].
    REQUIRE(abs_err(cv::lift(p).value, (1 + std::sin(-kPi / 2 + 2 * kPi * x)) / 2) <= 16 * eps<S>());
    // Push lift at the thesis' natural depth: sin(1.7 pi s) - s sin(1.7 pi), normalised.
    const S w = S(wu(rng));
    const LD s = x + LD(w) * x * (1 - x);
    CAPTURE(w);
    REQUIRE(abs_err(cv::push_lift(p, cv::push_lift_thesis_depth<S>, w).value, kPush.h(s) / kPush.h_max()) <=
            16 * eps<S>() * 5);
    // Linear-plus-sine blend.
    REQUIRE(abs_err(cv::linear_sine_blend(p, w).value, x - LD(w) * std::sin(2 * kPi * x) / (2 * kPi)) <=
            16 * eps<S>());
    // Smoothstep and quintic: their defining polynomials.
    REQUIRE(abs_err(cv::smoothstep(p).value, 3 * x * x - 2 * x * x * x) <= 16 * eps<S>());
    REQUIRE(abs_err(cv::quintic(p).value, x * x * x * (10 - 15 * x + 6 * x * x)) <= 16 * eps<S>() * 2);
  }
}

TEMPLATE_TEST_CASE("push_lift peaks at 1 and dips to exactly -depth", "[curves]", float, double) {
  using S = TestType;
  auto rng = capstep_test::seeded_rng(112);
  std::uniform_real_distribution<LD> du(0, 1), wu(-1, 1);
  // The header's literals against the independent long double computation.
  using Shape = cv::detail::PushShape<S>;
  const LD tight = 2 * eps<S>();
  REQUIRE(abs_err(Shape::kappa, (1 + std::sqrt(LD(5))) / 4) <= tight);
  REQUIRE(abs_err(Shape::kappa, kPush.kappa) <= tight);
  REQUIRE(abs_err(Shape::cos_theta, std::cos(kPush.theta)) <= tight);
  REQUIRE(abs_err(Shape::theta, kPush.theta) <= 8 * tight);
  REQUIRE(abs_err(Shape::h_max, kPush.h_max()) <= 2 * tight);
  REQUIRE(abs_err(Shape::natural_depth, kPush.natural_depth()) <= tight);
  // The weight blend must end before h's zero, so the trough lies where the weight is constant.
  REQUIRE(kPush.h(LD(Shape::blend_end)) > 0);
  REQUIRE(kPush.s_peak < LD(Shape::blend_begin));
  REQUIRE(kPush.s_trough > LD(Shape::blend_end));
  for (int i = 0; i < 2000; ++i) {
    const S d = S(du(rng)), w = S(wu(rng));
    const S p_peak = S(unwarp(kPush.s_peak, LD(w))), p_trough = S(unwarp(kPush.s_trough, LD(w)));
    const cv::CurveSample<S> peak = cv::push_lift(p_peak, d, w), trough = cv::push_lift(p_trough, d, w);
    CAPTURE(d, w, p_peak, p_trough, peak.value, trough.value);
    // The extremes are stationary points (up to the rounding of their phase: |f''| ulp(p)).
    REQUIRE(abs_err(peak.value, 1) <= 16 * eps<S>() * 5 + 700 * eps<S>() * eps<S>());
    REQUIRE(abs_err(trough.value, -LD(d)) <= 16 * eps<S>() * 5 + 700 * eps<S>() * eps<S>());
    REQUIRE(abs_err(peak.first_derivative, 0) <= 16 * eps<S>() * 100 + 700 * eps<S>());
    REQUIRE(abs_err(trough.first_derivative, 0) <= 16 * eps<S>() * 100 + 700 * eps<S>());
    REQUIRE(peak.second_derivative < 0);
    if (d > S(0)) REQUIRE(trough.second_derivative > 0);
  }
}

TEMPLATE_TEST_CASE("push_lift with depth 0 lands softly and then stays on the ground", "[curves]", float,
                   double) {
  using S = TestType;
  auto rng = capstep_test::seeded_rng(113);
  std::uniform_real_distribution<LD> wu(-1, 1), u(0, 1);
  for (int i = 0; i < 2000; ++i) {
    const S w = S(wu(rng));
    const LD p_land = unwarp(LD(0.7), LD(w));
    const S p = S(p_land + (1 - p_land) * u(rng));
    if (LD(p) < p_land + 4 * eps<S>()) continue;  // stay clear of the landing point's rounding
    const cv::CurveSample<S> s = cv::push_lift(p, S(0), w);
    CAPTURE(w, p, p_land, s.value, s.first_derivative, s.second_derivative);
    REQUIRE(s.value == S(0));
    REQUIRE(s.first_derivative == S(0));
    REQUIRE(s.second_derivative == S(0));
    // Before landing the foot is above the ground.
    const S before = S(p_land * u(rng));
    CAPTURE(before);
    REQUIRE(cv::push_lift(before, S(0), w).value >= S(0));
  }
}

TEMPLATE_TEST_CASE("curve parameter range ends mean what the doc comments say", "[curves]", float, double) {
  using S = TestType;
  const LD tol = 64 * eps<S>() * 10;
  // Sagittal at its upper slope limit stops for an instant at mid-step; linear at r = 1.
  REQUIRE(abs_err(cv::sagittal(S(0.5), S(kPi / (kPi - 2))).first_derivative, 0) <= tol);
  REQUIRE(abs_err(cv::sagittal(S(0.3), S(1)).value, LD(S(0.3))) <= tol);
  REQUIRE(cv::sagittal(S(0.5), S(kPi / (kPi - 2)) * S(1.01)).status == Status::invalid_parameter);
  // The cycloid (w = 1) is rest to rest; w = 0 is linear.
  REQUIRE(abs_err(cv::linear_sine_blend(S(0), S(1)).first_derivative, 0) <= tol);
  REQUIRE(abs_err(cv::linear_sine_blend(S(0.3), S(0)).value, LD(S(0.3))) <= tol);
  // Default arguments are the documented ones.
  REQUIRE(cv::sagittal(S(0.3)).value == cv::sagittal(S(0.3), S(2)).value);
  REQUIRE(cv::push_lift(S(0.3), S(0.2)).value == cv::push_lift(S(0.3), S(0.2), S(0.5)).value);
}

TEST_CASE("float curves agree with double curves", "[curves]") {
  auto rng = capstep_test::seeded_rng(114);
  const auto fcases = cases<float>();
  const auto dcases = cases<double>();
  for (std::size_t k = 0; k < fcases.size(); ++k) {
    for (int i = 0; i < 2000; ++i) {
      const auto ab = random_parameters(fcases[k], rng);
      std::uniform_real_distribution<double> u(0, 1);
      const float p = float(u(rng));
      const auto sf = fcases[k].eval(p, ab[0], ab[1]);
      const auto sd = dcases[k].eval(double(p), double(ab[0]), double(ab[1]));
      const Bounds& b = fcases[k].bounds;
      CAPTURE(fcases[k].name, p, ab[0], ab[1], sf.value, sd.value);
      REQUIRE(abs_err(sf.value, sd.value) <= 32 * eps<float>() * b.S0);
      REQUIRE(abs_err(sf.first_derivative, sd.first_derivative) <= 32 * eps<float>() * b.S1);
      REQUIRE(abs_err(sf.second_derivative, sd.second_derivative) <= 32 * eps<float>() * b.S2);
    }
  }
  const float fs = curves_float_only_sum(0.3f, 0.4f);
  const double ds = curves_double_sum(0.3, 0.4);
  REQUIRE(std::isfinite(fs));
  REQUIRE(std::isfinite(ds));
}

TEMPLATE_TEST_CASE("curves allocate nothing", "[curves]", float, double) {
  using S = TestType;
  S sink = S(0);
  const auto n = capstep_test::count_allocations([&] {
    for (int k = 0; k <= 100; ++k) {
      const S p = S(k) / S(100);
      sink += cv::smoothstep(p).value + cv::quintic(p).value + cv::linear_sine_blend(p, S(0.5)).value +
              cv::sagittal(p, S(1.5)).value + cv::lateral(p).value + cv::lift(p).value +
              cv::push_lift(p, S(0.2), S(0.3)).second_derivative;
    }
  });
  REQUIRE(n == 0);
  REQUIRE(std::isfinite(sink));
}

// constexpr where the math allows it (polynomials; std::sin is not constexpr in C++17).
static_assert(capstep::curves::smoothstep(0.5).value == 0.5, "smoothstep is constexpr");
static_assert(capstep::curves::quintic(1.0).value == 1.0, "quintic is constexpr");
static_assert(capstep::curves::quintic(2.0f).first_derivative == 0.0f, "clamps at compile time");

TEMPLATE_TEST_CASE("sagittal's exchange slope for an LIPM passing its apex at mid-step", "[curves]", float,
                   double) {
  // The doc comment's claim r = (CT/2) / tanh(CT/2), checked against lipm::propagate: a pendulum
  // over its ZMP at mid-step, propagated half a step either way.
  using S = TestType;
  auto rng = capstep_test::seeded_rng(115);
  std::uniform_real_distribution<double> height(0.15, 1.0), step_time(0.1, 0.8), speed(0.05, 1);
  for (int i = 0; i < 200; ++i) {
    const S C = capstep::lipm::pendulum_constant(S(height(rng))).C, T = S(step_time(rng));
    const capstep::lipm::PendulumState<S> mid{S(0), S(speed(rng))};
    const auto start = capstep::lipm::propagate(C, mid, S(0), -T / 2);
    const auto end = capstep::lipm::propagate(C, mid, S(0), T / 2);
    const LD mean_rate = (LD(end.state.position) - LD(start.state.position)) / LD(T);
    const LD r = LD(end.state.velocity) / mean_rate;
    const LD x = LD(C) * LD(T) / 2;
    CAPTURE(C, T, mid.velocity, r);
    REQUIRE(start.status == Status::ok);
    REQUIRE(abs_err(r, x / std::tanh(x)) <= 64 * eps<S>() * r);
    REQUIRE(abs_err(LD(start.state.velocity), LD(end.state.velocity)) <= 16 * eps<S>() * 10);
  }
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
// Properties (RapidCheck): skipped in a build without it (tests/support/CMakeLists.txt).

TEMPLATE_TEST_CASE("curve outputs are finite for any input", "[curves]", float, double) {
  using S = TestType;
  for (const Case<S>& c : cases<S>()) {
    CAPTURE(c.name);
    rc::prop("finite sample, known status", [&c] {
      const auto any = [] {
        return rc::gen::oneOf(
            rc::gen::arbitrary<S>(),
            rc::gen::element(std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity(),
                             -std::numeric_limits<S>::infinity(), std::numeric_limits<S>::denorm_min(),
                             std::numeric_limits<S>::max(), S(0), S(1)));
      };
      const S p = *any(), a = *any(), b = *any();
      const cv::CurveSample<S> s = c.eval(p, a, b);
      RC_ASSERT(std::isfinite(s.value));
      RC_ASSERT(std::isfinite(s.first_derivative));
      RC_ASSERT(std::isfinite(s.second_derivative));
      RC_ASSERT((s.status == Status::ok || s.status == Status::invalid_input ||
                 s.status == Status::invalid_parameter));
      RC_ASSERT((s.status == Status::invalid_input) == std::isnan(p));
    });
  }
}

#endif  // CAPSTEP_HAVE_RAPIDCHECK

TEMPLATE_TEST_CASE("push_lift_touchdown is where push_lift first returns to the ground", "[curves]", float,
                   double) {
  using S = TestType;
  auto rng = capstep_test::seeded_rng(114);
  std::uniform_real_distribution<LD> du(0.01, 1), wu(-1, 1);
  for (int i = 0; i < 500; ++i) {
    const S d = S(du(rng)), w = S(wu(rng));
    const S p = cv::push_lift_touchdown<S>(w);
    CAPTURE(d, w, p);
    // Oracle: bisection on the curve itself between its peak (above ground) and its trough (below).
    LD lo = unwarp(kPush.s_peak, LD(w)), hi = unwarp(kPush.s_trough, LD(w));
    for (int k = 0; k < 60; ++k) {
      const LD mid = (lo + hi) / 2;
      (cv::push_lift(double(mid), double(d), double(w)).value > 0 ? lo : hi) = mid;
    }
    REQUIRE(abs_err(p, lo) <= 64 * eps<S>());
    // Above the ground all the way before it.
    for (int k = 1; k < 20; ++k) REQUIRE(cv::push_lift(p * S(k) / S(20), d, w).value > S(0));
  }
  // The default warp: h's zero 0.7011750 (computed apart) unwarped, 0.5793.
  CHECK(cv::push_lift_touchdown<S>() == Approx(double(unwarp(LD(0.7011750), LD(0.5)))).epsilon(1e-6));
}
