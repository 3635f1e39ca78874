// sim sees its own headers and the base layer.
#include "base/error.h"
#include "sim/mesh.h"
int LayeringSimOk() { return graspsim::sim::TriangleMesh{}.triangles.empty() ? 0 : 1; }
