// the benchmarks see the pipeline and everything below it.
#include "base/error.h"
#include "bench/bench.h"
#include "pipeline/run.h"
#include "planner/align.h"
#include "sim/mesh.h"
int LayeringBenchOk() { return graspsim::bench::BenchStages().empty() ? 1 : 0; }
