// must not compile: base is below planner.
#include "planner/cloud.h"
