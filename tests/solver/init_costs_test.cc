// The init's hand-written Jacobians (solver/init_costs.h InitRayCostAnalytic,
// InitRayRotCostAnalytic) against autodiff of the same templated residuals
// (InitRayCost, InitRayRotCost): random
// geometries (rotations, pupil offsets of a few mm, points at 0.3-300 m,
// inverse depth 0 included), residuals equal to 1e-12 relative, Jacobians
// to 1e-9 relative of their largest entry.
#include "solver/init_costs.h"

#include <gtest/gtest.h>

#include <random>

namespace pt {
namespace {

using Vec3 = Eigen::Vector3d;

// A random frame pair's rotations and ray geometry: rotations up to ~1.7
// rad, rays within ~17 deg of the axis, pupil offsets of a few mm, weights
// 1000-7000 (f_px / sigma_px).
void RandomPair(std::mt19937& rng, Eigen::Matrix3d* R_f, Eigen::Matrix3d* R_k, RayGeometry* g) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  *R_f = SO3d::exp(Vec3(u(rng), u(rng), u(rng))).matrix();
  *R_k = SO3d::exp(Vec3(u(rng), u(rng), u(rng))).matrix();
  g->d_Bf = Vec3(0.3 * u(rng), 0.2 * u(rng), 1.0).normalized();
  g->d_Bk = Vec3(0.3 * u(rng), 0.2 * u(rng), 1.0).normalized();
  g->o_Bf = 0.005 * Vec3(u(rng), u(rng), u(rng));
  g->o_Bk = 0.005 * Vec3(u(rng), u(rng), u(rng));
  g->weight = 1000.0 + 3000.0 * (u(rng) + 1.0);
}

TEST(InitRayCostAnalytic, MatchesAutodiff) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    InitRayCost c;
    RandomPair(rng, &c.R_f, &c.R_k, &c.g);
    // Depth 0.3-300 m, and rho = 0 (a point at infinity) every tenth trial.
    const double depth = 0.3 * std::pow(10.0, 1.5 * (u(rng) + 1.0));
    double rho = trial % 10 == 0 ? 0.0 : 1.0 / depth;
    Vec3 p_f(u(rng), u(rng), u(rng)), p_k(u(rng), u(rng), u(rng));
    const double* x[3] = {&rho, p_f.data(), p_k.data()};
    double r_a[3], r_b[3];
    double Ja0[3], Ja1[9], Ja2[9], Jb0[3], Jb1[9], Jb2[9];
    double* Ja[3] = {Ja0, Ja1, Ja2};
    double* Jb[3] = {Jb0, Jb1, Jb2};
    const InitRayCostAnalytic analytic(c);
    ceres::AutoDiffCostFunction<InitRayCost, 3, 1, 3, 3> autodiff(new InitRayCost(c));
    ASSERT_TRUE(analytic.Evaluate(x, r_a, Ja));
    ASSERT_TRUE(autodiff.Evaluate(x, r_b, Jb));
    double scale = 0;
    for (int i = 0; i < 3; ++i) scale = std::max(scale, std::abs(Jb0[i]));
    for (int i = 0; i < 9; ++i) scale = std::max({scale, std::abs(Jb1[i]), std::abs(Jb2[i])});
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(r_a[i], r_b[i], 1e-12 * std::max(1.0, std::abs(r_b[i]))) << trial;
      EXPECT_NEAR(Ja0[i], Jb0[i], 1e-9 * scale) << trial << " rho " << i;
    }
    for (int i = 0; i < 9; ++i) {
      EXPECT_NEAR(Ja1[i], Jb1[i], 1e-9 * scale) << trial << " p_f " << i;
      EXPECT_NEAR(Ja2[i], Jb2[i], 1e-9 * scale) << trial << " p_k " << i;
    }
    // Residual only (no Jacobians asked) and a null block: the same residual.
    double r_c[3];
    ASSERT_TRUE(analytic.Evaluate(x, r_c, nullptr));
    double* Jpart[3] = {nullptr, Ja1, nullptr};
    ASSERT_TRUE(analytic.Evaluate(x, r_c, Jpart));
    for (int i = 0; i < 3; ++i) EXPECT_EQ(r_c[i], r_a[i]);
  }
}

// The vision-only stage A's cost (free rotation corrections phi, at
// |phi| up to ~0.6 rad and 0) the same way.
TEST(InitRayRotCostAnalytic, MatchesAutodiff) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    InitRayRotCost c;
    RandomPair(rng, &c.R_f, &c.R_k, &c.g);
    const double depth = 0.3 * std::pow(10.0, 1.5 * (u(rng) + 1.0));
    double rho = trial % 10 == 0 ? 0.0 : 1.0 / depth;
    Vec3 p_f(u(rng), u(rng), u(rng)), p_k(u(rng), u(rng), u(rng));
    const double ph = trial % 7 == 0 ? 0.0 : 0.35;
    Vec3 phi_f = ph * Vec3(u(rng), u(rng), u(rng)), phi_k = ph * Vec3(u(rng), u(rng), u(rng));
    const double* x[5] = {&rho, p_f.data(), p_k.data(), phi_f.data(), phi_k.data()};
    double r_a[3], r_b[3];
    double Ja0[3], Ja1[9], Ja2[9], Ja3[9], Ja4[9], Jb0[3], Jb1[9], Jb2[9], Jb3[9], Jb4[9];
    double* Ja[5] = {Ja0, Ja1, Ja2, Ja3, Ja4};
    double* Jb[5] = {Jb0, Jb1, Jb2, Jb3, Jb4};
    const InitRayRotCostAnalytic analytic(c);
    ceres::AutoDiffCostFunction<InitRayRotCost, 3, 1, 3, 3, 3, 3> autodiff(new InitRayRotCost(c));
    ASSERT_TRUE(analytic.Evaluate(x, r_a, Ja));
    ASSERT_TRUE(autodiff.Evaluate(x, r_b, Jb));
    double scale = 0;
    for (int i = 0; i < 3; ++i) scale = std::max(scale, std::abs(Jb0[i]));
    for (const double* Jm : {Jb1, Jb2, Jb3, Jb4}) {
      for (int i = 0; i < 9; ++i) scale = std::max(scale, std::abs(Jm[i]));
    }
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(r_a[i], r_b[i], 1e-12 * std::max(1.0, std::abs(r_b[i]))) << trial;
      EXPECT_NEAR(Ja0[i], Jb0[i], 1e-9 * scale) << trial << " rho " << i;
    }
    for (int i = 0; i < 9; ++i) {
      EXPECT_NEAR(Ja1[i], Jb1[i], 1e-9 * scale) << trial << " p_f " << i;
      EXPECT_NEAR(Ja2[i], Jb2[i], 1e-9 * scale) << trial << " p_k " << i;
      EXPECT_NEAR(Ja3[i], Jb3[i], 1e-9 * scale) << trial << " phi_f " << i;
      EXPECT_NEAR(Ja4[i], Jb4[i], 1e-9 * scale) << trial << " phi_k " << i;
    }
    double r_c[3];
    ASSERT_TRUE(analytic.Evaluate(x, r_c, nullptr));
    for (int i = 0; i < 3; ++i) EXPECT_EQ(r_c[i], r_a[i]);
  }
}

}  // namespace
}  // namespace pt
