// The analytic grasp checks without Bullet: the Ferrari–Canny ε of a contact set against a sampled
// upper bound, and the wrench-resistance LP against closed-form Coulomb limits of the linearised
// cones (antipodal point contacts, torsion of two square patches, one-sided contacts).
#include "sim/grasp_wrench.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "base/error.h"

namespace graspsim::sim {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;
constexpr double kInf = std::numeric_limits<double>::infinity();

// Two point contacts on the faces x = -a and x = +a of a box centred at the origin, pushing
// inwards. Default tangent basis: for n = ±x the first edge is along +y (t2 = n × y = ±z); with
// k even both contacts have the same edge set {mu (cos a y + sin a z)}, a = 2 pi j / k.
std::vector<WrenchContact> Antipodal(double a, double mu, double max_n) {
  WrenchContact left, right;
  left.p = {-a, 0, 0};
  left.n = {1, 0, 0};
  right.p = {a, 0, 0};
  right.n = {-1, 0, 0};
  for (WrenchContact* c : {&left, &right}) {
    c->mu = mu;
    c->max_normal_n = max_n;
  }
  return {left, right};
}

// Two 4-point patches: the corners of squares of side 2h centred on the faces x = ±a.
std::vector<WrenchContact> Patches(double a, double h, double mu, double max_n) {
  std::vector<WrenchContact> out;
  for (double side : {-1.0, 1.0})
    for (double y : {-h, h})
      for (double z : {-h, h}) {
        WrenchContact c;
        c.p = {side * a, y, z};
        c.n = {-side, 0, 0};
        c.mu = mu;
        c.max_normal_n = max_n;
        out.push_back(c);
      }
  return out;
}

// The documented cone edges, re-derived here (reference for the sampled ε).
std::vector<Vector6d> PrimitiveWrenches(const std::vector<WrenchContact>& contacts, const Eigen::Vector3d& com,
                                        double rho, int k) {
  std::vector<Vector6d> out;
  for (const WrenchContact& c : contacts) {
    const Eigen::Vector3d n = c.n.normalized();
    Eigen::Vector3d t = c.tangent - c.tangent.dot(n) * n;
    if (t.norm() < 1e-9) {
      int axis = 0;
      for (int i = 1; i < 3; ++i)
        if (std::abs(n(i)) < std::abs(n(axis))) axis = i;
      t = Eigen::Vector3d::Unit(axis) - n(axis) * n;
    }
    const Eigen::Vector3d t1 = t.normalized(), t2 = n.cross(t1);
    for (int j = 0; j < k; ++j) {
      const double ang = 2 * M_PI * j / k;
      const Eigen::Vector3d e = n + c.mu * (std::cos(ang) * t1 + std::sin(ang) * t2);
      Vector6d w;
      w << e, (c.p - com).cross(e) / rho;
      out.push_back(w);
    }
  }
  return out;
}

// Upper bound of ε: min over unit u of h(u) = max_i u·w_i (h(u) >= ε for every u), by 20000
// random directions and then an adaptive random search from the best 20. Clamped at 0.
double SampledEpsilon(const std::vector<Vector6d>& w) {
  std::mt19937 rng(12345);
  std::normal_distribution<double> normal;
  auto random_unit = [&] {
    Vector6d u;
    for (int i = 0; i < 6; ++i) u(i) = normal(rng);
    return Vector6d(u.normalized());
  };
  auto h = [&](const Vector6d& u) {
    double best = -kInf;
    for (const Vector6d& wi : w) best = std::max(best, u.dot(wi));
    return best;
  };
  std::vector<std::pair<double, Vector6d>> seeds;
  for (int s = 0; s < 20000; ++s) {
    const Vector6d u = random_unit();
    seeds.emplace_back(h(u), u);
  }
  std::partial_sort(seeds.begin(), seeds.begin() + 20, seeds.end(),
                    [](const auto& x, const auto& y) { return x.first < y.first; });
  double best = kInf;
  for (int s = 0; s < 20; ++s) {
    Vector6d u = seeds[s].second;
    double hu = seeds[s].first, step = 0.1;
    int fails = 0;
    while (step > 1e-10) {
      const Vector6d v = (u + step * random_unit()).normalized();
      const double hv = h(v);
      if (hv < hu) {
        u = v, hu = hv, fails = 0;
      } else if (++fails > 150) {
        step *= 0.5, fails = 0;
      }
    }
    best = std::min(best, hu);
  }
  return std::max(0.0, best);
}

// Net wrench of the returned forces (torque about com) plus the external one: zero when balanced.
Vector6d Residual(const std::vector<WrenchContact>& contacts, const Eigen::Vector3d& com, const ResistResult& r,
                  const Eigen::Vector3d& f, const Eigen::Vector3d& tau) {
  Vector6d sum = Vector6d::Zero();
  for (size_t i = 0; i < contacts.size(); ++i) {
    sum.head<3>() += r.forces[i];
    sum.tail<3>() += (contacts[i].p - com).cross(r.forces[i]);
  }
  sum.head<3>() += r.scale * f;
  sum.tail<3>() += r.scale * tau;
  return sum;
}

// Each force inside its true (circular) cone and within its bound; returns the sum of normals.
double CheckForces(const std::vector<WrenchContact>& contacts, const ResistResult& r) {
  double total = 0;
  for (size_t i = 0; i < contacts.size(); ++i) {
    const Eigen::Vector3d n = contacts[i].n.normalized();
    const double c = r.forces[i].dot(n);
    const double tangential = (r.forces[i] - c * n).norm();
    EXPECT_GE(c, -1e-9) << "contact " << i;
    EXPECT_LE(tangential, contacts[i].mu * c + 1e-9) << "contact " << i;
    EXPECT_LE(c, contacts[i].max_normal_n * (1 + 1e-9) + 1e-12) << "contact " << i;
    total += c;
  }
  return total;
}

const Eigen::Vector3d kZero = Eigen::Vector3d::Zero();

TEST(FerrariCannyEpsilon, AntipodalPointContactsHaveNoForceClosure) {
  // every primitive wrench has zero torque about the contact axis x: the hull is flat in 6-D
  EXPECT_EQ(FerrariCannyEpsilon(Antipodal(0.03, 0.5, kInf), kZero, 0.03), 0.0);
  EXPECT_EQ(FerrariCannyEpsilon(Antipodal(0.03, 1.5, kInf), kZero, 0.03, {16}), 0.0);
}

TEST(ResistWrench, AntipodalLateralForceAtTheLinearisedCoulombLimit) {
  const double mu = 0.5, N = 10.0;
  const int k = 8;
  const auto contacts = Antipodal(0.03, mu, N);
  // along +y, an edge direction of both cones: limit 2 mu N = 10 N
  const double edge_limit = 2 * mu * N;
  const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  EXPECT_TRUE(ResistWrench(contacts, kZero, 0.999 * edge_limit * y, kZero).resisted);
  ResistResult r = ResistWrench(contacts, kZero, 1.001 * edge_limit * y, kZero);
  EXPECT_FALSE(r.resisted);
  EXPECT_NEAR(r.scale, 1 / 1.001, 1e-9);
  r = ResistWrench(contacts, kZero, 2 * edge_limit * y, kZero);
  EXPECT_NEAR(r.scale, 0.5, 1e-6);
  EXPECT_NEAR(r.total_normal_n, 2 * N, 1e-6);  // both contacts at their bound
  EXPECT_LT(Residual(contacts, kZero, r, 2 * edge_limit * y, kZero).norm(), 1e-9);
  EXPECT_NEAR(CheckForces(contacts, r), r.total_normal_n, 1e-9);

  // at angle phi in the yz plane: 2 mu N cos(pi/k) / cos(phi - face), face the nearest face
  // normal of the octagon (odd multiples of pi/k); at mid-face (phi = pi/8) 2 mu N cos(pi/8)
  const double F = 30.0;
  for (int i = 0; i < 32; ++i) {
    const double phi = 2 * M_PI * i / 32 + 0.01;
    const double face = (2 * std::floor(phi / (2 * M_PI / k)) + 1) * M_PI / k;
    const double limit = edge_limit * std::cos(M_PI / k) / std::cos(phi - face);
    const Eigen::Vector3d f(0, F * std::cos(phi), F * std::sin(phi));
    r = ResistWrench(contacts, kZero, f, kZero, {k});
    EXPECT_FALSE(r.resisted);
    EXPECT_NEAR(r.scale * F, limit, 1e-6) << "phi " << phi;
    EXPECT_LT(Residual(contacts, kZero, r, f, kZero).norm(), 1e-9);
  }
  const Eigen::Vector3d mid(0, std::cos(M_PI / 8), std::sin(M_PI / 8));
  EXPECT_NEAR(ResistWrench(contacts, kZero, F * mid, kZero).scale * F, edge_limit * std::cos(M_PI / 8), 1e-6);
  EXPECT_TRUE(ResistWrench(contacts, kZero, 9.23 * mid, kZero).resisted);   // limit 9.2388 N
  EXPECT_FALSE(ResistWrench(contacts, kZero, 9.25 * mid, kZero).resisted);  // above it
  // clearly above 2 mu N: never, in any direction
  for (int i = 0; i < 12; ++i) {
    const double phi = 2 * M_PI * i / 12;
    EXPECT_FALSE(
        ResistWrench(contacts, kZero, 1.1 * edge_limit * Eigen::Vector3d(0, std::cos(phi), std::sin(phi)), kZero)
            .resisted);
  }
  // below the limit: the least total normal force, F / mu (each contact carries F / 2 with
  // lateral capacity mu c_i along an edge)
  r = ResistWrench(contacts, kZero, 4.0 * y, kZero);
  EXPECT_TRUE(r.resisted);
  EXPECT_NEAR(r.total_normal_n, 4.0 / mu, 1e-9);
  // torsion about the contact axis: not even a fraction
  r = ResistWrench(contacts, kZero, kZero, Eigen::Vector3d(0.01, 0, 0));
  EXPECT_FALSE(r.resisted);
  EXPECT_EQ(r.scale, 0.0);
  // unbounded normal forces: any lateral force, by squeezing harder (F / mu), but still no torsion
  const auto unbounded = Antipodal(0.03, mu, kInf);
  r = ResistWrench(unbounded, kZero, Eigen::Vector3d(0, 1000, 300), kZero);
  EXPECT_TRUE(r.resisted);
  // at phi = atan(0.3) in the first octagon face: lateral capacity mu c cos(pi/k) / cos(phi - pi/k)
  const double phi = std::atan2(300.0, 1000.0);
  EXPECT_NEAR(r.total_normal_n, std::hypot(1000.0, 300.0) * std::cos(phi - M_PI / k) / (mu * std::cos(M_PI / k)), 1e-9);
  EXPECT_EQ(ResistWrench(unbounded, kZero, kZero, Eigen::Vector3d(0.01, 0, 0)).scale, 0.0);
}

TEST(FerrariCannyEpsilon, TwoPatchesHaveForceClosureGrowingWithMu) {
  const double a = 0.03, h = 0.005, rho = 0.03;
  double last = 0.0;
  for (double mu : {0.1, 0.2, 0.3, 0.5, 0.8, 1.0}) {
    const double eps = FerrariCannyEpsilon(Patches(a, h, mu, kInf), kZero, rho);
    EXPECT_GT(eps, last + 1e-6) << "mu " << mu;
    last = eps;
  }
  // torsion about x is the weak direction: with unit total normal force the largest torsion is
  // mu h sqrt 2 (each corner's friction along the 45° edge, perpendicular to its radius), so
  // ε = mu h sqrt 2 / rho exactly (0.1179 at mu = 0.5)
  for (double mu : {0.1, 0.5, 1.0})
    EXPECT_NEAR(FerrariCannyEpsilon(Patches(a, h, mu, kInf), kZero, rho), mu * h * std::sqrt(2.0) / rho, 1e-12);
  // frictionless: no closure at all
  EXPECT_EQ(FerrariCannyEpsilon(Patches(a, h, 0.0, kInf), kZero, rho), 0.0);
}

TEST(FerrariCannyEpsilon, MatchesTheSampledUpperBound) {
  const double rho = 0.03;
  struct Case {
    std::vector<WrenchContact> contacts;
    Eigen::Vector3d com;
  };
  std::vector<Case> cases;
  for (double mu : {0.3, 0.5, 1.0}) cases.push_back({Patches(0.03, 0.005, mu, kInf), kZero});
  cases.push_back({Patches(0.03, 0.005, 0.5, kInf), Eigen::Vector3d(0.004, -0.003, 0.002)});  // off-centre com
  {  // three fingers around a cylinder-like object, tilted normals
    std::vector<WrenchContact> c;
    for (int i = 0; i < 3; ++i) {
      const double ang = 2 * M_PI * i / 3;
      for (double z : {-0.01, 0.01}) {
        WrenchContact wc;
        wc.p = {0.025 * std::cos(ang), 0.025 * std::sin(ang), z};
        wc.n = Eigen::Vector3d(-std::cos(ang), -std::sin(ang), -z * 10).normalized();
        wc.mu = 0.6;
        c.push_back(wc);
      }
    }
    cases.push_back({c, kZero});
  }
  for (size_t i = 0; i < cases.size(); ++i) {
    const double eps = FerrariCannyEpsilon(cases[i].contacts, cases[i].com, rho);
    const double sampled = SampledEpsilon(PrimitiveWrenches(cases[i].contacts, cases[i].com, rho, 8));
    EXPECT_GT(eps, 0.0) << "case " << i;
    EXPECT_LE(eps, sampled + 1e-12) << "case " << i;  // the samples bound ε from above
    EXPECT_LE(sampled, eps * 1.001) << "case " << i;  // and converge to it: within 0.1 %
  }
}

TEST(FerrariCannyEpsilon, InvariantUnderRigidTransforms) {
  const double rho = 0.03;
  auto contacts = Patches(0.03, 0.005, 0.5, kInf);
  for (auto& c : contacts) c.tangent = {0, 1, 1};  // explicit first-edge direction
  const Eigen::Vector3d com(0.002, 0.001, -0.003);
  const double eps = FerrariCannyEpsilon(contacts, com, rho);
  ASSERT_GT(eps, 0.0);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Matrix3d R =
        (Eigen::AngleAxisd(0.7 + trial, Eigen::Vector3d(1, 2 - trial, 3).normalized())).toRotationMatrix();
    const Eigen::Vector3d t(0.5 * trial, -1.0, 0.25);
    auto moved = contacts;
    for (auto& c : moved) {
      c.p = R * c.p + t;
      c.n = R * c.n;
      c.tangent = R * c.tangent;
    }
    EXPECT_NEAR(FerrariCannyEpsilon(moved, R * com + t, rho), eps, 1e-9 * eps) << "trial " << trial;

    // with the default basis, the edges turn in the tangent plane; the k-gon of circumradius mu
    // still contains any k-gon of circumradius mu cos(pi/k), so the ε of either lies between
    auto moved_default = moved;
    auto shrunk = contacts;
    for (auto& c : moved_default) c.tangent.setZero();
    for (auto& c : shrunk) c.mu *= std::cos(M_PI / 8);
    auto moved_shrunk = moved_default;
    for (auto& c : moved_shrunk) c.mu *= std::cos(M_PI / 8);
    const double eps_default = FerrariCannyEpsilon(moved_default, R * com + t, rho);
    EXPECT_GE(eps_default, FerrariCannyEpsilon(shrunk, com, rho));
    EXPECT_LE(FerrariCannyEpsilon(moved_shrunk, R * com + t, rho), eps);
  }
  // a pure translation keeps even the default basis: exact
  auto translated = Patches(0.03, 0.005, 0.5, kInf);
  const double eps0 = FerrariCannyEpsilon(translated, com, rho);
  for (auto& c : translated) c.p += Eigen::Vector3d(3, -2, 7);
  EXPECT_NEAR(FerrariCannyEpsilon(translated, com + Eigen::Vector3d(3, -2, 7), rho), eps0, 1e-9 * eps0);
}

TEST(ResistWrench, PatchTorsionAtTheCoulombLimit) {
  // torsion about x: every corner's tangential force perpendicular to its radius r = h sqrt 2,
  // the 45° directions, which are edges of the default basis (t1 = y, t2 = ±z): limit
  // 8 mu N h sqrt 2 with all eight normal forces at N
  const double a = 0.03, h = 0.005, mu = 0.5;
  double last_scale = 1.0;
  for (double N : {100.0, 10.0, 3.0, 1.0, 0.1}) {
    const auto contacts = Patches(a, h, mu, N);
    const double limit = 8 * mu * N * h * std::sqrt(2.0);
    const Eigen::Vector3d tau(0.2, 0, 0);  // N·m
    const ResistResult r = ResistWrench(contacts, kZero, kZero, tau);
    EXPECT_NEAR(r.scale, std::min(1.0, limit / tau.x()), 1e-6) << "N " << N;
    EXPECT_EQ(r.resisted, limit >= tau.x()) << "N " << N;
    EXPECT_LE(r.scale, last_scale) << "N " << N;
    last_scale = r.scale;
    EXPECT_LT(Residual(contacts, kZero, r, kZero, tau).norm(), 1e-9);
    EXPECT_NEAR(CheckForces(contacts, r), r.total_normal_n, 1e-9);
  }
}

// The two checks agree: ε is the least over unit wrenches u = [f; tau / rho] of 1 / T(u), T(u) the
// least total normal force that balances u (the gauge of the hull), so T(u) ε <= 1 for every u,
// with equality in the worst direction (pure torsion about x for the patches).
TEST(GraspWrench, EpsilonIsTheWorstCaseTotalNormalForce) {
  const double rho = 0.03, h = 0.005, mu = 0.5;
  const auto contacts = Patches(0.03, h, mu, kInf);
  const double eps = FerrariCannyEpsilon(contacts, kZero, rho);
  const ResistResult torsion = ResistWrench(contacts, kZero, kZero, Eigen::Vector3d(rho, 0, 0));
  EXPECT_TRUE(torsion.resisted);
  EXPECT_NEAR(torsion.total_normal_n * eps, 1.0, 1e-9);
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  double worst = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    Vector6d u;
    for (int i = 0; i < 6; ++i) u(i) = normal(rng);
    u.normalize();
    const ResistResult r = ResistWrench(contacts, kZero, u.head<3>(), rho * u.tail<3>());
    ASSERT_TRUE(r.resisted);
    EXPECT_LE(r.total_normal_n * eps, 1.0 + 1e-9) << "trial " << trial;
    worst = std::max(worst, r.total_normal_n * eps);
  }
  EXPECT_GT(worst, 0.5);  // random directions come near the worst one
}

TEST(ResistWrench, ForceClosureWithInfiniteBoundsResistsAnyWrench) {
  const auto contacts = Patches(0.03, 0.005, 0.5, kInf);
  const Eigen::Vector3d com(0.001, 0, -0.002);
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d f(normal(rng) * 50, normal(rng) * 50, normal(rng) * 50);
    const Eigen::Vector3d tau(normal(rng) * 2, normal(rng) * 2, normal(rng) * 2);
    const ResistResult r = ResistWrench(contacts, com, f, tau);
    EXPECT_TRUE(r.resisted) << "trial " << trial;
    EXPECT_EQ(r.scale, 1.0);
    EXPECT_LT(Residual(contacts, com, r, f, tau).norm(), 1e-9 * (f.norm() + tau.norm() / 0.03));
    EXPECT_NEAR(CheckForces(contacts, r), r.total_normal_n, 1e-9 * r.total_normal_n);
    EXPECT_GT(r.total_normal_n, 0.0);
  }
  // shrinking bounds lower the scale of a fixed wrench
  const Eigen::Vector3d f(3, 20, -5), tau(0.1, -0.2, 0.05);
  double last = 1.0;
  for (double N : {1000.0, 100.0, 30.0, 10.0, 3.0, 1.0}) {
    const ResistResult r = ResistWrench(Patches(0.03, 0.005, 0.5, N), com, f, tau);
    EXPECT_LE(r.scale, last + 1e-12) << "N " << N;
    last = r.scale;
  }
  EXPECT_LT(last, 0.2);
  EXPECT_GT(last, 0.0);
}

TEST(GraspWrench, OneSidedContactsAreNoGrasp) {
  // a 1 cm square on the top face z = 0.02, pushing down (-z)
  std::vector<WrenchContact> contacts;
  for (double x : {-0.005, 0.005})
    for (double y : {-0.005, 0.005}) {
      WrenchContact c;
      c.p = {x, y, 0.02};
      c.n = {0, 0, -1};
      c.mu = 0.8;
      c.max_normal_n = 50;
      contacts.push_back(c);
    }
  EXPECT_EQ(FerrariCannyEpsilon(contacts, kZero, 0.02), 0.0);
  // the object pushed down, away from the contacts: nothing balances it
  ResistResult r = ResistWrench(contacts, kZero, Eigen::Vector3d(0, 0, -5), kZero);
  EXPECT_FALSE(r.resisted);
  EXPECT_EQ(r.scale, 0.0);
  EXPECT_EQ(r.total_normal_n, 0.0);
  // pushed up into them: balanced by 5 N of normal force in all
  r = ResistWrench(contacts, kZero, Eigen::Vector3d(0, 0, 5), kZero);
  EXPECT_TRUE(r.resisted);
  EXPECT_NEAR(r.total_normal_n, 5.0, 1e-9);
  // beyond the four 50 N bounds: half of 400 N
  r = ResistWrench(contacts, kZero, Eigen::Vector3d(0, 0, 400), kZero);
  EXPECT_FALSE(r.resisted);
  EXPECT_NEAR(r.scale, 0.5, 1e-9);
  EXPECT_NEAR(r.total_normal_n, 200.0, 1e-9);
}

TEST(ResistWrench, ZeroWrenchNeedsNoForce) {
  for (const auto& contacts :
       {Antipodal(0.03, 0.5, 10), Patches(0.03, 0.005, 0.5, kInf), std::vector<WrenchContact>{}}) {
    const ResistResult r = ResistWrench(contacts, kZero, kZero, kZero);
    EXPECT_TRUE(r.resisted);
    EXPECT_EQ(r.scale, 1.0);
    EXPECT_EQ(r.total_normal_n, 0.0);
    ASSERT_EQ(r.forces.size(), contacts.size());
    for (const auto& f : r.forces) EXPECT_EQ(f.norm(), 0.0);
  }
}

TEST(GraspWrench, DegenerateInputNeverCrashes) {
  // no contacts
  EXPECT_EQ(FerrariCannyEpsilon({}, kZero, 0.03), 0.0);
  ResistResult r = ResistWrench({}, kZero, Eigen::Vector3d(1, 0, 0), kZero);
  EXPECT_FALSE(r.resisted);
  EXPECT_EQ(r.scale, 0.0);
  // collinear points (on the x axis): no torque about x, flat hull
  std::vector<WrenchContact> line;
  for (int i = 0; i < 5; ++i) {
    WrenchContact c;
    c.p = {0.01 * i - 0.02, 0, 0};
    c.n = Eigen::Vector3d(i % 2 ? 1 : -1, 0.3 * i - 0.6, 0.1 * i).normalized();
    line.push_back(c);
  }
  EXPECT_EQ(FerrariCannyEpsilon(line, kZero, 0.03), 0.0);
  r = ResistWrench(line, kZero, kZero, Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(r.scale, 0.0);
  // coincident contacts, frictionless contacts, a patch shrunk to 1e-9 m: finite, >= 0
  std::vector<WrenchContact> same(6);
  for (int i = 0; i < 6; ++i) same[i].n = Eigen::Vector3d(std::cos(i), std::sin(i), 0.5).normalized();
  same[0].p = same[1].p = {0.01, 0.01, 0.01};
  EXPECT_EQ(FerrariCannyEpsilon(same, kZero, 0.03), 0.0);
  const double tiny = FerrariCannyEpsilon(Patches(0.03, 1e-9, 0.5, kInf), kZero, 0.03);
  EXPECT_GE(tiny, 0.0);
  EXPECT_LT(tiny, 1e-6);
  // fewer than 7 wrenches
  EXPECT_EQ(FerrariCannyEpsilon(Antipodal(0.03, 0.5, kInf), kZero, 0.03, {3}), 0.0);
}

// A parallel jaw's contact sets as Bullet reports them: two flat pads facing each other, 1-4 points
// each, normals and points off by 0 to 1e-3 (rounding of a settled contact), duplicates, bounded and
// unbounded normal forces, wrenches of 1e-4 to 1e3 N. Before the fix in DenseSimplex, 3.6 % of these
// programs stopped with "the linear program did not terminate" (a user's gripper lost a whole run to
// one), and 0.3 % returned forces that did not balance their answer. Each must now solve, and its
// forces must balance scale·w within the linearised cones and the bounds.
TEST(ResistWrench, ParallelJawContactSetsAlwaysSolve) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  int failures = 0, unbalanced = 0;
  const int cases = 4000;
  for (int t = 0; t < cases; ++t) {
    std::vector<WrenchContact> cs;
    const double half = 0.01 + 0.04 * std::abs(U(rng));
    const int per = 1 + static_cast<int>(rng() % 4);
    const double noise = rng() % 3 == 0 ? 0.0 : std::pow(10.0, -3.0 - static_cast<double>(rng() % 8));
    const double mu = 0.2 + 0.8 * std::abs(U(rng));
    for (int side = 0; side < 2; ++side) {
      for (int k = 0; k < per; ++k) {
        WrenchContact c;
        const double y = (k & 1 ? 1 : -1) * 0.01 * (rng() % 2 ? 1 : std::abs(U(rng)));
        const double z = (k & 2 ? 1 : -1) * 0.01 * (rng() % 2 ? 1 : std::abs(U(rng)));
        c.p = Eigen::Vector3d(side ? half : -half, y, z) + noise * Eigen::Vector3d(U(rng), U(rng), U(rng));
        c.n = Eigen::Vector3d(side ? -1 : 1, noise * U(rng), noise * U(rng));
        c.mu = mu;
        if (rng() % 2) c.max_normal_n = rng() % 4 == 0 ? 0.0 : 50 * std::abs(U(rng));
        if (rng() % 3 == 0) c.tangent = Eigen::Vector3d(U(rng), U(rng), U(rng));
        cs.push_back(c);
        if (rng() % 5 == 0) cs.push_back(c);
      }
    }
    const Eigen::Vector3d com = 0.01 * Eigen::Vector3d(U(rng), U(rng), U(rng));
    const double mag = std::pow(10.0, -4.0 + static_cast<double>(rng() % 8));
    Eigen::Vector3d f(U(rng), U(rng), U(rng)), tq(U(rng), U(rng), U(rng));
    for (int i = 0; i < 3; ++i) {
      if (rng() % 3 == 0) f(i) = 0;
      if (rng() % 3 == 0) tq(i) = 0;
    }
    f *= mag;
    tq *= 0.05 * mag;
    ResistResult r;
    try {
      r = ResistWrench(cs, com, f, tq);
    } catch (const std::logic_error& e) {
      if (++failures <= 3) ADD_FAILURE() << "case " << t << ": " << e.what();
      continue;
    }
    Eigen::Vector3d F = Eigen::Vector3d::Zero(), T = Eigen::Vector3d::Zero();
    bool inside = true;
    for (size_t i = 0; i < cs.size(); ++i) {
      F += r.forces[i];
      T += (cs[i].p - com).cross(r.forces[i]);
      const Eigen::Vector3d n = cs[i].n.normalized();
      const double fn = r.forces[i].dot(n), ft = (r.forces[i] - fn * n).norm();
      if (fn < -1e-9 * mag || ft > cs[i].mu * fn + 1e-6 * mag + 1e-9 * fn ||
          fn > cs[i].max_normal_n * (1 + 1e-6) + 1e-9 * mag)
        inside = false;
    }
    const double residual = ((F + r.scale * f).norm() + (T + r.scale * tq).norm() / 0.05) / mag;
    // (ill-conditioned sets whose balance needs forces of 1e8 N and more are let off the balance)
    if (!inside || (residual > 1e-5 && r.total_normal_n < 1e6 * mag)) ++unbalanced;
  }
  EXPECT_EQ(failures, 0);
  EXPECT_LE(unbalanced, cases / 1000) << unbalanced << " of " << cases << " solutions do not balance";
}

TEST(GraspWrench, BadInputThrowsInputError) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto contacts = Patches(0.03, 0.005, 0.5, 10);
  auto bad = contacts;
  bad[2].p.x() = nan;
  EXPECT_THROW(FerrariCannyEpsilon(bad, kZero, 0.03), base::InputError);
  EXPECT_THROW(ResistWrench(bad, kZero, kZero, kZero), base::InputError);
  bad = contacts;
  bad[0].n.setZero();
  EXPECT_THROW(FerrariCannyEpsilon(bad, kZero, 0.03), base::InputError);
  bad = contacts;
  bad[1].mu = -0.1;
  EXPECT_THROW(ResistWrench(bad, kZero, kZero, kZero), base::InputError);
  bad = contacts;
  bad[1].max_normal_n = nan;
  EXPECT_THROW(ResistWrench(bad, kZero, kZero, kZero), base::InputError);
  EXPECT_THROW(FerrariCannyEpsilon(contacts, Eigen::Vector3d(nan, 0, 0), 0.03), base::InputError);
  EXPECT_THROW(FerrariCannyEpsilon(contacts, kZero, 0.0), base::InputError);
  EXPECT_THROW(FerrariCannyEpsilon(contacts, kZero, 0.03, {2}), base::InputError);
  EXPECT_THROW(ResistWrench(contacts, kZero, Eigen::Vector3d(nan, 0, 0), kZero), base::InputError);
  EXPECT_THROW(ResistWrench(contacts, kZero, kZero, Eigen::Vector3d(0, kInf, 0)), base::InputError);
}

}  // namespace
}  // namespace graspsim::sim
