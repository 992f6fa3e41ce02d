// Motion observer: convergence at any rate, the stated push lag, noise suppression, acceleration
// mode, bad input, no heap.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <type_traits>

#include <catch2/catch.hpp>

#include <capstep/capture_step/observer.hpp>
#include <capstep/sim/pendulum_plant.hpp>

#include "alloc_counter.hpp"
#include "random.hpp"

using namespace capstep;
using capstep::capture_step::MotionObserver;

namespace {
using Vec2d = Eigen::Matrix<double, 2, 1>;
const double kC = std::sqrt(9.80665 / 0.25);
constexpr double kPiHalf = 1.57079632679489661923;
}  // namespace

TEMPLATE_TEST_CASE("observer: converges to a model-consistent motion at every rate",
                   "[capture_step][observer]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 2, 1>;
  const S C = S(kC);
  for (double rate : {50.0, 100.0, 333.0, 1000.0}) {
    CAPTURE(rate);
    const S dt = S(1.0 / rate);
    lipm::PlanarState<S> truth{V(S(0.01), S(0.03)), V(S(0.1), S(-0.15))};
    MotionObserver<S> obs(S(60));
    obs.reset({V(S(0.015), S(0.02)), V(S(-0.1), S(0.1))});  // 5-10 mm and 0.2-0.25 m/s off
    const V p0 = obs.state().position - truth.position, v0 = obs.state().velocity - truth.velocity;
    S t = S(0);
    bool checked = false;
    while (t < S(0.4)) {
      const V zmp(S(0.01) * std::sin(S(7) * t), S(-0.005));  // the controller's ZMP, known
      truth = lipm::propagate(C, truth, zmp, dt).state;
      obs.predict(C, zmp, dt);
      REQUIRE(obs.correct(truth.position) == Status::ok);
      t += dt;
      if (!checked && t >= S(0.1) - S(1e-6)) {
        checked = true;
        // The continuous observer with a double pole at -w: e_v(t) = e^{-wt} (v0 (1 + wt) -
        // w^2 p0 t); the sampled one stays below it at every rate.
        const double w = 60, tt = double(t);
        for (int a = 0; a < 2; ++a) {
          const double bound = std::exp(-w * tt) * (std::fabs(double(v0(a))) * (1 + w * tt) +
                                                    w * w * std::fabs(double(p0(a))) * tt);
          CAPTURE(a, bound);
          CHECK(std::fabs(double(obs.state().velocity(a) - truth.velocity(a))) <= bound * 1.01);
        }
      }
    }
    const S tol = std::is_same<S, float>::value ? S(1e-4) : S(1e-9);
    CHECK((obs.state().velocity - truth.velocity).cwiseAbs().maxCoeff() < tol);
    CHECK((obs.state().position - truth.position).cwiseAbs().maxCoeff() < tol);
  }
}

TEST_CASE("observer: the velocity error after a push is bounded by (1 + w t) e^{-w t} at every rate",
          "[capture_step][observer]") {
  for (double w : {20.0, 60.0, 150.0}) {
    for (double rate : {50.0, 100.0, 250.0, 1000.0}) {
      CAPTURE(w, rate);
      const double dt = 1.0 / rate;
      lipm::PlanarStated truth{Vec2d(0, 0.03), Vec2d(0, -0.1)};
      MotionObserver<double> obs(w);
      obs.reset(truth);
      const double dv = 0.3;
      truth.velocity.x() += dv;  // the push: the observer does not know
      for (int k = 1; k * dt <= 0.15; ++k) {
        truth = lipm::propagate(kC, truth, Vec2d::Zero().eval(), dt).state;
        obs.predict(kC, Vec2d::Zero(), dt);
        REQUIRE(obs.correct(truth.position) == Status::ok);
        const double t = k * dt;
        const double bound = dv * (1 + w * t) * std::exp(-w * t);
        const double err = std::fabs(obs.state().velocity.x() - truth.velocity.x());
        CAPTURE(t, err, bound);
        CHECK(err <= bound * (1 + 1e-9) + 1e-12);
        // With w dt <= 0.06 the sampled observer is within 5 % of the continuous curve.
        if (w * dt <= 0.06 && bound > 0.01 * dv) CHECK(err >= 0.95 * bound);
      }
    }
  }
}

TEST_CASE("observer: filters position noise far better than differencing", "[capture_step][observer]") {
  auto rng = capstep_test::seeded_rng(5);
  std::normal_distribution<double> noise(0.0, 0.001);  // 1 mm
  const double dt = 0.01;
  lipm::PlanarStated truth{Vec2d(0, 0.02), Vec2d(0.2, 0.0)};
  MotionObserver<double> obs(60);
  obs.reset(truth);
  double sum_obs = 0, sum_diff = 0;
  int n = 0;
  Vec2d last_meas = truth.position;
  for (int k = 0; k < 2000; ++k) {
    const Vec2d zmp(truth.position.x(), 0.0);  // keeps the state bounded: x'' = 0 sagittally
    truth = lipm::propagate(kC, truth, zmp, dt).state;
    obs.predict(kC, zmp, dt);
    const Vec2d meas = truth.position + Vec2d(noise(rng), noise(rng));
    REQUIRE(obs.correct(meas) == Status::ok);
    if (k > 50) {
      sum_obs += (obs.state().velocity - truth.velocity).squaredNorm();
      sum_diff += ((meas - last_meas) / dt - truth.velocity).squaredNorm();
      ++n;
    }
    last_meas = meas;
  }
  const double rms_obs = std::sqrt(sum_obs / n), rms_diff = std::sqrt(sum_diff / n);
  CAPTURE(rms_obs, rms_diff);
  CHECK(rms_obs < rms_diff / 3);
}

TEST_CASE("observer: with a measured acceleration it tracks motion the pendulum model does not",
          "[capture_step][observer]") {
  const double dt = 0.01, f = 1.5, A = 0.03, w = 2 * 3.14159265358979323846 * f;
  MotionObserver<double> obs(60);
  obs.reset({Vec2d::Zero(), Vec2d::Zero()});
  double worst = 0;
  for (int k = 1; k <= 300; ++k) {
    const double t = k * dt, tm = t - 0.5 * dt;
    // Measured acceleration at the middle of the interval (what an IMU average gives).
    const Vec2d acc(-A * w * w * std::sin(w * tm), -A * w * w * std::cos(w * tm));
    obs.predict_with_acceleration(acc, dt);
    REQUIRE(obs.correct(Vec2d(A * std::sin(w * t), A * std::cos(w * t) - A)) == Status::ok);
    const Vec2d v(A * w * std::cos(w * t), -A * w * std::sin(w * t));
    if (t > 0.5) worst = std::max(worst, (obs.state().velocity - v).cwiseAbs().maxCoeff());
  }
  CAPTURE(worst);
  CHECK(worst < 2e-3);  // vs 0.28 m/s amplitude
}

TEMPLATE_TEST_CASE("observer: NaN measurements are rejected and the estimate stays finite",
                   "[capture_step][observer]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 2, 1>;
  MotionObserver<S> obs(S(60));
  obs.reset({V(S(0), S(0.02)), V(S(0.1), S(0))});
  obs.predict(S(kC), V::Zero(), S(0.01));
  CHECK(obs.correct(V(std::numeric_limits<S>::quiet_NaN(), S(0))) == Status::invalid_input);
  CHECK(obs.state().position.allFinite());
  CHECK(obs.state().velocity.allFinite());
  obs.predict_with_acceleration(V(std::numeric_limits<S>::infinity(), S(0)), S(0.01));
  CHECK(obs.state().velocity.allFinite());
  obs.predict(S(kC), V::Zero(), S(0.01));
  CHECK(obs.correct(V(S(0.002), S(0.02))) == Status::ok);
  CHECK(obs.state().position.allFinite());
  MotionObserver<S> bad_bandwidth(std::numeric_limits<S>::quiet_NaN());
  CHECK(bad_bandwidth.bandwidth() == S(30));
}

TEMPLATE_TEST_CASE("observer: allocation-free", "[capture_step][observer][alloc]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 2, 1>;
  MotionObserver<S> obs(S(60));
  Status st = Status::ok;
  const auto n = capstep_test::count_allocations([&] {
    for (int i = 0; i < 10; ++i) {
      obs.predict(S(kC), V(S(0.01), S(0)), S(0.01));
      obs.shift_origin(V(S(0.001), S(0)));
      st = obs.correct(V(S(0.001) * S(i), S(0.02)));
    }
  });
  CHECK(n == 0);
  CHECK(st == Status::ok);
}

TEMPLATE_TEST_CASE("observer: a turned frame, the complementary correction and a zero-time prediction",
                   "[capture_step][observer]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 2, 1>;
  const S eps = std::numeric_limits<S>::epsilon();
  MotionObserver<S> o;
  const lipm::PlanarState<S> x{V(S(0.03), S(-0.02)), V(S(0.2), S(0.1))};
  // turn_frame(yaw): the state seen from a frame turned by yaw, a rotation by -yaw.
  o.reset(x);
  o.turn_frame(S(kPiHalf));
  CHECK(o.state().position.x() == Approx(S(-0.02)).margin(4 * eps));
  CHECK(o.state().position.y() == Approx(S(-0.03)).margin(4 * eps));
  CHECK(o.state().velocity.x() == Approx(S(0.1)).margin(4 * eps));
  CHECK(o.state().velocity.y() == Approx(S(-0.2)).margin(4 * eps));
  o.turn_frame(-S(kPiHalf));
  CHECK((o.state().position - x.position).norm() < 8 * eps);
  for (const S bad : {S(0), std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity()}) {
    o.reset(x);
    o.turn_frame(bad);
    CHECK(o.state().position == x.position);  // unchanged, exactly
    CHECK(o.state().velocity == x.velocity);
  }
  // blend_position: x + w (y - x) for the position, the velocity untouched.
  o.reset(x);
  const V y(S(0.05), S(0.0));
  REQUIRE(o.blend_position(y, S(0.25)) == Status::ok);
  CHECK(o.state().position == V(x.position + S(0.25) * (y - x.position)));
  CHECK(o.state().velocity == x.velocity);
  REQUIRE(o.blend_position(y, S(1)) == Status::ok);
  CHECK(o.state().position == y);
  REQUIRE(o.blend_position(V(S(0.3), S(0.3)), S(0)) == Status::ok);
  CHECK(o.state().position == y);  // weight 0: open loop
  for (const S w : {S(-0.1), S(1.5), std::numeric_limits<S>::quiet_NaN()}) {
    CHECK(o.blend_position(V::Zero(), w) == Status::invalid_input);
    CHECK(o.state().position == y);
  }
  CHECK(o.blend_position(V(std::numeric_limits<S>::quiet_NaN(), S(0)), S(0.5)) == Status::invalid_input);
  CHECK(o.state().position == y);
  // Beyond the Scalar's range: overflow, the estimate kept; a turn saturates instead.
  const S big = std::numeric_limits<S>::max();
  o.reset(lipm::PlanarState<S>{V(-big, big), V(big, big)});
  CHECK(o.blend_position(V(big, -big), S(0.5)) == Status::overflow);
  CHECK(o.state().position == V(-big, big));
  o.turn_frame(S(0.7));
  CHECK(o.state().position.allFinite());
  CHECK(o.state().velocity.allFinite());
  // A zero-time prediction keeps the state exactly (zmp + (x - zmp) may round).
  o.reset(x);
  o.predict(S(kC), V(S(0.013), S(0.007)), S(0));
  CHECK(o.state().position == x.position);
  CHECK(o.state().velocity == x.velocity);
}
