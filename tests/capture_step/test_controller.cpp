// The capture-step controller in closed loop with the two-pendulum plant (sim/lipm_walk.hpp):
// limit cycle and commanded velocity, push recovery (balance on beats off), mirror symmetry,
// rate independence, noise robustness, bad input, no heap per cycle.
#include <cmath>
#include <limits>
#include <ostream>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include <capstep/capture_step/controller.hpp>
#include <capstep/sim/lipm_walk.hpp>

#include "alloc_counter.hpp"
#include "random.hpp"

using namespace capstep;
using namespace capstep::capture_step;

namespace {

using Vec2d = Eigen::Matrix<double, 2, 1>;
constexpr double kPi = 3.14159265358979323846;

sim::WalkConfig<double> walk(double vx, double vy, double duration = 8.0, double rate = 100.0) {
  sim::WalkConfig<double> cfg;
  cfg.command = {vx, vy};
  cfg.duration = duration;
  cfg.rate = rate;
  return cfg;
}

/// |mean - command| within 2 % of the command (1e-4 m/s for a zero component).
bool tracks(double mean, double command) {
  return std::fabs(mean - command) <= 0.02 * std::fabs(command) + 1e-4;
}

/// The last exchange states equal the reference limit cycle.
bool on_limit_cycle(const sim::WalkResult<double>& r, const Paramsd& p, const Commandd& cmd, double tol) {
  for (int i = 0; i < 2; ++i) {
    const Referenced ref = reference(p, cmd, support_from_swing_sign(i == 1 ? 1.0 : -1.0));
    if ((r.last_exchange[i].position - ref.exchange.position).cwiseAbs().maxCoeff() > tol) return false;
    if ((r.last_exchange[i].velocity - ref.exchange.velocity).cwiseAbs().maxCoeff() > 10 * tol) return false;
  }
  return true;
}

}  // namespace

TEST_CASE("controller: walks forward / backward / sideways and diagonally at the commanded velocity",
          "[capture_step][controller][closed_loop]") {
  const Paramsd p = make_params<double>();
  const double cases[][2] = {{0.2, 0},       {-0.2, 0}, {0, 0.04}, {0, -0.04}, {0.15, 0.03},
                             {-0.1, -0.025}, {0.3, 0},  {0, 0.05}, {0, 0}};
  for (const auto& c : cases) {
    CAPTURE(c[0], c[1]);
    const sim::WalkResult<double> r = sim::run_walk(walk(c[0], c[1]));
    CHECK_FALSE(r.fell);
    CHECK(r.side_mismatches == 0);
    CAPTURE(r.mean_vx, r.mean_vy, r.steps);
    CHECK(tracks(r.mean_vx, c[0]));
    CHECK(tracks(r.mean_vy, c[1]));
    CHECK(on_limit_cycle(r, p, Commandd{c[0], c[1]}, 1e-6));
  }
}

TEST_CASE("controller: random commands inside the limits converge to a limit cycle at the command",
          "[capture_step][controller][closed_loop]") {
  const Paramsd p = make_params<double>();
  auto rng = capstep_test::seeded_rng(21);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int i = 0; i < 15; ++i) {
    const double vy = unit(rng) * p.limits.max_velocity_y;
    // The largest V_x the step limits allow at this V_y (the reference clamps beyond it).
    const double vx_max = reference(p, Commandd{p.limits.max_velocity_x, vy}, Side::right).command.vx;
    const double vx = unit(rng) * vx_max;
    CAPTURE(i, vx, vy);
    const sim::WalkResult<double> r = sim::run_walk(walk(vx, vy));
    CAPTURE(r.mean_vx, r.mean_vy);
    CHECK_FALSE(r.fell);
    CHECK(tracks(r.mean_vx, vx));
    CHECK(tracks(r.mean_vy, vy));
    CHECK(on_limit_cycle(r, p, Commandd{vx, vy}, 1e-6));
  }
}

TEST_CASE("controller: the thesis' speed relations miss the commanded velocity in closed loop",
          "[capture_step][controller][closed_loop][thesis]") {
  // 3.9-3.10/3.20 (lateral) and sigma of 3.15 (sagittal, exact only at V_y = 0) against the
  // corrected reference, same controller.
  sim::WalkConfig<double> thesis = walk(0.15, 0.02, 10.0);
  thesis.limits.speed_relation = SpeedRelation::thesis;
  const sim::WalkResult<double> t = sim::run_walk(thesis);
  const sim::WalkResult<double> c = sim::run_walk(walk(0.15, 0.02, 10.0));
  CAPTURE(t.mean_vx, t.mean_vy, c.mean_vx, c.mean_vy);
  REQUIRE_FALSE(t.fell);
  REQUIRE_FALSE(c.fell);
  CHECK(t.mean_vy > 1.8 * 0.02);                     // the lateral relation doubles the speed
  CHECK(std::fabs(t.mean_vx - 0.15) > 0.02 * 0.15);  // sigma ignores the longer lateral step
  CHECK(tracks(c.mean_vx, 0.15));
  CHECK(tracks(c.mean_vy, 0.02));
}

TEST_CASE("controller: recovers from random pushes and with balance off the same pushes are lost",
          "[capture_step][controller][closed_loop][push]") {
  auto rng = capstep_test::seeded_rng(33);
  std::uniform_real_distribution<double> mag(0.02, 0.15), dir(0, 2 * kPi), when(2.0, 2.8);
  std::uniform_int_distribution<int> cmd(0, 2);
  const double commands[][2] = {{0, 0}, {0.1, 0}, {0.05, 0.02}};
  int on = 0, off = 0;
  const int n = 12;
  for (int i = 0; i < n; ++i) {
    const int k = cmd(rng);
    sim::WalkConfig<double> cfg = walk(commands[k][0], commands[k][1], 7.0);
    const double m = mag(rng), d = dir(rng), t = when(rng);
    cfg.add_push(t, m * std::cos(d), m * std::sin(d));
    CAPTURE(i, k, m, d, t);
    const sim::WalkResult<double> r = sim::run_walk(cfg);
    CHECK(r.recovered);
    CHECK(r.steps_to_recover <= 6);
    on += r.recovered;
    cfg.balance = false;
    off += sim::run_walk(cfg).recovered;
  }
  CAPTURE(on, off);
  CHECK(on == n);
  CHECK(off < on);
}

TEST_CASE("controller: balance on recovers larger pushes than balance off in every direction",
          "[capture_step][controller][closed_loop][push]") {
  sim::WalkConfig<double> cfg = walk(0, 0);
  for (int d = 0; d < 4; ++d) {
    const double angle = d * kPi / 2;
    CAPTURE(d);
    cfg.balance = true;
    const double on = sim::max_recoverable_push(cfg, angle, 2, 2.0, 6);
    cfg.balance = false;
    const double off = sim::max_recoverable_push(cfg, angle, 2, 2.0, 6);
    CAPTURE(on, off);
    CHECK(on >= 0.15);
    CHECK(on > off + 0.1);
  }
}

TEST_CASE("controller: left/right mirror symmetry of the closed loop",
          "[capture_step][controller][closed_loop]") {
  const double cases[][4] = {{0.1, 0.03, 0.1, 0.12}, {0.0, -0.02, -0.05, -0.1}, {-0.1, 0.0, 0.0, 0.15}};
  for (const auto& c : cases) {
    CAPTURE(c[0], c[1], c[2], c[3]);
    sim::WalkConfig<double> a = walk(c[0], c[1], 6.0);
    a.add_push(2.3, c[2], c[3]);
    sim::WalkConfig<double> b = walk(c[0], -c[1], 6.0);
    b.add_push(2.3, c[2], -c[3]);
    b.start_support = Side::left;
    const sim::WalkResult<double> ra = sim::run_walk(a), rb = sim::run_walk(b);
    CHECK(ra.fell == rb.fell);
    CHECK(ra.steps == rb.steps);
    CHECK(ra.recovered == rb.recovered);
    CHECK(ra.steps_to_recover == rb.steps_to_recover);
    CHECK(ra.mean_vx == Approx(rb.mean_vx).margin(1e-9));
    CHECK(ra.mean_vy == Approx(-rb.mean_vy).margin(1e-9));
    for (int i = 0; i < 2; ++i) {
      const lipm::PlanarStated& x = ra.last_exchange[i];
      const lipm::PlanarStated& y = rb.last_exchange[1 - i];
      CHECK(x.position.x() == Approx(y.position.x()).margin(1e-9));
      CHECK(x.position.y() == Approx(-y.position.y()).margin(1e-9));
      CHECK(x.velocity.y() == Approx(-y.velocity.y()).margin(1e-9));
    }
  }
}

TEST_CASE("controller: any rate from 50 Hz to 1 kHz gives the same gait",
          "[capture_step][controller][closed_loop][rate]") {
  const double rates[] = {50, 80, 100, 200, 333, 500, 1000};
  SECTION("undisturbed: identical limit cycle") {
    const sim::WalkResult<double> ref = sim::run_walk(walk(0.15, -0.03, 6.0, 1000));
    for (double rate : rates) {
      CAPTURE(rate);
      const sim::WalkResult<double> r = sim::run_walk(walk(0.15, -0.03, 6.0, rate));
      CHECK(r.steps == ref.steps);
      CHECK(r.mean_vx == Approx(ref.mean_vx).margin(1e-6));
      CHECK(r.mean_vy == Approx(ref.mean_vy).margin(1e-6));
      for (int i = 0; i < 2; ++i) {
        CHECK((r.last_exchange[i].position - ref.last_exchange[i].position).norm() < 1e-6);
        CHECK((r.last_exchange[i].velocity - ref.last_exchange[i].velocity).norm() < 1e-5);
        CHECK((r.last_step[i] - ref.last_step[i]).norm() < 1e-6);
      }
    }
  }
  SECTION("pushed: the same recovery") {
    sim::WalkConfig<double> base = walk(0.1, 0, 7.0, 1000);
    base.add_push(2.2, 0.1, 0.1);
    const sim::WalkResult<double> ref = sim::run_walk(base);
    REQUIRE(ref.recovered);
    for (double rate : rates) {
      CAPTURE(rate);
      sim::WalkConfig<double> cfg = base;
      cfg.rate = rate;
      const sim::WalkResult<double> r = sim::run_walk(cfg);
      CHECK(r.recovered);
      CHECK(std::abs(r.steps_to_recover - ref.steps_to_recover) <= 1);
      CHECK(std::abs(r.steps - ref.steps) <= 1);
      CHECK(r.mean_vx == Approx(ref.mean_vx).margin(1e-4));
    }
  }
}

TEST_CASE("controller: robust to noise on the measured CoM position",
          "[capture_step][controller][closed_loop][noise]") {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    sim::WalkConfig<double> cfg = walk(0.15, 0.02, 10.0);
    cfg.noise = 0.0005;  // 0.5 mm
    cfg.seed = capstep_test::test_seed() + seed;
    CAPTURE(cfg.seed);
    const sim::WalkResult<double> r = sim::run_walk(cfg);
    CAPTURE(r.mean_vx, r.mean_vy, r.min_margin);
    CHECK_FALSE(r.fell);
    CHECK(std::fabs(r.mean_vx - 0.15) <= 0.1 * 0.15 + 0.005);
    CHECK(std::fabs(r.mean_vy - 0.02) <= 0.1 * 0.02 + 0.005);
  }
}

TEST_CASE("controller: with a measured velocity it walks the same and recovers larger pushes",
          "[capture_step][controller][closed_loop]") {
  sim::WalkConfig<double> cfg = walk(0.1, -0.02);
  cfg.measure_velocity = true;
  const sim::WalkResult<double> r = sim::run_walk(cfg);
  CHECK_FALSE(r.fell);
  CHECK(tracks(r.mean_vx, 0.1));
  CHECK(tracks(r.mean_vy, -0.02));
  sim::WalkConfig<double> pushed = walk(0, 0, 7.0);
  pushed.add_push(2.3, 0.0, 0.35);
  pushed.measure_velocity = true;
  CHECK(sim::run_walk(pushed).recovered);
}

TEMPLATE_TEST_CASE(
    "controller: bad dt / measurement / command give invalid_input and finite "
    "outputs",
    "[capture_step][controller]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 2, 1>;
  const Params<S> p = make_params<S>();
  Controller<S> ctl(p);
  Measurement<S> m;
  m.com_position = V(S(0), p.alpha);
  const Command<S> cmd{S(0.1), S(0)};
  (void)ctl.update(S(0.01), m, cmd);
  const S nan = std::numeric_limits<S>::quiet_NaN(), inf = std::numeric_limits<S>::infinity();
  auto finite = [](const ControllerOutput<S>& o) {
    return o.zmp.allFinite() && o.footstep.allFinite() && std::isfinite(o.remaining_time) &&
           o.end_of_step.position.allFinite() && o.end_of_step.velocity.allFinite() &&
           o.com_estimate.position.allFinite() && o.com_estimate.velocity.allFinite() &&
           std::isfinite(o.phase);
  };
  for (S dt : {S(0), S(-0.01), nan, inf}) {
    CAPTURE(dt);
    const ControllerOutput<S> o = ctl.update(dt, m, cmd);
    CHECK(o.status == Status::invalid_input);
    CHECK(finite(o));
  }
  Measurement<S> bad = m;
  bad.com_position.x() = nan;
  ControllerOutput<S> o = ctl.update(S(0.01), bad, cmd);
  CHECK(o.status == Status::invalid_input);
  CHECK(finite(o));
  bad = m;
  bad.has_velocity = true;
  bad.com_velocity = V(inf, S(0));
  o = ctl.update(S(0.01), bad, cmd);
  CHECK(o.status == Status::invalid_input);
  CHECK(finite(o));
  o = ctl.update(S(0.01), m, Command<S>{nan, S(0)});
  CHECK(o.status == Status::invalid_input);
  CHECK(finite(o));
  o = ctl.update(S(0.01), m, cmd);  // good input again
  CHECK(o.status != Status::invalid_input);
  CHECK(finite(o));
}

TEMPLATE_TEST_CASE("controller: the per-cycle update allocates nothing / exchanges included",
                   "[capture_step][controller][alloc]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 2, 1>;
  const Params<S> p = make_params<S>();
  for (bool balance_on : {true, false}) {
    ControllerConfig<S> cfg;
    cfg.balance = balance_on;
    Controller<S> ctl(p, cfg);
    sim::PendulumPlant<S> plant;
    plant.C = p.C;
    plant.com = {V(S(0), p.alpha), V::Zero()};
    ControllerOutput<S> out = ctl.reset(Side::right, plant.com_in_support(), Command<S>{S(0.1), S(0.02)});
    int exchanges = 0;
    Measurement<S> m;
    const auto n = capstep_test::count_allocations([&] {
      for (int k = 0; k < 200; ++k) {  // 2 s at 100 Hz: several support exchanges
        const S dt = S(0.01);
        plant.zmp_offset = out.zmp;
        if (out.remaining_time <= dt) {
          plant.integrate(out.remaining_time > S(0) ? out.remaining_time : S(0));
          plant.exchange(out.footstep);
          plant.integrate(dt - (out.remaining_time > S(0) ? out.remaining_time : S(0)));
        } else {
          plant.integrate(dt);
        }
        m.com_position = plant.com_in_support().position;
        out = ctl.update(dt, m, Command<S>{S(0.1), S(0.02)});
        exchanges += out.exchanged ? 1 : 0;
      }
    });
    CAPTURE(balance_on);
    CHECK(n == 0);
    CHECK(exchanges >= 4);
  }
}

TEST_CASE("controller: the end-of-step target is where the plant exchanges and the phase runs 0 to 1",
          "[capture_step][controller][closed_loop]") {
  sim::WalkConfig<double> cfg = walk(0.15, 0.03, 5.0);
  cfg.add_push(2.1, 0.2, -0.1);  // the prediction must hold after a push too (same ZMP held)
  const double dt = 1.0 / cfg.rate;
  const double C = make_params(cfg.limits).C;
  // Eigen members have no default value: zero them. (GCC 12 at -O3 otherwise reports a false
  // -Wmaybe-uninitialized for the reads below, which have_prev guards.)
  ControllerOutput<double> prev{};
  prev.zmp.setZero();
  prev.footstep.setZero();
  prev.last_step.setZero();
  prev.end_of_step = prev.com_estimate = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  bool have_prev = false;
  double worst = 0;
  int phase_drops = 0, phase_rises = 0, exchanges = 0;
  const sim::WalkResult<double> r = sim::run_walk(cfg, [&](const sim::CycleLog<double>& l) {
    const ControllerOutput<double>& o = *l.output;
    CHECK(o.phase >= 0);
    CHECK(o.phase <= 1);
    if (have_prev && o.exchanged) {
      ++exchanges;
      if (o.phase < prev.phase) ++phase_drops;
      // The true state at the exchange: back from now over the part of the cycle after it (ZMP
      // at the new foot), then into the old foot's frame.
      const double after = dt - prev.remaining_time;
      const lipm::PlanarStated now{l.com.position - l.foot, l.com.velocity};
      lipm::PlanarStated at = lipm::propagate(C, now, Vec2d::Zero().eval(), -after).state;
      at.position += prev.footstep;
      const double err = (at.position - prev.end_of_step.position).norm() +
                         (at.velocity - prev.end_of_step.velocity).norm() / C;
      // Right after the push the observer is still converging (its estimate is what the plan
      // starts from); later the plan must be exact.
      if (l.time < 2.1 || l.time > 2.6) worst = err > worst ? err : worst;
    } else if (have_prev) {
      if (o.phase >= prev.phase - 1e-12)
        ++phase_rises;
      else
        FAIL_CHECK("phase decreased within a step at t = " << l.time);
    }
    prev = o;
    have_prev = true;
  });
  REQUIRE_FALSE(r.fell);
  CHECK(exchanges >= 10);
  CHECK(phase_drops == exchanges);
  CHECK(phase_rises > 100);
  CAPTURE(worst);
  CHECK(worst < 1e-9);  // RK4 at 1 kHz against the closed-form plan
}

TEST_CASE("controller: float and double walk the same gait", "[capture_step][controller][closed_loop]") {
  sim::WalkConfig<float> f;
  f.command = {0.15f, 0.02f};
  f.duration = 8.0f;
  const sim::WalkResult<float> rf = sim::run_walk(f);
  const sim::WalkResult<double> rd = sim::run_walk(walk(0.15, 0.02));
  CHECK_FALSE(rf.fell);
  CHECK(rf.steps == rd.steps);
  CHECK(double(rf.mean_vx) == Approx(rd.mean_vx).margin(1e-3));
  CHECK(double(rf.mean_vy) == Approx(rd.mean_vy).margin(1e-3));
}

TEST_CASE(
    "controller: measured relative to both feet it walks bit for bit as when the caller knows the exchange",
    "[capture_step][controller][closed_loop]") {
  // The plant measures relative to the last output's support and swing feet
  // (Measurement::has_swing_foot) and never needs to know whether it exchanged within the cycle:
  // the controller takes the measurement relative to its own support after the update.
  sim::WalkConfig<double> cfg = walk(0.12, -0.03, 6.0);
  cfg.add_push(2.3, 0.15, 0.1);
  cfg.noise = 0.002;
  struct Logged {
    Vec2d zmp, footstep, position, velocity;
    double remaining;
    bool exchanged;
  };
  std::vector<Logged> told, both;
  const auto recorder = [](std::vector<Logged>& to) {
    return [&to](const sim::CycleLog<double>& l) {
      const ControllerOutput<double>& o = *l.output;
      to.push_back({o.zmp, o.footstep, o.com_estimate.position, o.com_estimate.velocity, o.remaining_time,
                    o.exchanged});
    };
  };
  const sim::WalkResult<double> a = sim::run_walk(cfg, recorder(told));
  cfg.measure_both_feet = true;
  const sim::WalkResult<double> b = sim::run_walk(cfg, recorder(both));
  REQUIRE_FALSE(a.fell);
  REQUIRE(told.size() == both.size());
  int exchanges = 0, differing = 0;
  for (std::size_t k = 0; k < told.size(); ++k) {
    const Logged &x = told[k], &y = both[k];
    exchanges += x.exchanged ? 1 : 0;
    const bool same = x.zmp == y.zmp && x.footstep == y.footstep && x.position == y.position &&
                      x.velocity == y.velocity && x.remaining == y.remaining && x.exchanged == y.exchanged;
    if (!same && differing++ == 0) FAIL_CHECK("cycle " << k << " differs");
  }
  CHECK(exchanges >= 10);
  CHECK(differing == 0);
  CHECK(a.steps == b.steps);
}

TEST_CASE("controller: a turned footstep turns the support frame at the exchange, for that step only",
          "[capture_step][controller]") {
  // Two controllers on the same measurements, one told the swing foot lands turned by yaw.
  // Rotations commute with the pendulum about the new foot's centre (the ZMP after the exchange)
  // and with the isotropic observer, so in the exchange cycle the turned one's estimate is the
  // other's turned by -yaw when its measurement is turned the same way.
  const Paramsd P = make_params(Limitsd{});
  const double yaw = 0.3, dt = 0.01;
  Eigen::Matrix2d R;  // by -yaw
  R << std::cos(yaw), std::sin(yaw), -std::sin(yaw), std::cos(yaw);
  Controllerd plain(P), turned(P);
  const lipm::PlanarStated apex{Vec2d(0, P.alpha), Vec2d(0.1, 0)};
  ControllerOutput<double> a = plain.reset(Side::right, apex, Commandd{0.1, 0});
  ControllerOutput<double> b = turned.reset(Side::right, apex, Commandd{0.1, 0});
  turned.set_footstep_yaw(yaw);
  int cycles = 0;
  while (!a.exchanged && cycles++ < 200) {
    Measurement<double> m;
    m.com_position = a.com_estimate.position;  // any measurement, the same for both
    const bool exchange_now = a.remaining_time <= dt;
    const Vec2d next = m.com_position - (exchange_now ? a.footstep : Vec2d::Zero());
    m.com_position = exchange_now ? next : m.com_position;
    Measurement<double> m_turned = m;
    if (exchange_now) m_turned.com_position = R * m.com_position;
    a = plain.update(dt, m, Commandd{0.1, 0});
    b = turned.update(dt, m_turned, Commandd{0.1, 0});
    if (!a.exchanged) {
      REQUIRE(b.com_estimate.position == a.com_estimate.position);
      REQUIRE(b.footstep == a.footstep);
    }
  }
  REQUIRE(a.exchanged);
  REQUIRE(b.exchanged);
  CHECK(a.last_step_yaw == 0);
  CHECK(b.last_step_yaw == yaw);
  const Vec2d expected_position = R * a.com_estimate.position,
              expected_velocity = R * a.com_estimate.velocity;
  CHECK((b.com_estimate.position - expected_position).norm() < 1e-14);
  CHECK((b.com_estimate.velocity - expected_velocity).norm() < 1e-13);
  CHECK((b.com_estimate.position - a.com_estimate.position).norm() > 1e-3);  // it did turn
  // The yaw held for that step only: the next exchange is not turned unless set again.
  ControllerOutput<double> c = b;
  for (int k = 0; k < 200 && !(c.exchanged && k > 0); ++k) {
    Measurement<double> m;
    m.com_position = c.com_estimate.position - (c.remaining_time <= dt ? c.footstep : Vec2d::Zero());
    c = turned.update(dt, m, Commandd{0.1, 0});
  }
  REQUIRE(c.exchanged);
  CHECK(c.last_step_yaw == 0);
}

TEST_CASE("controller: exchanges_within(dt) says before each update whether it exchanges the support",
          "[capture_step][controller]") {
  // The walker measures the CoM relative to the swing foot only when this says so.
  const Paramsd P = make_params(Limitsd{});
  Controllerd c(P);
  ControllerOutput<double> out =
      c.reset(Side::right, lipm::PlanarStated{Vec2d(0, P.alpha), Vec2d(0.1, 0)}, Commandd{0.1, 0});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  int exchanges = 0;
  for (int k = 0; k < 400; ++k) {
    // Mostly 10 ms, sometimes longer or invalid (no update then).
    const double dt = k % 37 == 5 ? 0.07 : k % 53 == 7 ? nan : k % 61 == 3 ? -0.01 : 0.01;
    Measurement<double> m;
    m.com_position = out.com_estimate.position;
    const bool predicted = c.exchanges_within(dt);
    out = c.update(dt, m, Commandd{0.1, 0});
    INFO("cycle " << k << ", dt " << dt);
    CHECK(predicted == out.exchanged);
    exchanges += out.exchanged ? 1 : 0;  // the estimate is then in the new support's frame already
  }
  CHECK(exchanges >= 5);
}
