#include "base/format.h"

#include <cstdio>

namespace graspsim::base {

std::string FormatG(double v, int significant) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", significant, v);
  return buf;
}

std::string FormatFixed(double v, int digits) {
  char buf[400];  // "%.*f" of 1e308 with a few digits fits
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace graspsim::base
