// must not compile: the benchmarks sit beside the CLI, not on it (apps/cmd_bench.cc is their edge).
#include "apps/cli.h"
