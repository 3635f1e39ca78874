// base/seed.h: one derivation of every random stream from the run seed.
#include "base/seed.h"

#include <gtest/gtest.h>

#include <set>

namespace graspsim {
namespace {

TEST(Seed, SplitMix64IsTheReferenceGenerator) {
  // the first output of splitmix64 seeded with 0 (Vigna's reference code)
  EXPECT_EQ(base::SplitMix64(0), 0xE220A8397B1DCDAFull);
  static_assert(base::StageSeed(1, base::Stream::kAlign) == base::StageSeed(1, base::Stream::kAlign),
                "constexpr and pure");
}

TEST(Seed, StreamsIndicesAndSeedsGiveDistinctSeeds) {
  std::set<uint64_t> seen;
  size_t n = 0;
  for (uint64_t run : {0ull, 1ull, 2ull, 3ull, 1000ull})
    for (base::Stream s :
         {base::Stream::kRigView, base::Stream::kWorkView, base::Stream::kExtract, base::Stream::kAlign,
          base::Stream::kBenchPoses, base::Stream::kBenchSurface, base::Stream::kBenchCase})
      for (uint64_t i = 0; i < 6; ++i, ++n) seen.insert(base::StageSeed(run, s, i));
  EXPECT_EQ(seen.size(), n);
  // not the run seed itself, nor its neighbours' streams shifted by one
  EXPECT_NE(base::StageSeed(1, base::Stream::kRigView, 1), base::StageSeed(2, base::Stream::kRigView, 0));
  EXPECT_NE(base::StageSeed(5, base::Stream::kAlign), 5u);
}

}  // namespace
}  // namespace graspsim
