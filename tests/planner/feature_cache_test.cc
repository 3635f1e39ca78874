// The model-feature cache (planner/feature_cache.h): what comes from memory
// or disk is exactly what ComputeFeatures gives, a damaged entry is a warning
// and is recomputed, and an alignment is the same with or without the cache.
#include <gtest/gtest.h>

#include <functional>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include <Eigen/Geometry>

#include "base/diagnostics.h"
#include "base/error.h"
#include "base/content_cache.h"
#include "base/io.h"
#include "planner/align.h"
#include "planner/feature_cache.h"
#include "tests/planner/align_test.h"

namespace graspsim {
namespace {

using testing::AsymmetricPart;
using testing::MakeCase;
using testing::TestPose;

namespace fs = std::filesystem;

// a fresh folder under the test's temporary directory
std::string FreshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("graspsim_feature_cache_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d.string();
}

FeatureParams Params(double voxel) {
  FeatureParams fp;
  fp.voxel_m = voxel;
  return fp;
}

void ExpectSameFeatures(const FeatureCloud& a, const FeatureCloud& b) {
  ASSERT_EQ(a.cloud.size(), b.cloud.size());
  ASSERT_GT(a.cloud.size(), 100u);
  EXPECT_EQ(a.normal_radius_m, b.normal_radius_m);
  EXPECT_EQ(a.feature_radius_m, b.feature_radius_m);
  EXPECT_EQ(a.input_points, b.input_points);
  size_t differ = 0;
  for (size_t i = 0; i < a.cloud.size(); ++i)
    differ +=
        (a.cloud.points[i] != b.cloud.points[i] || a.cloud.normals[i] != b.cloud.normals[i] || a.fpfh[i] != b.fpfh[i])
            ? 1
            : 0;
  EXPECT_EQ(differ, 0u) << "points whose position, normal or FPFH differ";
}

TEST(FeatureCache, DiskAndMemoryGiveWhatComputingGives) {
  const base::PointCloud model = MakeCase(AsymmetricPart(), TestPose(), 3).model_M;
  const FeatureCloud direct = ComputeFeatures(model, FeatureRole::kModel, Params(0.005));
  const std::string dir = FreshDir("disk");
  ClearFeatureMemoryCache();

  // first: computed and stored
  const FeatureCacheCounts before = FeatureCacheCounters();
  const CachedFeatures first = ModelFeatures(model, Params(0.005), {dir, true});
  EXPECT_EQ(first.source, FeatureSource::kComputed);
  ExpectSameFeatures(*first.features, direct);
  const std::string entry = FeatureEntryPath(dir, MakeFeatureKey(model, Params(0.005)));
  EXPECT_TRUE(fs::is_regular_file(entry));

  // again in this process: the same object from memory
  const CachedFeatures second = ModelFeatures(model, Params(0.005), {dir, true});
  EXPECT_EQ(second.source, FeatureSource::kMemory);
  EXPECT_EQ(second.features.get(), first.features.get());

  // another process (no memory): from disk, bit for bit
  ClearFeatureMemoryCache();
  const CachedFeatures third = ModelFeatures(model, Params(0.005), {dir, true});
  EXPECT_EQ(third.source, FeatureSource::kDisk);
  ExpectSameFeatures(*third.features, direct);

  const FeatureCacheCounts after = FeatureCacheCounters();
  EXPECT_EQ(after.computed - before.computed, 1);
  EXPECT_EQ(after.memory - before.memory, 1);
  EXPECT_EQ(after.disk - before.disk, 1);
  fs::remove_all(dir);
}

// the key's hash: a pure function of the byte stream, whatever the pieces it
// arrives in; any changed, added or trailing byte changes it
TEST(FeatureCache, WordHasherSeesTheStreamNotItsPieces) {
  std::string bytes;
  for (int i = 0; i < 203; ++i) bytes.push_back(static_cast<char>((i * 37 + 11) & 0xff));
  auto whole = [](const std::string& b) {
    base::WordHasher h;
    h.Add(b.data(), b.size());
    return h.Finish();
  };
  const base::ContentKey k = whole(bytes);
  for (size_t piece : {1, 3, 5, 8, 13}) {
    base::WordHasher h;
    for (size_t at = 0; at < bytes.size(); at += piece) h.Add(bytes.data() + at, std::min(piece, bytes.size() - at));
    EXPECT_EQ(h.Finish(), k) << "pieces of " << piece;
  }
  for (size_t at : {0, 7, 8, 100, 202}) {
    std::string b = bytes;
    b[at] ^= 1;  // one bit
    EXPECT_NE(whole(b), k) << "byte " << at;
  }
  EXPECT_NE(whole(bytes + std::string(1, '\0')), k);  // a trailing zero byte
  EXPECT_NE(whole(bytes.substr(0, 200)), whole(bytes.substr(0, 200) + std::string(3, '\0')));
  EXPECT_NE(whole(""), whole(std::string(8, '\0')));
  EXPECT_NE(k.hi, k.lo);
}

TEST(FeatureCache, KeyFollowsTheModelAndTheResolution) {
  base::PointCloud model = MakeCase(AsymmetricPart(), TestPose(), 3).model_M;
  const base::ContentKey k = MakeFeatureKey(model, Params(0.005));
  EXPECT_EQ(k, MakeFeatureKey(model, Params(0.005)));
  EXPECT_NE(k, MakeFeatureKey(model, Params(0.006)));
  FeatureParams radius = Params(0.005);
  radius.feature_radius_factor = 6.0;
  EXPECT_NE(k, MakeFeatureKey(model, radius));
  FeatureParams threads = Params(0.005);
  threads.threads = 3;  // the result does not depend on it
  EXPECT_EQ(k, MakeFeatureKey(model, threads));
  model.points[17].x() += 1e-6f;  // one point moved by a micrometre
  EXPECT_NE(k, MakeFeatureKey(model, Params(0.005)));
}

TEST(FeatureCache, DamagedEntriesAreWarnedAboutAndRecomputed) {
  const base::PointCloud model = MakeCase(AsymmetricPart(), TestPose(), 4).model_M;
  const FeatureCloud direct = ComputeFeatures(model, FeatureRole::kModel, Params(0.006));
  const std::string dir = FreshDir("damaged");
  ClearFeatureMemoryCache();
  ModelFeatures(model, Params(0.006), {dir, false});
  const std::string entry = FeatureEntryPath(dir, MakeFeatureKey(model, Params(0.006)));
  const std::string good = base::ReadFileToString(entry);

  struct Damage {
    std::string name, bytes, why;
  };
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x5a;
  std::vector<Damage> damages = {
      {"truncated", good.substr(0, good.size() - 100), "truncated"},
      {"flipped byte", flipped, "checksum mismatch"},
      {"other entry", EncodeFeatureEntry(base::ContentKey{1, 2}, direct), "key mismatch"},
      {"old format", EncodeFeatureEntry(MakeFeatureKey(model, Params(0.006)), direct, 0), "format 0, expected 1"},
      {"empty", "", "empty"}};
  // entries whose checksum is right but whose payload is not this model's features (the checksum is
  // easy to recompute): each is found by checking the features against the model (issue 36)
  const base::ContentKey key = MakeFeatureKey(model, Params(0.006));
  auto forged = [&](const std::function<void(FeatureCloud&)>& edit) {
    FeatureCloud f = direct;
    edit(f);
    return EncodeFeatureEntry(key, f);
  };
  base::PointCloud other;  // another model: every second point of this one
  for (size_t i = 0; i < model.size(); i += 2) {
    other.points.push_back(model.points[i]);
    if (model.has_normals()) other.normals.push_back(model.normals[i]);
  }
  const FeatureCloud other_features = ComputeFeatures(other, FeatureRole::kModel, Params(0.006));
  damages.push_back(
      {"another model's features", EncodeFeatureEntry(key, other_features), "does not fit the model: made from"});
  damages.push_back(
      {"NaN point", forged([](FeatureCloud& f) { f.cloud.points[3].x() = NAN; }), "point 3 is not finite"});
  damages.push_back({"1e30 point", forged([](FeatureCloud& f) { f.cloud.points[0].z() = 1e30f; }),
                     "point 0 lies outside the model's bounds"});
  damages.push_back(
      {"long normal", forged([](FeatureCloud& f) { f.cloud.normals[2] *= 2.f; }), "normal 2 is not a unit vector"});
  damages.push_back({"NaN histogram", forged([](FeatureCloud& f) { f.fpfh[1][7] = NAN; }),
                     "histogram 1 holds a value outside 0..100"});
  damages.push_back(
      {"huge radius", forged([](FeatureCloud& f) { f.feature_radius_m = 1e30; }), "radii outside the model's size"});
  for (const Damage& d : damages) {
    base::WriteFileAtomic(entry, d.bytes);
    std::vector<std::string> warnings;
    base::Diagnostics diag([&](base::Diagnostics::Kind kind, const std::string& text) {
      if (kind == base::Diagnostics::Kind::kWarning) warnings.push_back(text);
    });
    const CachedFeatures f = ModelFeatures(model, Params(0.006), {dir, false}, &diag);
    EXPECT_EQ(f.source, FeatureSource::kComputed) << d.name;
    ExpectSameFeatures(*f.features, direct);
    ASSERT_EQ(warnings.size(), 1u) << d.name;
    EXPECT_NE(warnings[0].find(entry), std::string::npos) << warnings[0];
    EXPECT_NE(warnings[0].find(d.why), std::string::npos) << d.name << ": " << warnings[0];
    // the entry was rewritten whole: the next call reads it
    EXPECT_EQ(ModelFeatures(model, Params(0.006), {dir, false}).source, FeatureSource::kDisk) << d.name;
  }
  fs::remove_all(dir);
}

// a station that knows its sensors' range precomputes the coarser rungs too:
// a sparser view (from farther away) then finds its rung in memory
TEST(FeatureCache, PrecomputedRungsServeSparserViews) {
  const sim::TriangleMesh part = AsymmetricPart();
  Eigen::Isometry3d far = TestPose();
  far.translation().z() = 2.2;  // about 2.4x the test pose's range: a view about 6x sparser
  const auto c = MakeCase(part, far, 9, 0.002);
  AlignParams p;
  p.threads = 2;
  ClearFeatureMemoryCache();
  EXPECT_THROW(PrecomputeModelFeatures(c.model_M, p, 0), base::InputError);
  ASSERT_EQ(PrecomputeModelFeatures(c.model_M, p, 1).source, FeatureSource::kComputed);
  const AlignResult one = AlignModelToView(c.model_M, c.view_S, p);
  ASSERT_EQ(one.model_features, "computed") << "the view is not sparser than the model's voxel: " << one.voxel_m;
  // the view's rung of the ladder above the model's voxel (box diagonal / 30)
  Eigen::AlignedBox3f box;
  for (const auto& q : c.model_M.points) box.extend(q);
  const double steps = 4.0 * std::log2(one.voxel_m / (box.diagonal().norm() / 30.0));
  const int rung = static_cast<int>(std::lround(steps));
  ASSERT_NEAR(steps, rung, 1e-6) << "the view's voxel is not on the ladder";
  ASSERT_GE(rung, 1);
  ASSERT_LE(rung, 7);
  ClearFeatureMemoryCache();
  const FeatureCacheCounts before = FeatureCacheCounters();
  PrecomputeModelFeatures(c.model_M, p, rung + 1);
  EXPECT_EQ(FeatureCacheCounters().computed - before.computed, rung + 1);
  const AlignResult warm = AlignModelToView(c.model_M, c.view_S, p);
  EXPECT_EQ(warm.model_features, "memory");
  EXPECT_TRUE(warm.X_SM.matrix() == one.X_SM.matrix()) << "the pose changed with the cache";
  ClearFeatureMemoryCache();
}

TEST(FeatureCache, AnAlignmentIsTheSameWithOrWithoutIt) {
  const auto c = MakeCase(AsymmetricPart(), TestPose(), 7, 0.002);
  AlignParams none;
  none.model_cache.memory = false;
  ClearFeatureMemoryCache();
  const AlignResult direct = AlignModelToView(c.model_M, c.view_S, none);
  ASSERT_TRUE(direct.converged) << direct.message;
  EXPECT_EQ(direct.model_features, "computed");

  AlignParams cached;
  cached.threads = 2;
  const CachedFeatures pre = PrecomputeModelFeatures(c.model_M, cached);
  EXPECT_EQ(pre.source, FeatureSource::kComputed);
  const AlignResult warm = AlignModelToView(c.model_M, c.view_S, cached);
  EXPECT_EQ(warm.model_features, "memory");
  EXPECT_LT(warm.seconds_model_features, pre.seconds);
  EXPECT_TRUE(warm.X_SM.matrix() == direct.X_SM.matrix()) << "the pose changed with the cache";
  EXPECT_EQ(warm.score, direct.score);
  EXPECT_EQ(warm.confidence, direct.confidence);
  ClearFeatureMemoryCache();
}

}  // namespace
}  // namespace graspsim
