// capstep::detail::atan2_poly (the firmware's float atan2, scalar.hpp): its error against atan2
// in double over random arguments of every quadrant and magnitude, bounded like libm's atan2f;
// quadrants, signed zeros and non-finite arguments as std::atan2.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <catch2/catch.hpp>

#include <capstep/scalar.hpp>

using capstep::detail::atan2_poly;

TEST_CASE("atan2_poly: within 3e-7 rad of atan2, as libm's atan2f is within 2.5e-7", "[scalar]") {
  std::mt19937_64 rng(404);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst = 0.0, worst_libm = 0.0;
  for (int n = 0; n < 2000000; ++n) {
    const float x = float(u(rng) * std::pow(10.0, 3.0 * u(rng)));
    const float y = n % 5 == 0 ? x * float(u(rng)) : float(u(rng) * std::pow(10.0, 3.0 * u(rng)));
    const double exact = std::atan2(double(y), double(x));
    worst = std::max(worst, std::abs(double(atan2_poly(y, x)) - exact));
    worst_libm = std::max(worst_libm, std::abs(double(std::atan2(y, x)) - exact));
  }
  INFO("atan2_poly " << worst << " rad, std::atan2(float) " << worst_libm << " rad");
  CHECK(worst < 3.0e-7);
  CHECK(worst < 1.3 * worst_libm);
}

TEST_CASE("atan2_poly: quadrants, axes, signed zeros and non-finite arguments as std::atan2", "[scalar]") {
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  const float cases[][2] = {{0.0f, 1.0f},   {-0.0f, 1.0f},   {0.0f, -1.0f}, {-0.0f, -1.0f}, {1.0f, 0.0f},
                            {1.0f, -0.0f},  {-1.0f, 0.0f},   {0.0f, 0.0f},  {-0.0f, -0.0f}, {1.0f, 1.0f},
                            {-1.0f, -1.0f}, {1e-30f, -1.0f}, {inf, 1.0f},   {1.0f, -inf},   {inf, inf}};
  for (const auto& c : cases) {
    const float expected = std::atan2(c[0], c[1]), got = atan2_poly(c[0], c[1]);
    INFO("atan2(" << c[0] << ", " << c[1] << ") " << got << " vs " << expected);
    CHECK(std::signbit(got) == std::signbit(expected));
    CHECK(std::abs(got - expected) < 3e-7f);
  }
  CHECK(std::isnan(atan2_poly(nan, 1.0f)));
  CHECK(std::isnan(atan2_poly(1.0f, nan)));
}
