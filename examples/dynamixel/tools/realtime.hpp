// Best-effort real-time scheduling for the tools (--rt): SCHED_FIFO at a modest priority, so the
// driver and the simulator are not delayed by ordinary load (a robot's bus loop runs this way).
// Both only sleep in ppoll/nanosleep between transactions, so they cannot starve a core.
#pragma once

#include <sched.h>

#include <cstdio>

namespace capstep {
namespace dxl {

/// Switches the calling process to SCHED_FIFO `priority`; false (with a warning) if refused.
inline bool try_realtime(const char* who, int priority = 20) noexcept {
  sched_param param{};
  param.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &param) == 0) return true;
  std::fprintf(stderr, "%s: --rt: SCHED_FIFO refused (needs root or CAP_SYS_NICE); running normally\n", who);
  return false;
}

}  // namespace dxl
}  // namespace capstep
