// must not compile: sim (physics and sensing) and planner (perception and planning) are side by side.
#include "planner/align.h"
