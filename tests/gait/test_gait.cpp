// The walker's parts that stand alone: command rate limiting, the state machine and the servo
// target correction (include/capstep/gait/). Properties over random inputs, float and double.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <vector>

#include "alloc_counter.hpp"
#include "generators.hpp"

#include "capstep/gait/command.hpp"
#include "capstep/gait/servo_correction.hpp"
#include "capstep/gait/state_machine.hpp"

using namespace capstep;
using namespace capstep::gait;

namespace {

template <typename S>
S slack() {
  return S(16) * std::numeric_limits<S>::epsilon();
}

}  // namespace

TEMPLATE_TEST_CASE("command filter: bad input decelerates or holds, never NaN", "[gait]", float, double) {
  using S = TestType;
  CommandFilter<S> f;
  f.current = {S(0.2), S(-0.05), S(0.5)};
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const CommandUpdate u = f.update({nan, S(0), S(0)}, S(0.01));
  CHECK(u.status == Status::invalid_input);
  CHECK(f.current.vx == Approx(0.2 - 0.004).epsilon(1e-5));  // toward zero by accel * dt
  CHECK(std::abs(f.current.vy) < S(0.05));
  const VelocityCommand<S> held = f.current;
  CHECK(f.update({S(0.1), S(0), S(0)}, S(0)).status == Status::invalid_parameter);
  CHECK(f.update({S(0.1), S(0), S(0)}, nan).status == Status::invalid_parameter);
  CHECK(f.current.vx == held.vx);
  f.limits.accel_x = S(-1);
  CHECK(f.update({S(0.1), S(0), S(0)}, S(0.01)).status == Status::invalid_parameter);
  CHECK(std::isfinite(f.current.vx));
}

TEST_CASE("state machine: start, walk, stop over two steps, settle, fall, reset", "[gait]") {
  WalkerStateMachined sm;
  sm.params.shift_time = 0.03;
  StateInput<double> in;
  in.dt = 0.01;
  CHECK(sm.update(in).state == WalkerState::standing);
  in.walk_request = true;
  StateUpdate u = sm.update(in);
  CHECK(u.state == WalkerState::starting);
  CHECK(sm.shift_elapsed() == Approx(0.01));
  CHECK_FALSE(u.shift_done);
  CHECK(sm.update(in).state == WalkerState::starting);
  in.walk_request = false;  // the start runs to its end anyway
  u = sm.update(in);
  CHECK(u.state == WalkerState::starting);
  CHECK(u.shift_done);                                  // 0.03 s: the walker takes its last start step now
  CHECK(sm.update(in).state == WalkerState::stopping);  // the request was withdrawn
  in.walk_request = true;
  CHECK(sm.update(in).state == WalkerState::walking);
  in.walk_request = false;
  CHECK(sm.update(in).state == WalkerState::stopping);
  in.support_exchanged = true;
  CHECK(sm.update(in).state == WalkerState::stopping);
  u = sm.update(in);
  CHECK(u.state == WalkerState::settling);  // two steps: the CoM shifts back
  CHECK(sm.update(in).state == WalkerState::settling);
  in.walk_request = true;  // a request during the settle waits for its end
  CHECK(sm.update(in).shift_done);
  CHECK(sm.update(in).state == WalkerState::standing);
  in.walk_request = false;
  in.torso_tilt = 1.0;
  CHECK(sm.update(in).state == WalkerState::fallen);
  in.torso_tilt = 0.05;
  CHECK(sm.update(in).state == WalkerState::fallen);  // no reset
  in.reset = true;
  CHECK(sm.update(in).state == WalkerState::settling);
  // A leg joint lost mid-shift: joint_fault at once, even frozen; a reset while the joint is
  // still missing changes nothing; once it is back, the reset settles.
  in.reset = false;
  in.frozen = true;
  in.joint_fault = true;
  CHECK(sm.update(in).state == WalkerState::joint_fault);
  in.frozen = false;
  in.reset = true;
  CHECK(sm.update(in).state == WalkerState::joint_fault);
  in.joint_fault = false;
  CHECK(sm.update(in).state == WalkerState::settling);
  CHECK(std::string(to_string(WalkerState::stopping)) == "stopping");
  CHECK(std::string(to_string(WalkerState::starting)) == "starting");
  CHECK(std::string(to_string(WalkerState::settling)) == "settling");
  CHECK(std::string(to_string(WalkerState::joint_fault)) == "joint_fault");
}

TEMPLATE_TEST_CASE("servo correction: NaN and bad parameters give finite targets and a status", "[gait]",
                   float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 3, 1>;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  ServoCorrectionParams<S> p;
  const V target(S(0.1), nan, S(0.3));
  const V measured(nan, S(0.2), S(0.0));
  const auto out = correct_servo_targets(p, target, measured);
  CHECK(out.status == Status::invalid_input);
  CHECK(out.target.allFinite());
  CHECK(out.target[0] == S(0.1));  // unknown measurement: target kept
  CHECK(out.target[1] == S(0.2));  // unknown target: hold the measured angle
  CHECK(out.target[2] > S(0.3));   // the good joint is still corrected
  p.gain = nan;
  const auto bad = correct_servo_targets(p, V(S(0.1), S(0.2), S(0.3)), V::Zero().eval());
  CHECK(bad.status == Status::invalid_parameter);
  CHECK(bad.target == V(S(0.1), S(0.2), S(0.3)));
}

TEST_CASE("gait parts allocate nothing per cycle", "[gait]") {
  CommandFilterd f;
  WalkerStateMachined sm;
  ServoCorrectionParamsd p;
  Eigen::Matrix<double, 12, 1> target = Eigen::Matrix<double, 12, 1>::Constant(0.3),
                               measured = Eigen::Matrix<double, 12, 1>::Zero();
  double sink = 0;
  const std::size_t n = capstep_test::count_allocations([&] {
    for (int k = 0; k < 100; ++k) {
      (void)f.update({0.2, 0.0, 0.1}, 0.01);
      StateInput<double> in;
      in.walk_request = k % 7 != 0;
      (void)sm.update(in);
      sink += correct_servo_targets(p, target, measured).target[0];
    }
  });
  CHECK(n == 0);
  CHECK(std::isfinite(sink));
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
// Properties (RapidCheck): skipped in a build without it (tests/support/CMakeLists.txt).

TEMPLATE_TEST_CASE("command filter: rate and magnitude limits hold for any target sequence", "[gait]", float,
                   double) {
  using S = TestType;
  rc::prop("each axis moves by at most accel * dt (V_x toward zero: brake_x * dt, never past it)", [] {
    CommandFilter<S> f;
    f.limits.brake_x = *capstep_test::gen_real<S>(S(0.05), S(2));
    const auto steps = *rc::gen::inRange(1, 200);
    for (int k = 0; k < steps; ++k) {
      const VelocityCommand<S> target{*capstep_test::gen_real<S>(-1, 1), *capstep_test::gen_real<S>(-1, 1),
                                      *capstep_test::gen_real<S>(-3, 3)};
      const S dt = *capstep_test::gen_real<S>(0.001, 0.05);
      const VelocityCommand<S> before = f.current;
      const CommandUpdate u = f.update(target, dt);
      RC_ASSERT(u.status == Status::ok);
      const auto& L = f.limits;
      const bool slower = std::abs(f.current.vx) < std::abs(before.vx);
      RC_ASSERT(std::abs(f.current.vx - before.vx) <=
                (slower ? L.brake_x : L.accel_x) * dt * (1 + slack<S>()) + slack<S>());
      RC_ASSERT(!(before.vx * f.current.vx < S(0)));  // a reversal stops at zero first
      RC_ASSERT(std::abs(f.current.vy - before.vy) <= L.accel_y * dt * (1 + slack<S>()) + slack<S>());
      RC_ASSERT(std::abs(f.current.vyaw - before.vyaw) <= L.accel_yaw * dt * (1 + slack<S>()) + slack<S>());
      RC_ASSERT(f.current.vx <= L.max_forward && f.current.vx >= -L.max_backward);
      RC_ASSERT(std::abs(f.current.vy) <= L.max_lateral);
      RC_ASSERT(std::abs(f.current.vyaw) <= L.max_turn);
      const bool beyond = target.vx > L.max_forward || target.vx < -L.max_backward ||
                          std::abs(target.vy) > L.max_lateral || std::abs(target.vyaw) > L.max_turn;
      RC_ASSERT(u.clamped == beyond);
    }
  });
  rc::prop("a reachable target is reached exactly, in ceil(distance / (accel dt)) cycles", [] {
    CommandFilter<S> f;
    const S target_vx = *capstep_test::gen_real<S>(-0.15, 0.3);
    const S dt = S(0.01);
    const int expected =
        static_cast<int>(std::ceil(std::abs(double(target_vx)) / (double(f.limits.accel_x) * 0.01) - 1e-4));
    int cycles = 0;
    while (f.current.vx != target_vx && cycles < 1000) {
      (void)f.update(VelocityCommand<S>{target_vx, 0, 0}, dt);
      ++cycles;
    }
    RC_ASSERT(f.current.vx == target_vx);
    RC_ASSERT(std::abs(cycles - expected) <= 1);
  });
}

TEMPLATE_TEST_CASE("state machine: every transition has its cause", "[gait]", float, double) {
  using S = TestType;
  rc::prop("random input sequences", [] {
    WalkerStateMachine<S> sm;
    sm.params.stop_steps = *rc::gen::inRange(0, 4);
    sm.params.shift_time = *rc::gen::element(S(0), S(0.05), S(0.8));
    int exchanges_while_stopping = 0;
    S shift_time_so_far = S(0), last_shift_dt = S(0);  // the test's own clock of the current shift
    const auto steps = *rc::gen::inRange(1, 300);
    for (int k = 0; k < steps; ++k) {
      StateInput<S> in;
      in.dt = *rc::gen::weightedElement<S>({{8, S(0.01)}, {1, S(0.004)}, {1, S(0)}});
      in.walk_request = *rc::gen::arbitrary<bool>();
      in.support_exchanged = *rc::gen::arbitrary<bool>();
      in.frozen = *rc::gen::weightedElement<bool>({{1, true}, {6, false}});
      in.reset = *rc::gen::weightedElement<bool>({{1, true}, {4, false}});
      in.joint_fault = *rc::gen::weightedElement<bool>({{1, true}, {8, false}});
      in.torso_tilt = *rc::gen::weightedElement<S>(
          {{8, S(0.05)}, {2, S(0.4)}, {1, S(0.9)}, {1, std::numeric_limits<S>::quiet_NaN()}});
      const WalkerState before = sm.state();
      const StateUpdate u = sm.update(in);
      const WalkerState after = u.state;
      const bool shift = after == WalkerState::starting || after == WalkerState::settling;
      RC_ASSERT(after == sm.state());
      RC_ASSERT(u.changed == (after != before));
      RC_ASSERT(sm.frozen() == in.frozen);
      const bool nan_tilt = !std::isfinite(in.torso_tilt);
      RC_ASSERT(u.status == (nan_tilt ? Status::invalid_input : Status::ok));
      const bool falls = !nan_tilt && in.torso_tilt > sm.params.fall_tilt;
      if (falls) RC_ASSERT(after == WalkerState::fallen);
      // A joint fault is entered from any state but fallen, frozen or not, and left only by a
      // reset once every joint is read again and the robot is upright (or by a fall).
      if (!falls && in.joint_fault && before != WalkerState::fallen)
        RC_ASSERT(after == WalkerState::joint_fault);
      if (after == WalkerState::joint_fault && before != WalkerState::joint_fault) RC_ASSERT(in.joint_fault);
      if (before == WalkerState::joint_fault && after != WalkerState::joint_fault &&
          after != WalkerState::fallen) {
        RC_ASSERT(in.reset && !in.frozen && !in.joint_fault && in.torso_tilt < sm.params.upright_tilt);
        RC_ASSERT(after == WalkerState::settling);
      }
      const bool fault = after == WalkerState::fallen || after == WalkerState::joint_fault;
      if (after == WalkerState::fallen && before != WalkerState::fallen) {
        RC_ASSERT(!nan_tilt && in.torso_tilt > sm.params.fall_tilt);
      }
      if (before == WalkerState::fallen && after != WalkerState::fallen) {
        RC_ASSERT(in.reset && !in.frozen && !in.joint_fault && in.torso_tilt < sm.params.upright_tilt);
        RC_ASSERT(after == WalkerState::settling);  // the CoM back between the feet first
      }
      if (in.frozen && !fault) RC_ASSERT(after == before);
      // Walking starts with the start's shift, and only on a request.
      if (before == WalkerState::standing && after != before && !fault) {
        RC_ASSERT(after == WalkerState::starting);
        RC_ASSERT(in.walk_request);
      }
      if (after == WalkerState::walking && before != WalkerState::walking) {
        RC_ASSERT(before == WalkerState::starting || before == WalkerState::stopping);
        RC_ASSERT(in.walk_request);
      }
      if (before == WalkerState::walking && after == WalkerState::stopping) RC_ASSERT(!in.walk_request);
      // A shift runs to its end: it leaves only for a fall, or once its time is up.
      if ((before == WalkerState::starting || before == WalkerState::settling) && after != before && !fault) {
        RC_ASSERT(shift_time_so_far + S(0.5) * last_shift_dt >= sm.params.shift_time);
        RC_ASSERT(after == (before == WalkerState::starting
                                ? (in.walk_request ? WalkerState::walking : WalkerState::stopping)
                                : WalkerState::standing));
      }
      RC_ASSERT(!(before == WalkerState::walking && after == WalkerState::standing));
      RC_ASSERT(!(before == WalkerState::standing && after == WalkerState::walking));
      if (before == WalkerState::stopping && !in.frozen && in.support_exchanged && !in.walk_request)
        ++exchanges_while_stopping;
      if (before == WalkerState::stopping && after == WalkerState::settling) {
        RC_ASSERT(exchanges_while_stopping >= sm.params.stop_steps);
      }
      if (after != WalkerState::stopping) exchanges_while_stopping = 0;
      // The shift's clock: the sum of this shift's dt, the entering update's included; done once
      // it is within half a step of shift_time.
      if (shift && (after != before || !in.frozen)) {
        shift_time_so_far = (after != before ? S(0) : shift_time_so_far) + in.dt;
        last_shift_dt = in.dt;
        RC_ASSERT(sm.shift_elapsed() == shift_time_so_far);
        RC_ASSERT(u.shift_done == (shift_time_so_far + S(0.5) * in.dt >= sm.params.shift_time));
      } else {
        RC_ASSERT(!u.shift_done);
      }
    }
  });
}

TEMPLATE_TEST_CASE("servo correction: dead band, sign, bound, continuity", "[gait]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 12, 1>;
  rc::prop("per joint", [] {
    ServoCorrectionParams<S> p;
    p.threshold = *capstep_test::gen_real<S>(0, 0.05);
    p.gain = *capstep_test::gen_real<S>(0, 2);
    p.max_correction = *capstep_test::gen_real<S>(0, 0.3);
    V target, measured;
    for (int i = 0; i < 12; ++i) {
      target[i] = *capstep_test::gen_real<S>(-2, 2);
      measured[i] = target[i] + *capstep_test::gen_real<S>(-0.4, 0.4);
    }
    const auto out = correct_servo_targets(p, target, measured);
    RC_ASSERT(out.status == Status::ok);
    for (int i = 0; i < 12; ++i) {
      const S e = target[i] - measured[i];
      const S c = out.target[i] - target[i];
      RC_ASSERT(std::abs(c) <= p.max_correction * (1 + slack<S>()) + S(4) * slack<S>());
      if (std::abs(e) <= p.threshold) RC_ASSERT(c == S(0));
      if (c != S(0)) RC_ASSERT((c > S(0)) == (e > S(0)));
      const S expected = std::min(p.gain * (std::abs(e) - p.threshold), p.max_correction);
      if (std::abs(e) > p.threshold) RC_ASSERT(std::abs(std::abs(c) - expected) <= S(8) * slack<S>() * S(4));
    }
    // Lipschitz in the measurement with constant gain: no jump at the dead band's edge.
    V nudged = measured;
    const S h = S(1e-3);
    for (int i = 0; i < 12; ++i) nudged[i] += h;
    const auto out2 = correct_servo_targets(p, target, nudged);
    for (int i = 0; i < 12; ++i) {
      RC_ASSERT(std::abs(out2.target[i] - out.target[i]) <= p.gain * h * S(1.01) + S(8) * slack<S>() * S(4));
    }
  });
}

#endif  // CAPSTEP_HAVE_RAPIDCHECK
