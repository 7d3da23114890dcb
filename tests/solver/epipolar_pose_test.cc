// RefineEpipolarPose (solver/epipolar_pose.h) against the Ceres problem it
// replaces (EpipolarCost, Huber 3, t on SphereManifold<3>, DENSE_QR, 30
// iterations: the former per-pair solve of visual_rotations.cc, kept here as
// the reference) on synthetic frame pairs: noise 0.3 px at f = 1500 px, 2 %
// of the bearings replaced by outliers, baselines of 2 mm, 2 cm and 20 cm
// to points at 1-10 m, the start 0.5 deg off. Both must reach the same
// minimum: ours at least as low a cost, the rotations within the pose's
// noise level of each other.
#include "solver/epipolar_pose.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "ceres/ceres.h"
#include "lie/so3.h"
#include "solver/init_rays.h"

namespace pt {
namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

struct Pair {
  std::vector<Vec3> a, b;
  Mat3 R_true, R0;
  Vec3 t_true;
};

Vec3 Noisy(const Vec3& d, double sigma, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, sigma);
  return (d + Vec3(n(rng), n(rng), n(rng)) - d * d.dot(Vec3(n(rng), n(rng), n(rng)))).normalized();
}

Pair MakePair(int seed, double baseline_m) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Pair p;
  p.R_true = SO3d::exp(Vec3(0.02 * u(rng), 0.05 * u(rng), 0.03 * u(rng))).matrix();
  p.t_true = Vec3(u(rng), 0.3 * u(rng), 0.2 * u(rng)).normalized() * baseline_m;
  const double sigma = 0.3 / 1500.0;
  for (int m = 0; m < 300; ++m) {
    const Vec3 X_a(2.0 * u(rng), 1.2 * u(rng), 5.5 + 4.5 * u(rng));  // frame a, 1-10 m
    // Frame b = R_true^T (X_a - t): a's point seen from b.
    const Vec3 X_b = p.R_true.transpose() * (X_a - p.t_true);
    p.a.push_back(Noisy(X_a.normalized(), sigma, rng));
    Vec3 db = Noisy(X_b.normalized(), sigma, rng);
    if (m % 50 == 7) db = Vec3(u(rng), u(rng), 3.0).normalized();  // outlier
    p.b.push_back(db);
  }
  p.R0 = p.R_true * SO3d::exp(Vec3(0.005, -0.006, 0.004)).matrix();  // ~0.5 deg off
  return p;
}

// The former per-pair Ceres solve.
void CeresReference(const Pair& p, double weight, Vec3* phi, Vec3* t, double* cost) {
  ceres::Problem::Options popt;
  popt.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(popt);
  for (size_t m = 0; m < p.a.size(); ++m) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<EpipolarCost, 1, 3, 3>(
                                 new EpipolarCost{p.R0, p.a[m], p.b[m], weight}),
                             new ceres::HuberLoss(3.0), phi->data(), t->data());
  }
  problem.SetManifold(t->data(), new ceres::SphereManifold<3>);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 30;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable());
  *cost = summary.final_cost;
}

double AngleDeg(const Mat3& R) { return SO3d::FromMatrix(R).log().norm() * 180.0 / M_PI; }

TEST(RefineEpipolarPose, ReachesTheMinimumCeresReaches) {
  const double weight = 1500.0 / 0.3;
  for (double baseline : {0.002, 0.02, 0.2}) {
    for (int seed = 1; seed <= 5; ++seed) {
      SCOPED_TRACE("baseline " + std::to_string(baseline) + " m, seed " + std::to_string(seed));
      const Pair p = MakePair(seed, baseline);
      // The start of visual_rotations.cc: phi 0, t a unit vector (here off
      // the truth by a rotation, to give the solver work).
      const Vec3 t0 = (p.t_true.normalized() + Vec3(0.1, -0.1, 0.05)).normalized();
      Vec3 phi_c = Vec3::Zero(), t_c = t0, phi_o = Vec3::Zero(), t_o = t0;
      double cost_c = 0;
      CeresReference(p, weight, &phi_c, &t_c, &cost_c);
      const std::vector<double> w(p.a.size(), weight);
      const EpipolarPoseSummary s = RefineEpipolarPose(p.R0, p.a, p.b, w, &phi_o, &t_o);
      ASSERT_TRUE(s.usable);
      EXPECT_LE(s.iterations, 30);
      EXPECT_NEAR(t_o.norm(), 1.0, 1e-12);
      EXPECT_LE(s.final_cost, s.initial_cost);
      // At least as far down as Ceres (which stops at its function
      // tolerance, here up to 2 % higher at the 2 mm baseline's flat valley).
      EXPECT_LE(s.final_cost, cost_c * (1 + 1e-6) + 1e-9);
      const Mat3 R_c = p.R0 * SO3d::exp(phi_c).matrix();
      const Mat3 R_o = p.R0 * SO3d::exp(phi_o).matrix();
      const double err_o = AngleDeg(p.R_true.transpose() * R_o);
      const double err_c = AngleDeg(p.R_true.transpose() * R_c);
      std::cerr << "baseline " << baseline << " m, seed " << seed << ": rotation error " << err_o
                << " deg (Ceres " << err_c << "), apart " << AngleDeg(R_c.transpose() * R_o)
                << " deg, cost " << s.final_cost << " (Ceres " << cost_c << "), "
                << s.iterations << " iterations\n";
      // The same minimum: the two rotations within the pose's own noise
      // level (0.3 px / 1500 px / sqrt(300) = 6.6e-4 deg per axis, 3x for
      // the baseline's share: 2e-3 deg), and never further from the truth
      // by more than that. (The distance to the truth itself, 0.01-0.3 deg
      // here, is the problem's: the rotation-baseline coupling at short
      // baselines and the outliers' pull through the Huber loss; both
      // solvers share it.)
      EXPECT_LT(AngleDeg(R_c.transpose() * R_o), 2e-3);
      EXPECT_LT(err_o, err_c + 2e-3);
    }
  }
}

TEST(RefineEpipolarPose, MismatchedSizesThrow) {
  Vec3 phi = Vec3::Zero(), t = Vec3::UnitX();
  EXPECT_THROW(RefineEpipolarPose(Mat3::Identity(), {Vec3::UnitZ()}, {}, {}, &phi, &t),
               std::invalid_argument);
  EXPECT_THROW(RefineEpipolarPose(Mat3::Identity(), {Vec3::UnitZ()}, {Vec3::UnitZ()}, {1.0, 2.0},
                                  &phi, &t),
               std::invalid_argument);
}

}  // namespace
}  // namespace pt
