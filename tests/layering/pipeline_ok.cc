// the pipeline sees planner, sim and base.
#include "base/error.h"
#include "pipeline/run.h"
#include "planner/align.h"
#include "sim/mesh.h"
int LayeringPipelineOk() { return 0; }
