// must not compile: base is below sim.
#include "sim/mesh.h"
