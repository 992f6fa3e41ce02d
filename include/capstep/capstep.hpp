// capstep: header-only capture-step gait mathematics for biped robots. Umbrella header.
#pragma once

#include "capstep/status.hpp"
#include "capstep/scalar.hpp"
#include "capstep/lipm.hpp"
#include "capstep/cart_table.hpp"
#include "capstep/curves.hpp"
