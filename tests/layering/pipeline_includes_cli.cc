// must not compile: the command-line interface (apps/) is the top; the stages speak fields, not flags.
#include "apps/cli.h"
