// Grasp-point-pair search (paper §4): reference, fast path, ranked planning.
#include "planner/grasp_search.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "base/error.h"
#include "planner/cloud.h"
#include "planner/normals.h"
#include "planner/orient_normals.h"
#include "sim/mesh.h"

namespace graspsim {
namespace {

using sim::TriangleMesh;

// surface samples of a mesh with Gaussian noise on points (m) and normals (rad-ish)
base::PointCloud Noisy(const TriangleMesh& mesh, size_t n, uint64_t seed, double point_sigma, double normal_sigma) {
  base::PointCloud c = sim::SampleSurface(mesh, n, seed);
  std::mt19937_64 rng(seed * 7919 + 13);
  std::normal_distribution<float> g(0.f, 1.f);
  for (size_t i = 0; i < c.size(); ++i) {
    c.points[i] += static_cast<float>(point_sigma) * Eigen::Vector3f(g(rng), g(rng), g(rng));
    c.normals[i] =
        (c.normals[i] + static_cast<float>(normal_sigma) * Eigen::Vector3f(g(rng), g(rng), g(rng))).normalized();
  }
  return c;
}

Eigen::Isometry3d RandomPose(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
  q.normalize();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.toRotationMatrix();
  X.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.3;
  return X;
}

void ExpectSameSearch(const PairSearchResult& ref, const PairSearchResult& fast, const std::string& what) {
  ASSERT_EQ(ref.partner.size(), fast.partner.size()) << what;
  size_t mismatches = 0;
  for (size_t i = 0; i < ref.partner.size(); ++i)
    if (ref.partner[i] != fast.partner[i] || ref.cos_angle[i] != fast.cos_angle[i]) ++mismatches;
  EXPECT_EQ(mismatches, 0u) << what;
  EXPECT_EQ(ref.best_p, fast.best_p) << what;
  EXPECT_EQ(ref.best_t, fast.best_t) << what;
  EXPECT_EQ(ref.best_cos, fast.best_cos) << what;
  EXPECT_EQ(ref.best_angle_rad, fast.best_angle_rad) << what;
}

// ---------------------------------------------------------------- search

TEST(PairSearch, BoxBestPairOnOppositeFaces) {
  const base::PointCloud c = Noisy(sim::MakeBox({0.06, 0.06, 0.06}), 3000, 1, 0.0, 0.0);
  const PairSearchResult r = FastPairSearch(c, 0.0, 1);
  ASSERT_TRUE(r.found());
  EXPECT_NEAR(r.best_angle_rad, M_PI, 1e-6);
  // the pair spans the box's side along the shared normal
  const Eigen::Vector3f d = c.points[r.best_t] - c.points[r.best_p];
  EXPECT_NEAR(std::abs(d.dot(c.normals[r.best_p])), 0.06, 1e-4);
  EXPECT_GT(r.resolution_m, 0.0);
  EXPECT_NEAR(r.radius_m, 1.5 * r.resolution_m, 1e-15);
}

TEST(PairSearch, SpherePairsAreDiametric) {
  const double R = 0.04;
  const base::PointCloud c = Noisy(sim::MakeIcosphere(R, 4), 3000, 2, 0.0002, 0.0);
  // sphere normals: exactly radial from the samples' facets; use radial normals
  base::PointCloud radial = c;
  for (size_t i = 0; i < c.size(); ++i) radial.normals[i] = c.points[i].normalized();
  const PairSearchResult r = FastPairSearch(radial, 0.0, 2);
  ASSERT_TRUE(r.found());
  EXPECT_GT(r.best_angle_rad, 3.12);
  // the best pair and every pair with opposing normals is diametric; a point
  // whose line misses every antipodal sample (sparse cloud) keeps a neighbour
  EXPECT_NEAR((radial.points[r.best_t] - radial.points[r.best_p]).norm(), 2 * R, 0.002);
  size_t diametric = 0, opposing = 0;
  for (size_t i = 0; i < radial.size(); ++i) {
    if (r.partner[i] < 0 || r.cos_angle[i] > 0.0) continue;
    ++opposing;
    const double width = (radial.points[r.partner[i]] - radial.points[i]).norm();
    if (std::abs(width - 2 * R) < 0.002) ++diametric;
  }
  EXPECT_GT(opposing, radial.size() * 8 / 10);
  EXPECT_EQ(diametric, opposing);
}

TEST(PairSearch, FastEqualsReferenceOnRandomClouds) {
  std::mt19937_64 rng(42);
  int clouds = 0;
  for (int k = 0; k < 60; ++k) {
    std::uniform_real_distribution<double> u(0.02, 0.12);
    TriangleMesh m;
    switch (k % 4) {
      case 0:
        m = sim::MakeBox({u(rng), u(rng), u(rng)});
        break;
      case 1:
        m = sim::MakeIcosphere(u(rng) * 0.5, 3);
        break;
      case 2:
        m = sim::MakeCylinder(u(rng) * 0.4, u(rng) * 1.5, 24);
        break;
      default: {
        m = sim::MakeBox({0.05, 0.02, 0.01});
        sim::AppendMesh(m, sim::TransformMesh(sim::MakeIcosphere(0.02, 2), RandomPose(rng)));
      }
    }
    m = sim::TransformMesh(m, RandomPose(rng));
    const size_t n = 300 + (rng() % 1500);
    base::PointCloud c = Noisy(m, n, 100 + k, 0.0005 * (k % 3), 0.05 * ((k / 4) % 3));
    if (k % 10 == 9) {
      // quantised normals: many exact ties, which the order must break alike
      for (auto& nn : c.normals) {
        int a = 0;
        for (int b = 1; b < 3; ++b)
          if (std::abs(nn[b]) > std::abs(nn[a])) a = b;
        nn = Eigen::Vector3f::Unit(a) * (nn[a] > 0 ? 1.f : -1.f);
      }
    }
    PairSearchOptions o;
    if (k % 3 == 1) {
      o.inward_only = true;
      o.min_width_m = 0.01;
      o.max_width_m = 0.08;
    } else if (k % 3 == 2) {
      o.radius_factor = 3.0;
      o.max_width_m = 0.05;
    }
    const PairSearchResult ref = PaperReferenceSearch(c, 0.0, o);
    const PairSearchResult fast = FastPairSearch(c, 0.0, 1 + k % 3, o);
    ExpectSameSearch(ref, fast, "cloud " + std::to_string(k));
    EXPECT_LE(fast.pairs_tested, ref.pairs_tested);
    ++clouds;
  }
  EXPECT_EQ(clouds, 60);
}

TEST(PairSearch, FastEqualsReferenceOnUniformRandomPoints) {
  // points filling a volume with random normals: the worst case for the grid
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> u(-0.05f, 0.05f);
  std::normal_distribution<float> g(0.f, 1.f);
  for (int k = 0; k < 5; ++k) {
    base::PointCloud c;
    for (int i = 0; i < 800; ++i) {
      c.points.emplace_back(u(rng), u(rng), u(rng) * (k + 1) * 0.2f);
      c.normals.push_back(Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized());
    }
    ExpectSameSearch(PaperReferenceSearch(c, 0.0), FastPairSearch(c, 0.0, 2), "uniform " + std::to_string(k));
  }
}

TEST(PairSearch, FastEqualsReferenceAroundLeafAndPacketSizes) {
  // a root that is a leaf, one point past a leaf, one past a query packet
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> u(-0.03f, 0.03f);
  std::normal_distribution<float> g(0.f, 1.f);
  for (int n : {2, 3, 31, 32, 33, 63, 64, 65, 129}) {
    base::PointCloud c;
    for (int i = 0; i < n; ++i) {
      c.points.emplace_back(u(rng), u(rng), u(rng));
      c.normals.push_back(Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized());
    }
    // a large reach, so that small clouds have candidates at all
    PairSearchOptions o;
    o.radius_factor = 6.0;
    ExpectSameSearch(PaperReferenceSearch(c, 0.0, o), FastPairSearch(c, 0.0, 2, o), "n " + std::to_string(n));
    EXPECT_TRUE(PaperReferenceSearch(c, 0.0, o).found() || n < 4) << n;
  }
}

TEST(PairSearch, SubsetMatchesFullReference) {
  const base::PointCloud c = Noisy(sim::MakeBox({0.05, 0.03, 0.02}), 1000, 3, 0.0003, 0.02);
  const PairSearchResult full = PaperReferenceSearch(c, 0.0);
  const PairSearchResult sub = PaperReferenceSearchSubset(c, 0.0, {5, 77, 400});
  for (int i : {5, 77, 400}) {
    EXPECT_EQ(sub.partner[i], full.partner[i]);
    EXPECT_EQ(sub.cos_angle[i], full.cos_angle[i]);
  }
  EXPECT_EQ(sub.partner[6], -1);
}

TEST(PairSearch, DeterministicAcrossThreadCounts) {
  const base::PointCloud c = Noisy(sim::MakeCylinder(0.02, 0.1, 32), 4000, 9, 0.0005, 0.05);
  const PairSearchResult one = FastPairSearch(c, 0.0, 1);
  for (int t : {2, 3, 8}) {
    const PairSearchResult many = FastPairSearch(c, 0.0, t);
    ExpectSameSearch(one, many, "threads " + std::to_string(t));
    EXPECT_EQ(one.pairs_tested, many.pairs_tested);
  }
}

TEST(PairSearch, RejectsMissingOrNonFiniteNormals) {
  base::PointCloud c = Noisy(sim::MakeBox({0.05, 0.05, 0.05}), 200, 4, 0, 0);
  base::PointCloud no_normals = c;
  no_normals.normals.clear();
  EXPECT_THROW(FastPairSearch(no_normals, 0.0, 1), base::InputError);
  EXPECT_THROW(PaperReferenceSearch(no_normals, 0.0), base::InputError);
  base::PointCloud bad = c;
  bad.normals[3] = Eigen::Vector3f(NAN, 0, 0);
  EXPECT_THROW(FastPairSearch(bad, 0.0, 1), base::InputError);
  bad = c;
  bad.points[5].x() = INFINITY;
  EXPECT_THROW(PaperReferenceSearch(bad, 0.0), base::InputError);
  EXPECT_THROW(FastPairSearch(base::PointCloud{}, 0.0, 1), base::InputError);
}

// ------------------------------------------------------------ orientation

// A U channel from three touching, non-overlapping boxes; only the outer
// surface is kept (samples on a face shared with another box are dropped).
base::PointCloud UChannel(size_t per_box, uint64_t seed) {
  const double W = 0.10, T = 0.015, H = 0.08, D = 0.05;
  struct B {
    Eigen::Vector3d lo, hi;
  };
  const std::vector<B> boxes = {{{0, 0, 0}, {W, T, D}}, {{0, T, 0}, {T, H, D}}, {{W - T, T, 0}, {W, H, D}}};
  base::PointCloud out;
  for (size_t b = 0; b < boxes.size(); ++b) {
    const Eigen::Vector3d size = boxes[b].hi - boxes[b].lo;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = 0.5 * (boxes[b].lo + boxes[b].hi);
    const base::PointCloud s = sim::SampleSurface(sim::TransformMesh(sim::MakeBox(size), X), per_box, seed + b);
    for (size_t i = 0; i < s.size(); ++i) {
      const Eigen::Vector3d q = s.points[i].cast<double>();
      bool inner = false;
      for (size_t o = 0; o < boxes.size(); ++o) {
        if (o == b) continue;
        const double e = 1e-7;
        if ((q.array() >= boxes[o].lo.array() - e).all() && (q.array() <= boxes[o].hi.array() + e).all()) inner = true;
      }
      if (inner) continue;
      out.points.push_back(s.points[i]);
      out.normals.push_back(s.normals[i]);
    }
  }
  return out;
}

TEST(OrientNormals, MstOrientsAConcaveUChannelOutward) {
  const base::PointCloud truth = UChannel(2500, 5);
  base::PointCloud c = truth;
  c.normals.clear();
  NormalParams np;
  np.orientation = NormalOrientation::kAwayFromCentroid;
  EstimateNormals(c, np);
  // away-from-centroid is wrong inside the channel: the baseline must fail there
  const double centroid_rule = FractionAgreeing(c, truth.normals);
  OrientNormalsOutward(c);
  const double mst = FractionAgreeing(c, truth.normals);
  EXPECT_LT(centroid_rule, 0.95);
  EXPECT_GT(mst, 0.97) << "centroid rule " << centroid_rule;
}

TEST(OrientNormals, ViewpointsOrientEachPointTowardsItsSensor) {
  const base::PointCloud truth = UChannel(1500, 6);
  base::PointCloud c = truth;
  c.normals.clear();
  // each point seen from a sensor 0.5 m out along its true normal
  for (size_t i = 0; i < c.size(); ++i) c.viewpoints.push_back(c.points[i] + 0.5f * truth.normals[i]);
  EstimateNormals(c, NormalParams{});
  EXPECT_GT(FractionAgreeing(c, truth.normals), 0.99);
}

// ---------------------------------------------------------------- planning

void ExpectWellFormed(const base::Grasp& g) {
  EXPECT_NEAR(g.width_m, (g.t - g.p).norm(), 1e-12);
  const Eigen::Vector3d x = (g.t - g.p).normalized();
  EXPECT_NEAR(g.approach.norm(), 1.0, 1e-9);
  EXPECT_NEAR(g.approach.dot(x), 0.0, 1e-9);
  const Eigen::Matrix3d R = g.X_CG.linear();
  EXPECT_TRUE((R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-9));
  EXPECT_NEAR(R.determinant(), 1.0, 1e-9);
  EXPECT_TRUE(R.col(0).isApprox(x, 1e-9));
  EXPECT_TRUE(R.col(2).isApprox(g.approach, 1e-9));
  EXPECT_TRUE(g.X_CG.translation().isApprox(0.5 * (g.p + g.t), 1e-12));
  // thumb on p, fingers on t: both outward normals face away from the pair
  EXPECT_LT(g.normal_p.dot(x), 0.0);
  EXPECT_GT(g.normal_t.dot(x), 0.0);
}

TEST(PlanGrasps, BoxGraspsSpanOppositeFacesWithTheBoxSides) {
  const base::PointCloud c = Noisy(sim::MakeBox({0.08, 0.06, 0.02}), 4000, 11, 0.0002, 0.01);
  PlanParams pp;
  pp.top = 10;
  PlanStats st;
  const base::GraspSet s = PlanGrasps(c, pp, &st);
  ASSERT_TRUE(s.graspable);
  ASSERT_EQ(s.grasps.size(), 10u);
  EXPECT_EQ(st.normals_orientation, "given");
  for (size_t k = 0; k < s.grasps.size(); ++k) {
    const base::Grasp& g = s.grasps[k];
    ExpectWellFormed(g);
    EXPECT_GT(g.angle_rad, M_PI - 0.1);
    // opposite faces: the axis is a box axis and the width its side
    const Eigen::Vector3d x = (g.t - g.p).normalized();
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (std::abs(x[a]) > std::abs(x[axis])) axis = a;
    EXPECT_GT(std::abs(x[axis]), 0.99);
    const double side[3] = {0.08, 0.06, 0.02};
    EXPECT_NEAR(g.width_m, side[axis], 0.002);
    // across the 6 cm side the palm comes from the thin (z) side
    if (axis == 1) {
      EXPECT_GT(std::abs(g.approach.z()), 0.95) << g.approach.transpose();
    }
    if (k > 0) {
      EXPECT_LE(g.score, s.grasps[k - 1].score);
    }
    // distinct: no two grasps within both NMS thresholds
    for (size_t m = 0; m < k; ++m) {
      const base::Grasp& h = s.grasps[m];
      const double d = (0.5 * (g.p + g.t) - 0.5 * (h.p + h.t)).norm();
      const double cosang = std::abs(x.dot((h.t - h.p).normalized()));
      EXPECT_TRUE(d >= pp.nms_distance_m || cosang < std::cos(pp.nms_angle_rad)) << k << " vs " << m;
    }
  }
}

TEST(PlanGrasps, SpherePairsAreDiametric) {
  const double R = 0.035;
  base::PointCloud c = Noisy(sim::MakeIcosphere(R, 4), 4000, 12, 0.0, 0.0);
  for (size_t i = 0; i < c.size(); ++i) c.normals[i] = c.points[i].normalized();
  const base::GraspSet s = PlanGrasps(c, PlanParams{});
  ASSERT_TRUE(s.graspable);
  for (const auto& g : s.grasps) {
    ExpectWellFormed(g);
    EXPECT_NEAR(g.width_m, 2 * R, 0.002);
    // the axis passes through the centre
    const Eigen::Vector3d x = (g.t - g.p).normalized();
    EXPECT_LT((g.p - g.p.dot(x) * x).norm(), 0.002);
  }
}

TEST(PlanGrasps, LongCylinderIsGraspedAcrossNotAlong) {
  const double radius = 0.02, length = 0.2;  // longer than the 0.10 m opening
  const base::PointCloud c = Noisy(sim::MakeCylinder(radius, length, 48), 5000, 13, 0.0002, 0.01);
  const base::GraspSet s = PlanGrasps(c, PlanParams{});
  ASSERT_TRUE(s.graspable);
  ASSERT_GE(s.grasps.size(), 5u);
  for (const auto& g : s.grasps) {
    ExpectWellFormed(g);
    const Eigen::Vector3d x = (g.t - g.p).normalized();
    EXPECT_LT(std::abs(x.z()), 0.1) << "axis along the cylinder";
    EXPECT_NEAR(g.width_m, 2 * radius, 0.003);
    // the palm comes radially, not along the axis (the bulk)
    EXPECT_LT(std::abs(g.approach.z()), 0.2);
  }
}

TEST(PlanGrasps, ObjectWiderThanTheHandIsNotGraspable) {
  const base::PointCloud c = sim::SampleSurface(sim::MakeIcosphere(0.15, 3), 4000, 14);  // 30 cm sphere
  PlanStats st;
  const base::GraspSet s = PlanGrasps(c, PlanParams{}, &st);
  EXPECT_FALSE(s.graspable);
  EXPECT_TRUE(s.grasps.empty());
  EXPECT_NE(st.verdict.find("opening"), std::string::npos) << st.verdict;
  // with a wide enough hand it is
  PlanParams wide;
  wide.max_width_m = 0.35;
  EXPECT_TRUE(PlanGrasps(c, wide).graspable);
}

// a regular tetrahedron of edge ~`size`, centred at the origin, outward triangles
TriangleMesh Tetrahedron(double size) {
  TriangleMesh m;
  const double a = size / (2.0 * std::sqrt(2.0));
  m.vertices = {{a, a, a}, {a, -a, -a}, {-a, a, -a}, {-a, -a, a}};
  m.triangles = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
  // make every triangle face away from the centre
  for (auto& t : m.triangles) {
    const Eigen::Vector3d n = (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
    if (n.dot(m.vertices[t[0]]) < 0) std::swap(t[1], t[2]);
  }
  return m;
}

TEST(PlanGrasps, SharpEdgedObjectGetsNoGraspNarrowerThanTheMinimumWidth) {
  // estimated (blurred) normals on a tetrahedron and a thin wedge
  std::vector<TriangleMesh> shapes = {Tetrahedron(0.06)};
  TriangleMesh wedge;
  wedge.vertices = {{0, 0, 0}, {0.05, 0, 0}, {0, 0.004, 0}, {0, 0, 0.04}, {0.05, 0, 0.04}, {0, 0.004, 0.04}};
  wedge.triangles = {{0, 2, 1}, {3, 4, 5}, {0, 1, 4}, {0, 4, 3}, {1, 2, 5}, {1, 5, 4}, {0, 3, 5}, {0, 5, 2}};
  shapes.push_back(wedge);
  for (const auto& m : shapes) {
    base::PointCloud c = sim::SampleSurface(m, 4000, 15);
    c.normals.clear();
    PlanStats st;
    const base::GraspSet s = PlanGrasps(c, PlanParams{}, &st);
    EXPECT_EQ(st.normals_orientation, "mst");
    for (const auto& g : s.grasps) EXPECT_GE(g.width_m, 0.01);
  }
  // a tetrahedron has no two faces with opposite normals: the paper's 3.12 rad
  // criterion finds no pair on its estimated-normal cloud
  base::PointCloud tet = sim::SampleSurface(shapes[0], 4000, 15);
  tet.normals.clear();
  PlanParams paper;
  paper.mode = "paper";
  EXPECT_FALSE(PlanGrasps(tet, paper).graspable);
  // on a 2 mm plate, only the minimum width keeps grasps off its thickness
  const base::PointCloud plate = sim::SampleSurface(sim::MakeBox({0.04, 0.04, 0.002}), 4000, 16);
  PlanParams no_min;
  no_min.min_width_m = 0.0;
  size_t thin = 0;
  for (const auto& g : PlanGrasps(plate, no_min).grasps) thin += g.width_m < 0.01;
  EXPECT_GT(thin, 0u);
  for (const auto& g : PlanGrasps(plate, PlanParams{}).grasps) EXPECT_GE(g.width_m, 0.01);
}

TEST(PlanGrasps, PaperModeReturnsTheSearchBestPair) {
  const base::PointCloud c = Noisy(sim::MakeBox({0.05, 0.04, 0.03}), 2000, 16, 0.0003, 0.02);
  PlanParams pp;
  pp.mode = "paper";
  const base::GraspSet s = PlanGrasps(c, pp);
  // the literal search, with partners beyond the normal neighbourhood (3 x resolution)
  const double res = MeanNearestNeighbourSpacing(c);
  PairSearchOptions so;
  so.min_width_m = 3.0 * res;
  const PairSearchResult r = PaperReferenceSearch(c, res, so);
  ASSERT_EQ(s.graspable, r.best_angle_rad > 3.12);
  ASSERT_EQ(s.grasps.size(), s.graspable ? 1u : 0u);
  if (s.graspable) {
    EXPECT_EQ(s.grasps[0].index_p, r.best_p);
    EXPECT_EQ(s.grasps[0].index_t, r.best_t);
    EXPECT_EQ(s.grasps[0].angle_rad, r.best_angle_rad);
  }
}

TEST(PlanGrasps, PaperModeOnABoxIsFaceToFace) {
  const std::array<double, 3> side = {0.06, 0.04, 0.03};
  const base::PointCloud c = Noisy(sim::MakeBox({side[0], side[1], side[2]}), 3000, 21, 0.0003, 0.0);
  PlanParams pp;
  pp.mode = "paper";
  for (double curvature : {0.0, 0.04}) {
    pp.paper_max_curvature = curvature;
    PlanStats st;
    const base::GraspSet s = PlanGrasps(c, pp, &st);
    ASSERT_TRUE(s.graspable) << st.verdict;
    ASSERT_EQ(s.grasps.size(), 1u);
    const base::Grasp& g = s.grasps[0];
    EXPECT_GT(g.angle_rad, 3.12);
    // the pair spans the box along one axis, from face to opposite face
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (std::abs(g.normal_p[a]) > std::abs(g.normal_p[axis])) axis = a;
    EXPECT_GT(std::abs(g.normal_p[axis]), 0.99);
    EXPECT_NEAR(std::abs(g.p[axis]), 0.5 * side[axis], 1.5e-3);
    EXPECT_NEAR(std::abs(g.t[axis]), 0.5 * side[axis], 1.5e-3);
    EXPECT_NEAR(g.width_m, side[axis], 3e-3);
    EXPECT_EQ(st.edge_points > 0, curvature > 0.0);
  }
}

TEST(PlanGrasps, PaperModeIgnoresPairsInsideANormalNeighbourhood) {
  // a box whose normal is flipped at one point: it and its neighbours are
  // exactly opposite, a 'pair' on one face the literal criterion would take
  base::PointCloud c = Noisy(sim::MakeBox({0.05, 0.04, 0.03}), 2000, 22, 0.0, 0.0);
  c.normals[0] = -c.normals[0];  // index 0: the literal search's ties go to it
  const double res = MeanNearestNeighbourSpacing(c);
  PlanParams pp;
  pp.mode = "paper";
  const base::GraspSet s = PlanGrasps(c, pp);
  ASSERT_TRUE(s.graspable);
  EXPECT_GT(s.grasps[0].width_m, 3.0 * res);
  EXPECT_GT(s.grasps[0].width_m, 0.025);  // across the box, not across the flipped point
  // without the rule the flipped point wins with a pair inside its neighbourhood
  const PairSearchResult literal = PaperReferenceSearch(c, res);
  ASSERT_TRUE(literal.found());
  EXPECT_LT((c.points[literal.best_p] - c.points[literal.best_t]).norm(), 3.0 * res);
}

TEST(PlanGrasps, PaperModeOnACornerTetrahedronAsDocumented) {
  // the corner of a cube cut off: three right-angled faces at the origin and a slanted face
  // sampled with the shape's three-fold symmetry about (1, 1, 1), as a rig scan is
  const double a = 0.08;
  TriangleMesh floor, slant;
  floor.vertices = {{0, 0, 0}, {a, 0, 0}, {0, a, 0}};
  floor.triangles = {{0, 2, 1}};
  slant.vertices = {{a, 0, 0}, {0, a, 0}, {0, 0, a}};
  slant.triangles = {{0, 1, 2}};
  const base::PointCloud f = sim::SampleSurface(floor, 1500, 23);
  base::PointCloud c = sim::SampleSurface(slant, 1500, 24);
  const size_t slant_points = c.size();
  for (const auto& q : f.points)  // the floor and its turns onto the other two right-angled faces
    for (const Eigen::Vector3f& r : {q, Eigen::Vector3f(q.z(), q.x(), q.y()), Eigen::Vector3f(q.y(), q.z(), q.x())})
      c.points.push_back(r);
  c.points.push_back(Eigen::Vector3f::Zero());                               // the apex itself
  c.points.push_back(Eigen::Vector3f::Constant(static_cast<float>(a / 3)));  // the slanted face's centre
  c.normals.clear();
  // each point seen from outside its face, as by the rig's sensors (normals are estimated)
  const Eigen::Vector3f out_slant = Eigen::Vector3f::Ones().normalized();
  for (size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3f& q = c.points[i];
    Eigen::Vector3f out = out_slant;
    if (i + 2 == c.size())
      out = -out_slant;  // the apex
    else if (i >= slant_points && i + 1 < c.size())
      out = -Eigen::Vector3f::Unit(q.x() < 1e-9f ? 0 : q.y() < 1e-9f ? 1 : 2);
    c.viewpoints.push_back(q + 0.5f * out);
  }
  PlanParams pp;
  pp.mode = "paper";
  // no two faces are opposite; the apex's estimated normal, the mean of its three faces'
  // normals, is exactly opposite the slanted face's: the paper's criterion takes that pair
  PlanStats apex_st;
  const base::GraspSet apex = PlanGrasps(c, pp, &apex_st);
  ASSERT_TRUE(apex.graspable) << apex_st.verdict;
  const base::Grasp& g = apex.grasps[0];
  const Eigen::Vector3d apex_end = g.p.norm() < g.t.norm() ? g.p : g.t;
  const Eigen::Vector3d face_end = g.p.norm() < g.t.norm() ? g.t : g.p;
  EXPECT_LT(apex_end.norm(), 0.006);
  EXPECT_NEAR(face_end.sum(), a, 1e-3);  // on the slanted face x + y + z = a
  // leaving out edges and vertices, nothing is graspable
  pp.paper_max_curvature = 0.04;
  PlanStats st;
  EXPECT_FALSE(PlanGrasps(c, pp, &st).graspable);
  EXPECT_GT(st.edge_points, 0u);
}

TEST(PlanGrasps, FrictionConeAndAngleCriteria) {
  const base::PointCloud c = Noisy(sim::MakeBox({0.05, 0.04, 0.03}), 3000, 17, 0.0003, 0.05);
  PlanParams cone;
  PlanStats st_cone;
  PlanGrasps(c, cone, &st_cone);
  EXPECT_NEAR(st_cone.cone_half_angle_rad, std::atan(0.5), 1e-12);
  PlanParams strict;
  strict.min_angle_rad = 3.12;
  PlanStats st_strict;
  const base::GraspSet s = PlanGrasps(c, strict, &st_strict);
  for (const auto& g : s.grasps) EXPECT_GT(g.angle_rad, 3.12);
  // the paper's 1.2 degrees accept far fewer noisy pairs than a mu = 0.5 cone
  EXPECT_LT(st_strict.pairs_accepted, st_cone.pairs_accepted);
  PlanParams slippery;
  slippery.friction = 0.01;
  PlanStats st_slip;
  PlanGrasps(c, slippery, &st_slip);
  EXPECT_LT(st_slip.pairs_accepted, st_cone.pairs_accepted);
}

// the approach direction by brute force: every point against every sampled direction
Eigen::Vector3d ReferenceApproach(const base::PointCloud& c, const Eigen::Vector3d& p, const Eigen::Vector3d& t,
                                  int samples, double corridor) {
  const Eigen::Vector3d x = (t - p).normalized();
  int least = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(x[a]) < std::abs(x[least])) least = a;
  const Eigen::Vector3d e1 = x.cross(Eigen::Vector3d::Unit(least)).normalized();
  const Eigen::Vector3d e2 = x.cross(e1);
  const Eigen::Vector3d mid = 0.5 * (p + t);
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector3d best_z = e1;
  for (int s = 0; s < samples; ++s) {
    const double th = 2.0 * M_PI * s / samples;
    const Eigen::Vector3d z = std::cos(th) * e1 + std::sin(th) * e2;
    const Eigen::Vector3d y = z.cross(x);
    double extent = 0.0;
    for (const auto& q : c.points) {
      const Eigen::Vector3d d = q.cast<double>() - mid;
      if (std::abs(d.dot(y)) > corridor) continue;
      extent = std::max(extent, d.dot(z));
    }
    if (extent < best) {
      best = extent;
      best_z = z;
    }
  }
  return best_z.normalized();
}

TEST(PlanGrasps, ApproachEqualsTheBruteForceReference) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-0.06, 0.06);
  for (int trial = 0; trial < 12; ++trial) {
    base::PointCloud c = trial % 2 ? sim::SampleSurface(sim::MakeBox({0.12, 0.08, 0.05}), 3000, trial)
                                   : sim::SampleSurface(sim::MakeCylinder(0.03, 0.15, 24), 3000, trial);
    const Eigen::Vector3d p(u(rng), u(rng), u(rng)), t(u(rng), u(rng), u(rng));
    for (double corridor : {0.01, 0.04}) {
      const Eigen::Vector3d want = ReferenceApproach(c, p, t, 36, corridor);
      const Eigen::Vector3d got = ChooseApproach(c, p, t, 36, corridor);
      EXPECT_LT((got - want).norm(), 1e-9) << "trial " << trial << " corridor " << corridor;
    }
  }
}

TEST(PlanGrasps, SameGraspsForAnyThreadCount) {
  base::PointCloud c = Noisy(sim::MakeCylinder(0.025, 0.08, 32), 3000, 18, 0.0003, 0.0);
  c.normals.clear();  // estimated and oriented too
  PlanParams a, b;
  a.threads = 1;
  b.threads = 3;
  base::GraspSet sa = PlanGrasps(c, a), sb = PlanGrasps(c, b);
  sa.seconds = sb.seconds = 0;
  EXPECT_EQ(base::GraspSetToJson(sa).dump(), base::GraspSetToJson(sb).dump());
  EXPECT_FALSE(sa.grasps.empty());
}

TEST(PlanGrasps, BadInputThrowsOneLineErrors) {
  const base::PointCloud c = sim::SampleSurface(sim::MakeBox({0.05, 0.05, 0.05}), 500, 19);
  PlanParams p;
  p.max_width_m = 0.0;
  EXPECT_THROW(PlanGrasps(c, p), base::InputError);
  p = PlanParams{};
  p.min_width_m = 0.2;
  EXPECT_THROW(PlanGrasps(c, p), base::InputError);
  p = PlanParams{};
  p.mode = "best";
  EXPECT_THROW(PlanGrasps(c, p), base::InputError);
  EXPECT_THROW(PlanGrasps(base::PointCloud{}, PlanParams{}), base::InputError);
  base::PointCloud few;
  for (int i = 0; i < 5; ++i) few.points.emplace_back(0.01f * i, 0.f, 0.f);
  EXPECT_THROW(PlanGrasps(few, PlanParams{}), base::InputError);
  base::PointCloud same;
  for (int i = 0; i < 20; ++i) same.points.emplace_back(0.f, 0.f, 0.f);
  EXPECT_THROW(PlanGrasps(same, PlanParams{}), base::InputError);
  base::PointCloud bad = c;
  bad.normals[0] = Eigen::Vector3f::Zero();
  try {
    PlanGrasps(bad, PlanParams{});
    ADD_FAILURE() << "no throw";
  } catch (const base::InputError& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("normal 0"), std::string::npos);
  }
}

}  // namespace
}  // namespace graspsim
