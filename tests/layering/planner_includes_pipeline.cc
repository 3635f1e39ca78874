// must not compile: the pipeline is above planner.
#include "pipeline/plan.h"
