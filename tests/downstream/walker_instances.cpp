// The one unit that compiles the walker (docs/library.md, "Compiling the walker once").
#include <capstep/gait/derive_params.hpp>
#include <capstep/gait/walker.hpp>

CAPSTEP_WALKER_INSTANCES(, double)
CAPSTEP_DERIVE_PARAMS_INSTANCES(, double)
