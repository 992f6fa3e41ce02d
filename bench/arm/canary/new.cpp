// Canary: uses operator new (kept in a volatile so the allocation cannot be elided).
// capstep_fw_canary_new must FAIL to link.
#include "canary.hpp"

namespace {
float* volatile kept = nullptr;
}

CAPSTEP_FW_CANARY(kept = new float(1.0f); out[0] = *kept)
