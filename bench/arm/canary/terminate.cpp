// Canary: calls std::terminate. capstep_fw_canary_terminate must FAIL to link.
#include <exception>

#include "canary.hpp"

CAPSTEP_FW_CANARY(if (out[0] > 1.0f) std::terminate(); out[0] = 0.0f)
