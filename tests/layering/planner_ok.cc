// planner sees its own public headers and the base layer.
#include "base/error.h"
#include "planner/align.h"
int LayeringPlannerOk() { return graspsim::AlignParams{}.seed == 0 ? 1 : 0; }
