// The default alignment's descriptor matching (internal::MatchFeatures: a
// blocked matrix product and a k-nearest selection) against the plain
// definition: every distance summed bin by bin in double, sorted.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "planner/align_internal.h"

namespace graspsim {
namespace {

// FPFH-like histograms: three 11-bin sub-histograms, each summing to 100,
// drawn around a few prototypes so that near neighbours exist
std::vector<Fpfh> Histograms(size_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::vector<Fpfh> protos(8);
  for (auto& p : protos)
    for (auto& b : p) b = u(rng);
  std::vector<Fpfh> out(n);
  for (auto& h : out) {
    const Fpfh& p = protos[rng() % protos.size()];
    for (int s = 0; s < 3; ++s) {
      float sum = 0.f;
      for (int b = 0; b < 11; ++b) sum += (h[11 * s + b] = p[11 * s + b] + 0.3f * u(rng));
      for (int b = 0; b < 11; ++b) h[11 * s + b] *= 100.f / sum;
    }
  }
  return out;
}

FeatureCloud Cloud(std::vector<Fpfh> f) {
  FeatureCloud c;
  c.fpfh = std::move(f);
  c.cloud.points.assign(c.fpfh.size(), Eigen::Vector3f::Zero());
  return c;
}

double Dist2(const Fpfh& a, const Fpfh& b) {
  double d = 0;
  for (int i = 0; i < 33; ++i) d += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
  return d;
}

TEST(FeatureMatch, TheKNearestAreThoseOfThePlainDefinition) {
  // 101 view points: three whole blocks of 32 and a partial one
  const FeatureCloud model = Cloud(Histograms(700, 1)), view = Cloud(Histograms(101, 2));
  const int k = 10;
  const double ratio = 0.9;
  const internal::Matches m = internal::MatchFeatures(model, view, k, ratio, 1);
  ASSERT_EQ(m.candidates.size(), view.fpfh.size());
  EXPECT_EQ(m.count, view.fpfh.size() * k);

  // reference: all distances in double; the nearest view point of each model point
  std::vector<int> back(model.fpfh.size(), -1);
  std::vector<double> back_d(model.fpfh.size(), 1e300);
  for (size_t j = 0; j < model.fpfh.size(); ++j)
    for (size_t i = 0; i < view.fpfh.size(); ++i) {
      const double d = Dist2(model.fpfh[j], view.fpfh[i]);
      if (d < back_d[j]) back_d[j] = d, back[j] = static_cast<int>(i);
    }
  size_t exact_sets = 0, checked_flags = 0;
  std::vector<int> distinctive;
  for (size_t i = 0; i < view.fpfh.size(); ++i) {
    std::vector<std::pair<double, int>> all;
    for (size_t j = 0; j < model.fpfh.size(); ++j)
      all.emplace_back(Dist2(view.fpfh[i], model.fpfh[j]), static_cast<int>(j));
    std::sort(all.begin(), all.end());
    const auto& got = m.candidates[i];
    ASSERT_EQ(got.size(), size_t(k));
    // float products may swap two candidates whose distances agree to ~1e-4:
    // each returned one is within the true k nearest up to that, in order
    const double tol = 1e-4 * all[k - 1].first + 1e-3;
    for (int q = 0; q < k; ++q) {
      const double d = Dist2(view.fpfh[i], model.fpfh[got[q]]);
      EXPECT_LE(d, all[k - 1].first + tol) << "view " << i << " rank " << q;
      EXPECT_NEAR(d, all[q].first, tol) << "view " << i << " rank " << q;
    }
    std::vector<int> a(got.begin(), got.end()), b;
    for (int q = 0; q < k; ++q) b.push_back(all[q].second);
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    exact_sets += a == b;
    // distinctive: mutual, or Lowe's ratio (skip cases within rounding of the threshold)
    const double r = std::sqrt(all[0].first / all[1].first);
    if (std::abs(r - ratio) < 1e-4 || std::abs(back_d[all[0].second] - all[0].first) < tol) continue;
    ++checked_flags;
    const bool want = r < ratio || back[all[0].second] == static_cast<int>(i);
    const bool have = std::binary_search(m.distinctive.begin(), m.distinctive.end(), static_cast<int>(i));
    EXPECT_EQ(have, want) << "view " << i;
  }
  EXPECT_GE(exact_sets, view.fpfh.size() - 2);  // the same sets but for near-ties
  EXPECT_GE(checked_flags, view.fpfh.size() / 2);
  EXPECT_TRUE(std::is_sorted(m.distinctive.begin(), m.distinctive.end()));
  EXPECT_GT(m.distinctive.size(), 0u);
}

TEST(FeatureMatch, TheSameForAnyThreadCount) {
  const FeatureCloud model = Cloud(Histograms(500, 3)), view = Cloud(Histograms(77, 4));
  const internal::Matches a = internal::MatchFeatures(model, view, 30, 0.9, 1);
  const internal::Matches b = internal::MatchFeatures(model, view, 30, 0.9, 3);
  EXPECT_EQ(a.candidates, b.candidates);
  EXPECT_EQ(a.distinctive, b.distinctive);
  EXPECT_EQ(a.count, b.count);
}

TEST(FeatureMatch, FewerModelPointsThanCandidatesGivesThemAll) {
  const FeatureCloud model = Cloud(Histograms(5, 5)), view = Cloud(Histograms(3, 6));
  const internal::Matches m = internal::MatchFeatures(model, view, 30, 0.9, 1);
  for (const auto& c : m.candidates) {
    std::vector<int> s(c.begin(), c.end());
    std::sort(s.begin(), s.end());
    EXPECT_EQ(s, (std::vector<int>{0, 1, 2, 3, 4}));
  }
}

}  // namespace
}  // namespace graspsim
