#pragma once
/// The one derivation of random streams from a run's --seed. Every stage that
/// draws random numbers seeds its generator with StageSeed(run_seed, its
/// stream, an index), so the stages draw independent streams, a stage's
/// stream does not depend on which other stages ran, and outputs record the
/// run seed itself.
#include <cstdint>

namespace graspsim::base {

/// The random streams of graspsim, one per consumer. Values are part of the
/// reproducibility contract: do not renumber (append new streams).
enum class Stream : uint64_t {
  kRigView = 1,        ///< rig scan: sensor noise of view i (index 0..5 = A..F)
  kWorkView = 2,       ///< the work sensor's noise (index 0)
  kExtract = 3,        ///< view extraction: RANSAC plane draws
  kAlign = 4,          ///< alignment: RANSAC hypotheses (index 0), SAC-IA's rand() (index 1)
  kRobustness = 5,     ///< robustness: perturbations of grasp i (index i; sample k: SplitMix64(seed + k))
  kBenchPoses = 10,    ///< bench align: object poses and views of a shape (index: shape hash)
  kBenchSurface = 11,  ///< bench align: surface samples of a shape's model (index: shape hash)
  kBenchCase = 12,     ///< bench align: the run seed given to the alignment of case k (index k)
};

/// splitmix64's finaliser (Steele, Lea, Flood 2014): a bijection of 64 bits.
constexpr uint64_t SplitMix64(uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// Seed of `stream`'s generator number `index` in a run seeded `run_seed`:
/// splitmix64 chained over (run seed, stream, index).
constexpr uint64_t StageSeed(uint64_t run_seed, Stream stream, uint64_t index = 0) {
  return SplitMix64(SplitMix64(SplitMix64(run_seed) ^ static_cast<uint64_t>(stream)) + index);
}

}  // namespace graspsim::base
