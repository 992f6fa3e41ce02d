// Interpolation curves (thesis 4.4-4.6): one sample (value and two derivatives) per call, float
// and double, over a ring of phases in [0, 1].
#include <capstep/curves.hpp>
#include <random>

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

// One functor per curve (shape parameters fixed at typical values).
#define CAPSTEP_BENCH_CURVE(Name, call)                 \
  struct Name {                                         \
    template <typename S>                               \
    cv::CurveSample<S> operator()(S p) const noexcept { \
      return call;                                      \
    }                                                   \
  };
CAPSTEP_BENCH_CURVE(Smoothstep, cv::smoothstep(p))
CAPSTEP_BENCH_CURVE(Quintic, cv::quintic(p))
CAPSTEP_BENCH_CURVE(LinearSineBlend, cv::linear_sine_blend(p, S(0.6)))
CAPSTEP_BENCH_CURVE(Sagittal, cv::sagittal(p, S(1.5)))
CAPSTEP_BENCH_CURVE(Lateral, cv::lateral(p))
CAPSTEP_BENCH_CURVE(Lift, cv::lift(p))
CAPSTEP_BENCH_CURVE(PushLift, cv::push_lift(p, S(0.2), S(0.5)))
#undef CAPSTEP_BENCH_CURVE

/// One sample of `Curve` per iteration over a ring of phases.
template <typename Scalar, typename Curve>
void BM_curve(benchmark::State& state) {
  auto phases = random_phases<Scalar>();
  const Curve curve{};
  capstep_bench::AllocationMeter allocs;
  for (auto _ : state) {
    const cv::CurveSample<Scalar> s = curve(phases());
    benchmark::DoNotOptimize(s);
  }
  allocs.report(state);
}

}  // namespace

BENCHMARK_TEMPLATE(BM_curve, float, Smoothstep);
BENCHMARK_TEMPLATE(BM_curve, double, Smoothstep);
BENCHMARK_TEMPLATE(BM_curve, float, Quintic);
BENCHMARK_TEMPLATE(BM_curve, double, Quintic);
BENCHMARK_TEMPLATE(BM_curve, float, LinearSineBlend);
BENCHMARK_TEMPLATE(BM_curve, double, LinearSineBlend);
BENCHMARK_TEMPLATE(BM_curve, float, Sagittal);
BENCHMARK_TEMPLATE(BM_curve, double, Sagittal);
BENCHMARK_TEMPLATE(BM_curve, float, Lateral);
BENCHMARK_TEMPLATE(BM_curve, double, Lateral);
BENCHMARK_TEMPLATE(BM_curve, float, Lift);
BENCHMARK_TEMPLATE(BM_curve, double, Lift);
BENCHMARK_TEMPLATE(BM_curve, float, PushLift);
BENCHMARK_TEMPLATE(BM_curve, double, PushLift);
