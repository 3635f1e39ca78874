// must not compile: planner and sim are side by side.
#include "sim/trial.h"
