#pragma once
/// Counting statistics shared by the trials (a grasp's robustness, sim/robustness.h) and the batch
/// tables (held rates, pipeline/batch.h).
#include <utility>

namespace graspsim::base {

/// Wilson score interval (95 %, z = 1.959964) of `successes` of `n` trials: {low, high} within
/// [0, 1]; {0, 1} when n == 0 (nothing is known). Its lower bound orders grasps by how surely they
/// hold: with equal counts of trials it orders as the fraction does.
std::pair<double, double> WilsonInterval(int successes, int n);

}  // namespace graspsim::base
