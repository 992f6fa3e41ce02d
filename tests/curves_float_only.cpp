// Instantiates every curve for float in a translation unit compiled with -Wdouble-promotion
// -Wconversion (see tests/CMakeLists.txt): proves the float path does no double math, as the ARM
// build requires. The sum is used by test_curves.cpp so nothing here is dead code.
#include <capstep/curves.hpp>

float curves_float_only_sum(float phase, float parameter) noexcept {
  namespace c = capstep::curves;
  const c::CurveSamplef samples[] = {
      c::smoothstep(phase),
      c::quintic(phase),
      c::linear_sine_blend(phase, parameter),
      c::sagittal(phase, parameter),
      c::sagittal(phase),
      c::lateral(phase),
      c::lift(phase),
      c::push_lift(phase, parameter),
      c::push_lift(phase, parameter, parameter),
  };
  float sum = 0.0f;
  for (const c::CurveSamplef& s : samples) {
    sum += s.value + s.first_derivative + s.second_derivative;
  }
  return sum;
}

double curves_double_sum(double phase, double parameter) noexcept {
  namespace c = capstep::curves;
  return c::push_lift(phase, parameter, parameter).value + c::sagittal(phase, parameter).value +
         c::linear_sine_blend(phase, parameter).value + c::lift(phase).value + c::lateral(phase).value +
         c::quintic(phase).value + c::smoothstep(phase).value;
}
