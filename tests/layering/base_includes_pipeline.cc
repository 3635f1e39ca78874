// must not compile: the pipeline is above base.
#include "pipeline/run.h"
