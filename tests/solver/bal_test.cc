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
#include "eval/bal.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

namespace pt::eval {
namespace {

BalProblem Load(const std::string& name) {
  auto b = LoadBal(std::string(PT_SHARED_DIR) + "/reference/data/bal/" + name);
  EXPECT_TRUE(b.ok()) << b.error();
  return b.ok() ? std::move(b.value()) : BalProblem();
}

// Builds the problem, returns initial and final cost (LM, SPARSE_SCHUR, a
// fixed number of iterations: tight tolerances).
void Solve(BalProblem* b, int max_iterations, double* initial, ceres::Solver::Summary* summary) {
  BalSolveOptions o;
  o.max_iterations = max_iterations;
  o.tight_tolerances = true;
  SolveBal(b, o, initial, summary);
}

TEST(Bal, Dubrovnik3x7ReachesPublishedCost) {
  BalProblem b = Load("dubrovnik-3-7-pre.txt");
  ASSERT_EQ(b.nc, 3);
  ASSERT_EQ(b.np, 7);
  ASSERT_EQ(b.no, 19);
  double initial = 0;
  ceres::Solver::Summary summary;
  Solve(&b, 200, &initial, &summary);
  EXPECT_NEAR(initial, 2764.22, 0.01);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
  EXPECT_LE(summary.final_cost, 0.0199833 + 1e-5) << summary.BriefReport();
  std::cerr << summary.BriefReport() << "\n";
}

TEST(Bal, Ladybug49ReachesPublishedCost) {
  BalProblem b = Load("problem-49-7776-pre.txt");
  ASSERT_EQ(b.nc, 49);
  ASSERT_EQ(b.np, 7776);
  ASSERT_EQ(b.no, 31843);
  double initial = 0;
  ceres::Solver::Summary summary;
  Solve(&b, 30, &initial, &summary);
  EXPECT_NEAR(initial, 850912.46, 0.01);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
  EXPECT_LE(summary.final_cost, 1.3409e4) << summary.BriefReport();
  std::cerr << summary.BriefReport() << "\n";
}

// The reader's errors name the file: a missing one, a bad header, an index
// out of range, too few parameters.
TEST(Bal, BadFilesAreErrorsNamingThem) {
  const std::string dir = std::string(PT_BINARY_DIR) + "/test_scratch";
  std::filesystem::create_directories(dir);
  const std::pair<const char*, const char*> cases[] = {
      {"bal_header.txt", "3 x 19\n"},
      {"bal_index.txt", "1 1 1\n0 5 1.0 2.0\n"},
      {"bal_short.txt", "1 1 1\n0 0 1.0 2.0\n1 2 3\n"}};
  for (const auto& [name, text] : cases) {
    const std::string path = dir + "/" + name;
    std::ofstream(path) << text;
    auto b = LoadBal(path);
    ASSERT_FALSE(b.ok()) << name;
    EXPECT_NE(b.error().find(path), std::string::npos) << b.error();
  }
  auto missing = LoadBal(dir + "/no_such_bal.txt");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("no_such_bal.txt"), std::string::npos) << missing.error();
}

}  // namespace
}  // namespace pt::eval
