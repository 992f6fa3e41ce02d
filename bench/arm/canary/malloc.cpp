// Canary: calls malloc/free. capstep_fw_canary_malloc must FAIL to link.
#include <cstdlib>

#include "canary.hpp"

CAPSTEP_FW_CANARY(void* p = std::malloc(16); out[0] = p ? 1.0f : 0.0f; std::free(p))
