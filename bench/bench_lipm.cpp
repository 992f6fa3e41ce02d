// LIPM closed forms: propagation and both inverse time functions, float and double.
#include <random>

#include <capstep/lipm.hpp>

#include "bench_support.hpp"

namespace {

using capstep::lipm::PendulumState;

template <typename Scalar>
capstep_bench::InputRing<PendulumState<Scalar>> random_states() {
  capstep_bench::InputRing<PendulumState<Scalar>> ring;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-0.05, 0.05), vel(-0.4, 0.4);
  for (auto& s : ring.items) s = {Scalar(pos(rng)), Scalar(vel(rng))};
  return ring;
}

/// Propagation times [s] up to a step: varied, so exp(C t) cannot be hoisted out of the loop.
template <typename Scalar>
capstep_bench::InputRing<Scalar, 61> random_times() {
  capstep_bench::InputRing<Scalar, 61> ring;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> time(0.0, 0.3);
  for (auto& t : ring.items) t = Scalar(time(rng));
  return ring;
}

template <typename Scalar>
void BM_lipm_propagate(benchmark::State& state) {
  auto inputs = random_states<Scalar>();
  auto times = random_times<Scalar>();
  const Scalar C = capstep::lipm::pendulum_constant(Scalar(0.25)).C;
  capstep_bench::AllocationMeter allocs;
  for (auto _ : state) {
    auto out = capstep::lipm::propagate(C, inputs(), Scalar(0.01), times());
    benchmark::DoNotOptimize(out);
  }
  allocs.report(state);
}

template <typename Scalar>
void BM_lipm_time_to_position(benchmark::State& state) {
  auto inputs = random_states<Scalar>();
  const Scalar C = capstep::lipm::pendulum_constant(Scalar(0.25)).C;
  capstep_bench::AllocationMeter allocs;
  for (auto _ : state) {
    auto out = capstep::lipm::time_to_position(C, inputs(), Scalar(0), Scalar(0.037));
    benchmark::DoNotOptimize(out);
  }
  allocs.report(state);
}

template <typename Scalar>
void BM_lipm_time_to_velocity(benchmark::State& state) {
  auto inputs = random_states<Scalar>();
  const Scalar C = capstep::lipm::pendulum_constant(Scalar(0.25)).C;
  capstep_bench::AllocationMeter allocs;
  for (auto _ : state) {
    auto out = capstep::lipm::time_to_velocity(C, inputs(), Scalar(0), Scalar(0.2));
    benchmark::DoNotOptimize(out);
  }
  allocs.report(state);
}

}  // namespace

BENCHMARK_TEMPLATE(BM_lipm_propagate, float);
BENCHMARK_TEMPLATE(BM_lipm_propagate, double);
BENCHMARK_TEMPLATE(BM_lipm_time_to_position, float);
BENCHMARK_TEMPLATE(BM_lipm_time_to_position, double);
BENCHMARK_TEMPLATE(BM_lipm_time_to_velocity, float);
BENCHMARK_TEMPLATE(BM_lipm_time_to_velocity, double);
