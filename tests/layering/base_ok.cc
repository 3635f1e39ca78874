// base alone: its own headers compile.
#include "base/cloud.h"
#include "base/error.h"
#include "base/grasp.h"
int LayeringBaseOk() { return graspsim::base::PointCloud{}.empty() ? 0 : 1; }
