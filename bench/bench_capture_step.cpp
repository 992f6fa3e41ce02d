// Capture-step components: reference (once per step), balance (per cycle, with and without the
// Jacobians) and the whole controller update (per cycle), float and double.
#include <random>
#include <vector>

#include <capstep/capture_step/balance.hpp>
#include <capstep/capture_step/controller.hpp>
#include <capstep/capture_step/reference.hpp>
#include <capstep/sim/lipm_walk.hpp>

#include "bench_support.hpp"

namespace {

namespace cs = capstep::capture_step;
using capstep::Side;
using capstep::support_from_swing_sign;

template <typename Scalar>
capstep_bench::InputRing<cs::Command<Scalar>> random_commands() {
  capstep_bench::InputRing<cs::Command<Scalar>> ring;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> vx(-0.3, 0.3), vy(-0.05, 0.05);
  for (auto& c : ring.items) c = {Scalar(vx(rng)), Scalar(vy(rng))};
  return ring;
}

template <typename Scalar>
void BM_capture_reference(benchmark::State& state) {
  const cs::Params<Scalar> p = cs::make_params<Scalar>();
  auto commands = random_commands<Scalar>();
  Scalar side = Scalar(1);
  capstep_bench::AllocationMeter allocs;
  for (auto _ : state) {
    auto r = cs::reference(p, commands(), support_from_swing_sign(side));
    side = -side;
    benchmark::DoNotOptimize(r);
  }
  allocs.report(state);
}

/// Balance inputs: states along the gait plus pushes, with the matching remaining time.
template <typename Scalar>
struct BalanceInput {
  cs::Reference<Scalar> ref;
  capstep::lipm::PlanarState<Scalar> com;
  Scalar remaining;
  Scalar side;
};

template <typename Scalar>
capstep_bench::InputRing<BalanceInput<Scalar>> balance_inputs(const cs::Params<Scalar>& p) {
  capstep_bench::InputRing<BalanceInput<Scalar>> ring;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> phase(-1.0, 0.95), push(-0.2, 0.2);
  auto commands = random_commands<Scalar>();
  for (std::size_t i = 0; i < 64; ++i) {
    const Scalar side = i % 2 ? Scalar(1) : Scalar(-1);
    const cs::Reference<Scalar> ref = cs::reference(p, commands(), support_from_swing_sign(side));
    const Scalar t = Scalar(phase(rng)) * ref.half_step_time;
    const capstep::lipm::PlanarState<Scalar> apex{
        Eigen::Matrix<Scalar, 2, 1>(Scalar(0), side * p.alpha),
        Eigen::Matrix<Scalar, 2, 1>(ref.apex_velocity_x, Scalar(0))};
    auto com = capstep::lipm::propagate(p.C, apex, Eigen::Matrix<Scalar, 2, 1>::Zero().eval(), t).state;
    com.velocity += Eigen::Matrix<Scalar, 2, 1>(Scalar(push(rng)), Scalar(push(rng)));
    ring.items[i] = {ref, com, ref.half_step_time - t, side};
  }
  return ring;
}

template <typename Scalar, bool Jacobians>
void BM_capture_balance(benchmark::State& state) {
  const cs::Params<Scalar> p = cs::make_params<Scalar>();
  auto inputs = balance_inputs(p);
  cs::FootstepJacobian<Scalar> J;
  cs::TimeJacobian<Scalar> JT;
  capstep_bench::AllocationMeter allocs;
  for (auto _ : state) {
    const BalanceInput<Scalar>& in = inputs();
    auto b = Jacobians ? cs::balance(p, in.ref, in.com, in.remaining, support_from_swing_sign(in.side),
                                     Scalar(0), &J, &JT)
                       : cs::balance(p, in.ref, in.com, in.remaining, support_from_swing_sign(in.side));
    benchmark::DoNotOptimize(b);
    benchmark::DoNotOptimize(J);
  }
  allocs.report(state);
}

/// The controller update, replaying the measurements of a closed-loop walk (with pushes) at
/// 100 Hz: the controller is deterministic, so from the same reset it reproduces that walk.
template <typename Scalar>
void BM_capture_controller_update(benchmark::State& state) {
  capstep::sim::WalkConfig<Scalar> cfg;
  cfg.command = {Scalar(0.15), Scalar(0.02)};
  cfg.duration = Scalar(20);
  cfg.add_push(Scalar(5), Scalar(0.2), Scalar(0.1));
  cfg.add_push(Scalar(12), Scalar(-0.1), Scalar(-0.15));
  std::vector<cs::Measurement<Scalar>> measurements;
  measurements.reserve(2100);
  const auto r = capstep::sim::run_walk(cfg, [&](const capstep::sim::CycleLog<Scalar>& l) {
    cs::Measurement<Scalar> m;
    m.com_position = l.com.position - l.foot;
    measurements.push_back(m);
  });
  if (r.fell) state.SkipWithError("the recorded walk fell");
  const cs::Params<Scalar> p = cs::make_params(cfg.limits);
  cs::Controller<Scalar> ctl(p);
  const capstep::lipm::PlanarState<Scalar> start{Eigen::Matrix<Scalar, 2, 1>(Scalar(0), p.alpha),
                                                 Eigen::Matrix<Scalar, 2, 1>::Zero()};
  (void)ctl.reset(Side::right, start, cfg.command);
  const Scalar dt = Scalar(1) / cfg.rate;
  std::size_t k = 0;
  capstep_bench::AllocationMeter allocs;
  for (auto _ : state) {
    if (k == measurements.size()) {  // once per 2000 cycles
      k = 0;
      (void)ctl.reset(Side::right, start, cfg.command);
    }
    auto out = ctl.update(dt, measurements[k++], cfg.command);
    benchmark::DoNotOptimize(out);
  }
  allocs.report(state);
}

BENCHMARK_TEMPLATE(BM_capture_reference, float);
BENCHMARK_TEMPLATE(BM_capture_reference, double);
BENCHMARK_TEMPLATE(BM_capture_balance, float, false);
BENCHMARK_TEMPLATE(BM_capture_balance, double, false);
BENCHMARK_TEMPLATE(BM_capture_balance, float, true);
BENCHMARK_TEMPLATE(BM_capture_balance, double, true);
BENCHMARK_TEMPLATE(BM_capture_controller_update, float);
BENCHMARK_TEMPLATE(BM_capture_controller_update, double);

}  // namespace
