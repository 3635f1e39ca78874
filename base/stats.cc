#include "base/stats.h"

#include <algorithm>
#include <cmath>

namespace graspsim::base {

std::pair<double, double> WilsonInterval(int k, int n) {
  if (n <= 0) return {0.0, 1.0};
  const double z = 1.959963984540054, p = static_cast<double>(k) / n, z2 = z * z;
  const double denom = 1 + z2 / n;
  const double centre = (p + z2 / (2.0 * n)) / denom;
  const double half = z / denom * std::sqrt(p * (1 - p) / n + z2 / (4.0 * n * n));
  // all or none: the bound on that side is 1 (0) exactly, which the sum only reaches within rounding
  return {k <= 0 ? 0.0 : std::max(0.0, centre - half), k >= n ? 1.0 : std::min(1.0, centre + half)};
}

}  // namespace graspsim::base
