// Ceres plumbing check on a published Bundle Adjustment in the Large problem
// (../shared/reference/data/README.md): dubrovnik-3-7-pre.txt, 3 cameras, 7
// points, 19 observations, all 9 camera parameters free, Levenberg-Marquardt,
// no robust loss. Published final cost 1/2 sum |r|^2 = 0.0199833 (GTSAM
// testGeneralSFMFactorB, tol 1e-5); initial cost 2764.22 (re-checked there).
// The problem has 38 residuals and 48 unknowns (41 after the 7-dof gauge):
// it is underdetermined, a zero cost is reachable, and GTSAM's figure is
// where its LM stopped (default relative / absolute error tolerances 1e-5),
// not a minimum. So the check is: the same initial cost (the model and the
// reader agree with the reference), and a final cost at or below the
// published one (Ceres converges at least as far).
// problem-49-7776-pre.txt (49 cameras, 31843 observations): initial cost
// 850912.46 (re-checked in the README); scipy's trf reached 1.3409e+04 after
// 12 iterations (not converged); Ceres must reach at least that.
// Same solver settings as the solve: SPARSE_SCHUR (or DENSE_SCHUR),
// points in elimination group 0.
#include <gtest/gtest.h>

#include <fstream>
#include <memory>
#include <vector>

#include "ceres/ceres.h"
#include "ceres/rotation.h"

namespace {

// Snavely's BAL camera: P = R(aa) X + t, p = -P.xy / P.z,
// uv = f (1 + k1 |p|^2 + k2 |p|^4) p. Camera block [aa(3), t(3), f, k1, k2].
struct SnavelyReprojection {
  double u, v;
  template <typename T>
  bool operator()(const T* cam, const T* X, T* r) const {
    T P[3];
    ceres::AngleAxisRotatePoint(cam, X, P);
    for (int i = 0; i < 3; ++i) P[i] += cam[3 + i];
    const T x = -P[0] / P[2], y = -P[1] / P[2];
    const T r2 = x * x + y * y;
    const T d = T(1) + r2 * (cam[7] + cam[8] * r2);
    r[0] = cam[6] * d * x - T(u);
    r[1] = cam[6] * d * y - T(v);
    return true;
  }
};

struct BalProblem {
  int nc = 0, np = 0, no = 0;
  std::vector<int> ci, pi;
  std::vector<double> uv, cams, pts;
};

bool LoadBal(const std::string& name, BalProblem* b) {
  std::ifstream f(std::string(PT_SHARED_DIR) + "/reference/data/bal/" + name);
  if (!f.good()) return false;
  f >> b->nc >> b->np >> b->no;
  b->ci.resize(b->no);
  b->pi.resize(b->no);
  b->uv.resize(2 * b->no);
  for (int i = 0; i < b->no; ++i) f >> b->ci[i] >> b->pi[i] >> b->uv[2 * i] >> b->uv[2 * i + 1];
  b->cams.resize(9 * b->nc);
  b->pts.resize(3 * b->np);
  for (double& c : b->cams) f >> c;
  for (double& p : b->pts) f >> p;
  return !f.fail();
}

// Builds the problem, returns initial and final cost (LM, SPARSE_SCHUR).
void SolveBal(BalProblem* b, int max_iterations, double* initial, ceres::Solver::Summary* summary) {
  ceres::Problem problem;
  for (int i = 0; i < b->no; ++i) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<SnavelyReprojection, 2, 9, 3>(
                                 new SnavelyReprojection{b->uv[2 * i], b->uv[2 * i + 1]}),
                             nullptr, &b->cams[9 * b->ci[i]], &b->pts[3 * b->pi[i]]);
  }
  problem.Evaluate(ceres::Problem::EvaluateOptions(), initial, nullptr, nullptr, nullptr);
  ceres::Solver::Options opt;
  opt.linear_solver_type = ceres::SPARSE_SCHUR;
  if (!ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) &&
      !ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
    opt.linear_solver_type = ceres::DENSE_SCHUR;
  }
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (int j = 0; j < b->np; ++j) ordering->AddElementToGroup(&b->pts[3 * j], 0);
  for (int c = 0; c < b->nc; ++c) ordering->AddElementToGroup(&b->cams[9 * c], 1);
  opt.linear_solver_ordering = ordering;
  opt.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  opt.num_threads = 2;
  opt.max_num_iterations = max_iterations;
  opt.function_tolerance = 1e-12;
  opt.gradient_tolerance = 1e-14;
  opt.parameter_tolerance = 1e-12;
  ceres::Solve(opt, &problem, summary);
}

TEST(Bal, Dubrovnik3x7ReachesPublishedCost) {
  BalProblem b;
  ASSERT_TRUE(LoadBal("dubrovnik-3-7-pre.txt", &b));
  ASSERT_EQ(b.nc, 3);
  ASSERT_EQ(b.np, 7);
  ASSERT_EQ(b.no, 19);
  double initial = 0;
  ceres::Solver::Summary summary;
  SolveBal(&b, 200, &initial, &summary);
  EXPECT_NEAR(initial, 2764.22, 0.01);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
  EXPECT_LE(summary.final_cost, 0.0199833 + 1e-5) << summary.BriefReport();
  std::cerr << summary.BriefReport() << "\n";
}

TEST(Bal, Ladybug49ReachesPublishedCost) {
  BalProblem b;
  ASSERT_TRUE(LoadBal("problem-49-7776-pre.txt", &b));
  ASSERT_EQ(b.nc, 49);
  ASSERT_EQ(b.np, 7776);
  ASSERT_EQ(b.no, 31843);
  double initial = 0;
  ceres::Solver::Summary summary;
  SolveBal(&b, 30, &initial, &summary);
  EXPECT_NEAR(initial, 850912.46, 0.01);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
  EXPECT_LE(summary.final_cost, 1.3409e4) << summary.BriefReport();
  std::cerr << summary.BriefReport() << "\n";
}

}  // namespace
