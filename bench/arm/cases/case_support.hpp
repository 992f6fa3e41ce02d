// What a firmware benchmark component is, shared by the host case generator (double) and the
// Cortex-M firmware (float). A component is a struct with
//
//   static constexpr const char* name;           // printed by the firmware and the script
//   static constexpr int inputs, outputs;        // flat Scalar arrays per case
//   static constexpr int cases;                  // how many varied inputs the firmware runs
//   static constexpr capstep_fw::Tolerance tolerance[outputs];
//   template <class S> static void run(const S* in, S* out) noexcept;   // the timed call
//   static bool draw(capstep_fw::Rng&, double* in) noexcept;         // host: one input, or
//                                                                      // false to draw again
//
// A stateful component (a controller that a call advances) instead defines
//   template <class S> struct State;                                   // one per case, in RAM
//   template <class S> static void prepare(const S* in, State<S>&) noexcept;   // untimed
//   template <class S> static void run(State<S>&, const S* in, S* out) noexcept;  // timed
// and every timed pass starts from freshly prepared states.
//
// The host keeps only well-conditioned cases: moving any input by 8 float ulps (relative) must
// move every output by at most half its tolerance, and no status or flag may change. So
// a case sits away from branch points, clamps and decision thresholds, where float and double
// legitimately differ by more than rounding; those are the host test suite's business. The
// generator fails when it must reject more than half of the draws.
//
// The host draws the inputs, rounds them to float, computes the expected outputs in double and
// checks that its own float build agrees; the firmware recomputes every case in float on the
// target and compares (see bench/arm/README section in the top-level README).
#pragma once

#include <cmath>
#include <cstdint>
#include <type_traits>

#include <capstep/status.hpp>

namespace capstep_fw {

/// A float result passes if |got - expected| <= absolute + relative * |expected|.
struct Tolerance {
  float absolute;
  float relative;
};

/// Exact match, for status codes and flags.
inline constexpr Tolerance exact{0.0f, 0.0f};

template <typename Scalar>
inline bool within(Scalar got, Scalar expected, Tolerance tol) noexcept {
  if (!std::isfinite(got)) return false;
  return std::fabs(got - expected) <= Scalar(tol.absolute) + Scalar(tol.relative) * std::fabs(expected);
}

/// |got - expected| in units of the tolerance (0 for an exact match, > 1 fails).
template <typename Scalar>
inline Scalar error_ratio(Scalar got, Scalar expected, Tolerance tol) noexcept {
  const Scalar err = std::fabs(got - expected);
  const Scalar allowed = Scalar(tol.absolute) + Scalar(tol.relative) * std::fabs(expected);
  if (!std::isfinite(got)) return Scalar(1e30f);
  if (allowed > Scalar(0)) return err / allowed;
  return err == Scalar(0) ? Scalar(0) : Scalar(1e30f);
}

/// A status or flag as a Scalar output (small integers are exact in float).
template <typename Scalar>
inline Scalar code(capstep::Status status) noexcept {
  return static_cast<Scalar>(static_cast<int>(status));
}
template <typename Scalar>
inline Scalar flag(bool value) noexcept {
  return value ? Scalar(1) : Scalar(0);
}

/// True for a stateful component (one that defines `template <class S> struct State`).
template <class Case, class = void>
struct is_stateful : std::false_type {};
template <class Case>
struct is_stateful<Case, std::void_t<typename Case::template State<float>>> : std::true_type {};

/// One evaluation as the firmware does it: prepare (if stateful), then the call.
template <class Case, typename S>
inline void evaluate(const S* in, S* out) noexcept {
  if constexpr (is_stateful<Case>::value) {
    typename Case::template State<S> state;
    Case::prepare(in, state);
    Case::run(state, in, out);
  } else {
    Case::run(in, out);
  }
}

/// splitmix64: a small deterministic generator for the host's case drawing (no <random>).
struct Rng {
  std::uint64_t state;
  std::uint64_t next() noexcept {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform(double lo, double hi) noexcept {
    return lo + (hi - lo) * static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0);
  }
};

}  // namespace capstep_fw
