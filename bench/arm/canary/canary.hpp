// A canary component: registered like a real one (so --gc-sections keeps it), whose call does
// something the no-heap firmware forbids. bench/arm/cortex-m7 checks each canary FAILS to link.
#pragma once

#include "component.hpp"

#define CAPSTEP_FW_CANARY(call_body)                                                           \
  namespace {                                                                                  \
  void canary_call(std::uint32_t, float* out) noexcept { call_body; }                          \
  const float canary_expected[1] = {0.0f};                                                     \
  __attribute__((section(".capstep_components"), used)) const capstep_fw::Component canary = { \
      "canary", 1, 1, canary_call, nullptr, canary_expected, &capstep_fw::exact};              \
  }
