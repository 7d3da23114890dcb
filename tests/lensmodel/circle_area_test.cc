// Tests of the circle intersection areas (lensmodel/circle_area.h, seed
// section 9 with ERRATA 2 and 5).
//
// Oracle: an independent polygon computation. Each circle is replaced by its
// inscribed and by its circumscribed regular n-gon; the polygons are
// intersected exactly (Sutherland-Hodgman clipping of convex polygons). The
// true area lies between the two polygon areas, so the bracket is a rigorous
// tolerance set by the polygon resolution n (plus a few ulps of rounding).
//
// Continuity: along seeded random straight paths in parameter space, the
// area must change by at most L * step between neighbouring samples, with L a
// Lipschitz bound of the geometry: growing a radius by dr adds at most
// 2 pi r dr of area; translating a disc of radius r by dd changes its
// intersection with anything by at most the area of the symmetric difference
// of the disc and its translate, <= 4 r dd. Every branch change found on a
// path is bisected to 1e-14 and the values on both sides compared.
#include "lensmodel/circle_area.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <utility>
#include <vector>

namespace pt {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Absolute slack for double rounding: each formula is a few dozen flops on
// values of order 1 (areas <= pi * 1.5^2 here), so errors are ~1e-15; 1e-12
// leaves a wide margin and is still far below any branch mistake (>= 1e-6).
constexpr double kRound = 1e-12;

struct Pt2 {
  double x, y;
};
using Polygon = std::vector<Pt2>;

Polygon RegularPolygon(double cx, double radius, int n, bool circumscribed) {
  const double rv = circumscribed ? radius / std::cos(kPi / n) : radius;
  Polygon p(n);
  for (int k = 0; k < n; ++k) {
    const double th = 2 * kPi * (k + 0.5) / n;
    p[k] = {cx + rv * std::cos(th), rv * std::sin(th)};
  }
  return p;
}

// Clips `subject` against the convex, counter-clockwise polygon `clip`.
Polygon Clip(const Polygon& subject, const Polygon& clip) {
  Polygon out = subject;
  for (size_t i = 0; i < clip.size() && !out.empty(); ++i) {
    const Pt2 a = clip[i], b = clip[(i + 1) % clip.size()];
    auto side = [&](const Pt2& p) { return (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x); };
    Polygon in = std::move(out);
    out.clear();
    for (size_t j = 0; j < in.size(); ++j) {
      const Pt2 p = in[j], q = in[(j + 1) % in.size()];
      const double sp = side(p), sq = side(q);
      if (sp >= 0) out.push_back(p);
      if ((sp >= 0) != (sq >= 0)) {
        const double t = sp / (sp - sq);
        out.push_back({p.x + t * (q.x - p.x), p.y + t * (q.y - p.y)});
      }
    }
  }
  return out;
}

double PolygonArea(const Polygon& p) {
  double a = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const Pt2 u = p[i], v = p[(i + 1) % p.size()];
    a += u.x * v.y - v.x * u.y;
  }
  return 0.5 * std::abs(a);
}

struct Bracket {
  double lo, hi;
};

// Intersection area of discs (centre on the x axis, radius), bracketed by
// inscribed and circumscribed n-gons.
Bracket PolygonIntersection(const std::vector<std::pair<double, double>>& discs, int n) {
  Bracket b{};
  for (const auto& disc : discs) {
    if (disc.second <= 0) return b;  // an empty disc: empty intersection
  }
  for (int outer = 0; outer < 2; ++outer) {
    Polygon p = RegularPolygon(discs[0].first, discs[0].second, n, outer);
    for (size_t i = 1; i < discs.size(); ++i) {
      p = Clip(p, RegularPolygon(discs[i].first, discs[i].second, n, outer));
    }
    (outer ? b.hi : b.lo) = PolygonArea(p);
  }
  return b;
}

Bracket TwoCircleOracle(double R, double r, double d, int n = 2048) {
  return PolygonIntersection({{0.0, R}, {d, r}}, n);
}
Bracket ThreeCircleOracle(double r1, double r2, double r3, double d12, double d23, int n = 1024) {
  return PolygonIntersection({{0.0, r1}, {d12, r2}, {d12 + d23, r3}}, n);
}

// ---------------------------------------------------------------- two circles

struct TwoCase {
  const char* name;
  TwoCircleBranch branch;
  double R, r, d;
};

TEST(TwoCircleArea, EachBranchMatchesPolygonOracle) {
  const TwoCase cases[] = {
      {"disjoint (eq 11)", TwoCircleBranch::kDisjoint, 1.0, 0.5, 1.6},
      {"small inside (eq 12a)", TwoCircleBranch::kSmallInside, 1.0, 0.5, 0.3},
      {"small inside, internally tangent", TwoCircleBranch::kSmallInside, 1.0, 0.5, 0.5},
      {"large inside (eq 12b)", TwoCircleBranch::kLargeInside, 0.5, 1.0, 0.3},
      {"lens (eq 13), R > r", TwoCircleBranch::kLens, 1.0, 0.5, 0.9},
      {"lens (eq 13), R < r", TwoCircleBranch::kLens, 0.36, 0.78, 0.6},
      {"lens (eq 13), equal radii", TwoCircleBranch::kLens, 0.7, 0.7, 0.3},
      {"lens (eq 13), near external tangency", TwoCircleBranch::kLens, 0.7, 0.4, 1.09},
      {"empty (zero radius)", TwoCircleBranch::kEmpty, 0.0, 0.5, 0.1},
      {"empty (negative radius)", TwoCircleBranch::kEmpty, 1.0, -0.5, 0.1},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    ASSERT_EQ(TwoCircleAreaBranch(c.R, c.r, c.d), c.branch);
    const double a = TwoCircleArea(c.R, c.r, c.d);
    const Bracket b = TwoCircleOracle(std::max(c.R, 0.0), std::max(c.r, 0.0), c.d);
    EXPECT_GE(a, b.lo - kRound);
    EXPECT_LE(a, b.hi + kRound);
  }
}

TEST(TwoCircleArea, AtZeroDistanceIsTheSmallerDisc) {
  // ERRATA 2: with d = 0 and r = R, eq. 12 must fire (`<=`), not eq. 13.
  for (double R : {0.1, 0.36, 1.0}) {
    for (double r : {0.05, 0.36, 0.78, 1.0}) {
      const double m = std::min(r, R);
      EXPECT_NE(TwoCircleAreaBranch(R, r, 0.0), TwoCircleBranch::kLens);
      EXPECT_NEAR(TwoCircleArea(R, r, 0.0), kPi * m * m, kRound) << R << " " << r;
    }
  }
  EXPECT_EQ(TwoCircleAreaBranch(0.5, 0.5, 0.0), TwoCircleBranch::kSmallInside);
  EXPECT_TRUE(std::isfinite(TwoCircleArea(0.5, 0.5, 0.0)));
}

TEST(TwoCircleArea, SymmetricInTheRadii) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> rad(0.01, 1.5), dist(0.0, 3.0);
  for (int i = 0; i < 2000; ++i) {
    const double R = rad(rng), r = rad(rng), d = dist(rng);
    EXPECT_NEAR(TwoCircleArea(R, r, d), TwoCircleArea(r, R, d), kRound);
  }
}

TEST(TwoCircleArea, RandomConfigurationsMatchPolygonOracle) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> rad(0.05, 1.2), dist(0.0, 2.5);
  for (int i = 0; i < 300; ++i) {
    const double R = rad(rng), r = rad(rng), d = dist(rng);
    const Bracket b = TwoCircleOracle(R, r, d, 1024);
    const double a = TwoCircleArea(R, r, d);
    EXPECT_GE(a, b.lo - kRound) << R << " " << r << " " << d;
    EXPECT_LE(a, b.hi + kRound) << R << " " << r << " " << d;
  }
}

// Each boundary between branches, approached from both sides: the value is
// continuous (jump bounded by the Lipschitz bound times the step).
TEST(TwoCircleArea, ContinuousAcrossEachNamedBoundary) {
  struct Boundary {
    const char* name;
    double R, r, d;     // a point on the boundary
    double uR, ur, ud;  // crossing direction
  };
  const Boundary bs[] = {
      {"disjoint | lens at d = R + r", 1.0, 0.5, 1.5, 0, 0, 1},
      {"lens | small inside at d = R - r", 1.0, 0.5, 0.5, 0, 0, 1},
      {"lens | large inside at d = r - R", 0.5, 1.0, 0.5, 0, 0, 1},
      {"small inside | large inside at d = 0, r = R", 0.5, 0.5, 0.0, 0, 1, 0},
      {"lens | small inside, crossing through r", 1.0, 0.6, 0.4, 0, 1, 0},
      {"disjoint | lens, crossing through R", 0.8, 0.3, 1.1, 1, 0, 0},
  };
  for (const auto& b : bs) {
    SCOPED_TRACE(b.name);
    for (double h : {1e-3, 1e-6, 1e-9}) {
      const double Rm = b.R - h * b.uR, rm = b.r - h * b.ur, dm = b.d - h * b.ud;
      const double Rp = b.R + h * b.uR, rp = b.r + h * b.ur, dp = b.d + h * b.ud;
      EXPECT_NE(TwoCircleAreaBranch(Rm, rm, dm), TwoCircleAreaBranch(Rp, rp, dp));
      const double L = 2 * kPi * (std::abs(b.uR) * (b.R + h) + std::abs(b.ur) * (b.r + h)) +
                       4 * std::min(b.R, b.r) * std::abs(b.ud);
      EXPECT_LE(std::abs(TwoCircleArea(Rp, rp, dp) - TwoCircleArea(Rm, rm, dm)), L * 2 * h + kRound)
          << "h " << h;
    }
  }
}

TEST(TwoCircleArea, JetDerivativeMatchesNumericDifference) {
  using J = ceres::Jet<double, 3>;
  const double p[3] = {1.0, 0.6, 0.9};  // lens branch
  const J a = TwoCircleArea(J(p[0], 0), J(p[1], 1), J(p[2], 2));
  EXPECT_NEAR(a.a, TwoCircleArea(p[0], p[1], p[2]), 1e-15);
  for (int k = 0; k < 3; ++k) {
    double pp[3] = {p[0], p[1], p[2]}, pm[3] = {p[0], p[1], p[2]};
    const double h = 1e-6;
    pp[k] += h;
    pm[k] -= h;
    const double num =
        (TwoCircleArea(pp[0], pp[1], pp[2]) - TwoCircleArea(pm[0], pm[1], pm[2])) / (2 * h);
    EXPECT_NEAR(a.v[k], num, 1e-7) << "parameter " << k;
  }
  // Known closed forms: dA/dd = -(chord length), dA/dr = r * (angle at r) * 2.
  const double R = p[0], r = p[1], d = p[2];
  const double xr = (d * d + R * R - r * r) / (2 * d);  // chord foot from centre R
  EXPECT_NEAR(a.v[2], -2 * std::sqrt(R * R - xr * xr), 1e-12);
}

// -------------------------------------------------------------- three circles

struct ThreeCase {
  const char* name;
  ThreeCircleBranch branch;
  double r1, r2, r3, d12, d23;
};

TEST(ThreeCircleArea, EachBranchMatchesPolygonOracle) {
  const ThreeCase cases[] = {
      {"disjoint 1-2 (eq 14)", ThreeCircleBranch::kDisjoint12, 0.3, 0.3, 1.0, 0.7, 0.1},
      {"disjoint 2-3 (eq 14)", ThreeCircleBranch::kDisjoint23, 1.0, 0.3, 0.3, 0.1, 0.7},
      {"disjoint 1-3 (eq 14)", ThreeCircleBranch::kDisjoint13, 0.4, 0.5, 0.4, 0.5, 0.5},
      {"1 inside both (eq 15)", ThreeCircleBranch::kOneInsideAll, 0.2, 1.0, 1.0, 0.1, 0.1},
      {"2 inside both (eq 15)", ThreeCircleBranch::kTwoInsideAll, 1.0, 0.36, 1.0, 0.2, 0.2},
      {"3 inside both (eq 15)", ThreeCircleBranch::kThreeInsideAll, 1.0, 1.0, 0.2, 0.1, 0.1},
      {"1 covers 2 (eq 16)", ThreeCircleBranch::kCovered1, 1.0, 0.3, 0.5, 0.2, 0.6},
      {"2 covers 1 (eq 16)", ThreeCircleBranch::kCovered2, 0.3, 1.0, 0.5, 0.2, 0.5},
      {"3 covers 2 (eq 16)", ThreeCircleBranch::kCovered3, 0.5, 0.3, 1.0, 0.6, 0.2},
      {"middle free, symmetric (eq 18a)", ThreeCircleBranch::kMiddleFree, 0.5, 0.45, 0.5, 0.4, 0.4},
      {"middle cuts, symmetric (eq 18b)", ThreeCircleBranch::kMiddleCuts, 0.5, 0.2, 0.5, 0.4, 0.4},
      {"middle free, shading-like (eq 18a)", ThreeCircleBranch::kMiddleFree, 0.75, 0.6, 0.7, 0.5,
       0.45},
      {"middle cuts, shading-like (eq 18b)", ThreeCircleBranch::kMiddleCuts, 0.78, 0.357, 0.72, 0.6,
       0.5},
      {"empty (zero radius)", ThreeCircleBranch::kEmpty, 0.78, 0.0, 0.72, 0.1, 0.1},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    ASSERT_EQ(ThreeCircleAreaBranch(c.r1, c.r2, c.r3, c.d12, c.d23), c.branch);
    const double a = ThreeCircleArea(c.r1, c.r2, c.r3, c.d12, c.d23);
    const Bracket b = ThreeCircleOracle(c.r1, c.r2, c.r3, c.d12, c.d23);
    EXPECT_GE(a, b.lo - kRound);
    EXPECT_LE(a, b.hi + kRound);
    // The cases are chosen so that the branch is not trivially zero unless named so.
    if (c.branch != ThreeCircleBranch::kEmpty && c.branch != ThreeCircleBranch::kDisjoint12 &&
        c.branch != ThreeCircleBranch::kDisjoint23 && c.branch != ThreeCircleBranch::kDisjoint13) {
      EXPECT_GT(a, 0.01);
    }
  }
}

TEST(ThreeCircleArea, RandomConfigurationsMatchPolygonOracle) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> rad(0.05, 1.0), dist(0.0, 0.9);
  std::set<ThreeCircleBranch> seen;
  for (int i = 0; i < 250; ++i) {
    const double r1 = rad(rng), r2 = rad(rng), r3 = rad(rng), d12 = dist(rng), d23 = dist(rng);
    seen.insert(ThreeCircleAreaBranch(r1, r2, r3, d12, d23));
    const Bracket b = ThreeCircleOracle(r1, r2, r3, d12, d23, 512);
    const double a = ThreeCircleArea(r1, r2, r3, d12, d23);
    EXPECT_GE(a, b.lo - kRound) << r1 << " " << r2 << " " << r3 << " " << d12 << " " << d23;
    EXPECT_LE(a, b.hi + kRound) << r1 << " " << r2 << " " << r3 << " " << d12 << " " << d23;
  }
  EXPECT_GE(seen.size(), 9u);  // the random set visits most branches too
}

TEST(ThreeCircleArea, AtZeroDistanceIsTheSmallestDisc) {
  for (double r1 : {0.2, 0.5, 0.78}) {
    for (double r2 : {0.2, 0.357, 0.78}) {
      for (double r3 : {0.2, 0.5, 0.72}) {
        const double m = std::min({r1, r2, r3});
        const ThreeCircleBranch br = ThreeCircleAreaBranch(r1, r2, r3, 0.0, 0.0);
        EXPECT_TRUE(br == ThreeCircleBranch::kOneInsideAll ||
                    br == ThreeCircleBranch::kTwoInsideAll ||
                    br == ThreeCircleBranch::kThreeInsideAll);
        EXPECT_NEAR(ThreeCircleArea(r1, r2, r3, 0.0, 0.0), kPi * m * m, kRound);
      }
    }
  }
  // Only one of the offsets zero: circle 1 and 2 concentric.
  EXPECT_NEAR(ThreeCircleArea(0.8, 0.5, 0.6, 0.0, 0.3), TwoCircleArea(0.5, 0.6, 0.3), kRound);
}

TEST(ThreeCircleArea, MirrorSymmetric) {
  // Reversing the line: B(r1, r2, r3, d12, d23) = B(r3, r2, r1, d23, d12).
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> rad(0.02, 1.2), dist(0.0, 1.2);
  for (int i = 0; i < 5000; ++i) {
    const double r1 = rad(rng), r2 = rad(rng), r3 = rad(rng), d12 = dist(rng), d23 = dist(rng);
    EXPECT_NEAR(ThreeCircleArea(r1, r2, r3, d12, d23), ThreeCircleArea(r3, r2, r1, d23, d12),
                kRound);
  }
}

TEST(ThreeCircleArea, ReducesToTwoCircleWhenOneCircleIsHuge) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> rad(0.05, 1.0), dist(0.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    const double r1 = rad(rng), r3 = rad(rng), d12 = dist(rng), d23 = dist(rng);
    EXPECT_NEAR(ThreeCircleArea(r1, 100.0, r3, d12, d23), TwoCircleArea(r1, r3, d12 + d23), kRound);
  }
}

// Lipschitz bound of B along direction u = (dr1, dr2, dr3, dd12, dd23) at
// radii up to rmax (see the file comment).
double ThreeLipschitz(const std::array<double, 5>& u, double rmax) {
  return 2 * kPi * rmax * (std::abs(u[0]) + std::abs(u[1]) + std::abs(u[2])) +
         4 * rmax * (std::abs(u[3]) + std::abs(u[4]));
}

TEST(ThreeCircleArea, ContinuousAlongRandomPathsAndAcrossEveryBoundary) {
  std::mt19937 rng(2024);
  // Radii from -0.2: paths also cross into empty circles (radius <= 0).
  std::uniform_real_distribution<double> rad(-0.2, 1.0), dist(0.0, 1.0);
  std::map<std::pair<ThreeCircleBranch, ThreeCircleBranch>, int> crossings;
  const int kSteps = 400;
  for (int path = 0; path < 1500; ++path) {
    std::array<double, 5> p0, p1, u;
    for (int k = 0; k < 5; ++k) {
      p0[k] = k < 3 ? rad(rng) : dist(rng);
      p1[k] = k < 3 ? rad(rng) : dist(rng);
      u[k] = p1[k] - p0[k];
    }
    auto at = [&](double t) {
      std::array<double, 5> q;
      for (int k = 0; k < 5; ++k) q[k] = p0[k] + t * u[k];
      return q;
    };
    auto B = [&](double t) {
      const auto q = at(t);
      return ThreeCircleArea(q[0], q[1], q[2], q[3], q[4]);
    };
    auto Br = [&](double t) {
      const auto q = at(t);
      return ThreeCircleAreaBranch(q[0], q[1], q[2], q[3], q[4]);
    };
    const double L = ThreeLipschitz(u, 1.0);
    const double h = 1.0 / kSteps;
    for (int s = 0; s < kSteps; ++s) {
      const double t0 = s * h, t1 = (s + 1) * h;
      ASSERT_LE(std::abs(B(t1) - B(t0)), L * h + kRound) << "path " << path << " step " << s;
      const ThreeCircleBranch b0 = Br(t0);
      if (Br(t1) == b0) continue;
      double lo = t0, hi = t1;  // Br(lo) == b0, Br(hi) != b0
      for (int it = 0; it < 60 && hi - lo > 1e-14; ++it) {
        const double mid = 0.5 * (lo + hi);
        (Br(mid) == b0 ? lo : hi) = mid;
      }
      crossings[{std::min(b0, Br(hi)), std::max(b0, Br(hi))}]++;
      ASSERT_LE(std::abs(B(hi) - B(lo)), L * (hi - lo) + kRound)
          << "path " << path << " boundary " << int(b0) << " | " << int(Br(hi));
    }
  }
  // Every non-empty branch was approached and left through some boundary.
  std::set<ThreeCircleBranch> touched;
  for (const auto& kv : crossings) {
    touched.insert(kv.first.first);
    touched.insert(kv.first.second);
  }
  for (int b = int(ThreeCircleBranch::kEmpty); b <= int(ThreeCircleBranch::kMiddleCuts); ++b) {
    EXPECT_TRUE(touched.count(ThreeCircleBranch(b))) << "branch " << b << " never crossed";
  }
  // The eq. 18 boundary (d_2,13 = r2) in particular.
  EXPECT_GT((crossings[{ThreeCircleBranch::kMiddleFree, ThreeCircleBranch::kMiddleCuts}]), 0);
}

TEST(ThreeCircleArea, ContinuousAcrossTheMiddleCircleBoundaryEq18) {
  // r1 = r3 = 0.5, d12 = d23 = 0.4: the corner p13 is 0.3 from p2.
  for (double h : {1e-3, 1e-6, 1e-9}) {
    const double below = ThreeCircleArea(0.5, 0.3 - h, 0.5, 0.4, 0.4);
    const double above = ThreeCircleArea(0.5, 0.3 + h, 0.5, 0.4, 0.4);
    EXPECT_EQ(ThreeCircleAreaBranch(0.5, 0.3 - h, 0.5, 0.4, 0.4), ThreeCircleBranch::kMiddleCuts);
    EXPECT_EQ(ThreeCircleAreaBranch(0.5, 0.3 + h, 0.5, 0.4, 0.4), ThreeCircleBranch::kMiddleFree);
    EXPECT_LE(std::abs(above - below), 2 * kPi * 0.3 * 2 * h + kRound);
  }
}

TEST(ThreeCircleArea, JetDerivativeMatchesNumericDifference) {
  using J = ceres::Jet<double, 5>;
  const double cases[][5] = {{0.78, 0.357, 0.72, 0.6, 0.5},  // middle cuts
                             {0.75, 0.5, 0.7, 0.5, 0.45},    // middle free
                             {1.0, 0.3, 0.5, 0.2, 0.6}};     // covered
  for (const auto& p : cases) {
    const J b = ThreeCircleArea(J(p[0], 0), J(p[1], 1), J(p[2], 2), J(p[3], 3), J(p[4], 4));
    for (int k = 0; k < 5; ++k) {
      double pp[5], pm[5];
      std::copy(p, p + 5, pp);
      std::copy(p, p + 5, pm);
      const double h = 1e-6;
      pp[k] += h;
      pm[k] -= h;
      const double num = (ThreeCircleArea(pp[0], pp[1], pp[2], pp[3], pp[4]) -
                          ThreeCircleArea(pm[0], pm[1], pm[2], pm[3], pm[4])) /
                         (2 * h);
      EXPECT_NEAR(b.v[k], num, 1e-7) << "parameter " << k;
    }
  }
}

}  // namespace
}  // namespace pt
