// Interpolation curves (thesis 4.4-4.6): one sample (value and two derivatives) per call, float
// and double, over a ring of phases in [0, 1].
#include <random>

#include <capstep/curves.hpp>

#include "bench_support.hpp"

namespace {

namespace cv = capstep::curves;

template <typename Scalar>
capstep_bench::InputRing<Scalar> random_phases() {
  capstep_bench::InputRing<Scalar> ring;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> phase(0.0, 1.0);
  for (auto& p : ring.items) p = Scalar(phase(rng));
  return ring;
}

/// Benchmarks `curve(phase)` for a ring of phases; `curve` is a stateless functor.
template <typename Scalar, typename Curve>
void run_curve(benchmark::State& state, Curve curve) {
  auto phases = random_phases<Scalar>();
  capstep_bench::AllocationMeter allocs;
  for (auto _ : state) {
    const cv::CurveSample<Scalar> s = curve(phases());
    benchmark::DoNotOptimize(s);
  }
  allocs.report(state);
}

template <typename Scalar>
void BM_curves_smoothstep(benchmark::State& state) {
  run_curve<Scalar>(state, [](Scalar p) { return cv::smoothstep(p); });
}
template <typename Scalar>
void BM_curves_quintic(benchmark::State& state) {
  run_curve<Scalar>(state, [](Scalar p) { return cv::quintic(p); });
}
template <typename Scalar>
void BM_curves_linear_sine_blend(benchmark::State& state) {
  run_curve<Scalar>(state, [](Scalar p) { return cv::linear_sine_blend(p, Scalar(0.6)); });
}
template <typename Scalar>
void BM_curves_sagittal(benchmark::State& state) {
  run_curve<Scalar>(state, [](Scalar p) { return cv::sagittal(p, Scalar(1.5)); });
}
template <typename Scalar>
void BM_curves_lateral(benchmark::State& state) {
  run_curve<Scalar>(state, [](Scalar p) { return cv::lateral(p); });
}
template <typename Scalar>
void BM_curves_lift(benchmark::State& state) {
  run_curve<Scalar>(state, [](Scalar p) { return cv::lift(p); });
}
template <typename Scalar>
void BM_curves_push_lift(benchmark::State& state) {
  run_curve<Scalar>(state, [](Scalar p) { return cv::push_lift(p, Scalar(0.2), Scalar(0.5)); });
}

}  // namespace

BENCHMARK_TEMPLATE(BM_curves_smoothstep, float);
BENCHMARK_TEMPLATE(BM_curves_smoothstep, double);
BENCHMARK_TEMPLATE(BM_curves_quintic, float);
BENCHMARK_TEMPLATE(BM_curves_quintic, double);
BENCHMARK_TEMPLATE(BM_curves_linear_sine_blend, float);
BENCHMARK_TEMPLATE(BM_curves_linear_sine_blend, double);
BENCHMARK_TEMPLATE(BM_curves_sagittal, float);
BENCHMARK_TEMPLATE(BM_curves_sagittal, double);
BENCHMARK_TEMPLATE(BM_curves_lateral, float);
BENCHMARK_TEMPLATE(BM_curves_lateral, double);
BENCHMARK_TEMPLATE(BM_curves_lift, float);
BENCHMARK_TEMPLATE(BM_curves_lift, double);
BENCHMARK_TEMPLATE(BM_curves_push_lift, float);
BENCHMARK_TEMPLATE(BM_curves_push_lift, double);
