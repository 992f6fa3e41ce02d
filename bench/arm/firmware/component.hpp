// The firmware's component registry: every linked component object adds one Component to the
// .capstep_components section (bench/arm/mps2-an500.ld), so an image runs whatever it links.
#pragma once

#include <cstdint>

#include "case_support.hpp"

namespace capstep_fw {

struct Component {
  const char* name;
  std::uint32_t cases;
  std::uint32_t outputs;
  void (*call)(std::uint32_t case_index, float* out) noexcept;  ///< the timed call
  void (*prepare)(std::uint32_t case_index) noexcept;  ///< untimed set-up of a stateful call, or null
  const float* expected;                               ///< [cases][outputs], host-computed
  const Tolerance* tolerance;                          ///< [outputs]
};

/// Runs, checks and times every registered component; true if all results match (main.cpp).
bool run_components() noexcept;

}  // namespace capstep_fw
