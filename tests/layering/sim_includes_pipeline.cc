// must not compile: the pipeline is above sim.
#include "pipeline/run.h"
