// RapidCheck's Catch2 integration and generators for bounded real numbers (RapidCheck's own
// arbitrary<double> spans the whole range, which is not what a property over physical states
// wants). Empty without RapidCheck (CAPSTEP_HAVE_RAPIDCHECK, tests/support/CMakeLists.txt): the
// units then build their deterministic cases only.
#pragma once

#ifdef CAPSTEP_HAVE_RAPIDCHECK
#include <cstdint>

#include <rapidcheck.h>
#include <rapidcheck/catch.h>

namespace capstep_test {

/// Uniform-ish real in [lo, hi] with 2^24 steps; shrinks toward lo.
template <typename Scalar>
rc::Gen<Scalar> gen_real(double lo, double hi) {
  return rc::gen::map(rc::gen::inRange<std::int32_t>(0, (1 << 24) + 1), [lo, hi](std::int32_t i) {
    return static_cast<Scalar>(lo + (hi - lo) * (static_cast<double>(i) / double(1 << 24)));
  });
}

}  // namespace capstep_test
#endif  // CAPSTEP_HAVE_RAPIDCHECK
