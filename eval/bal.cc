// LoadBal, SolveBal (bal.h).
#include "eval/bal.h"

#include <fstream>
#include <memory>

namespace pt::eval {

Result<BalProblem> LoadBal(const std::string& path) {
  using R = Result<BalProblem>;
  std::ifstream f(path);
  if (!f.good()) return R::Fail(path + ": cannot open");
  BalProblem b;
  f >> b.nc >> b.np >> b.no;
  if (f.fail() || b.nc <= 0 || b.np <= 0 || b.no <= 0 || b.no > 100000000 || b.nc > 10000000 ||
      b.np > 100000000) {
    return R::Fail(path + ": header is not three positive counts (cameras points observations)");
  }
  b.ci.resize(b.no);
  b.pi.resize(b.no);
  b.uv.resize(2 * size_t(b.no));
  for (int i = 0; i < b.no; ++i) {
    f >> b.ci[i] >> b.pi[i] >> b.uv[2 * i] >> b.uv[2 * i + 1];
    if (f.fail() || b.ci[i] < 0 || b.ci[i] >= b.nc || b.pi[i] < 0 || b.pi[i] >= b.np) {
      return R::Fail(path + ": observation " + std::to_string(i) +
                     " is not 'camera point u v' with indices in range");
    }
  }
  b.cams.resize(9 * size_t(b.nc));
  b.pts.resize(3 * size_t(b.np));
  for (double& c : b.cams) f >> c;
  for (double& p : b.pts) f >> p;
  if (f.fail()) return R::Fail(path + ": fewer camera or point parameters than the header says");
  return b;
}

void SolveBal(BalProblem* b, const BalSolveOptions& options, double* initial,
              ceres::Solver::Summary* summary) {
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
  opt.num_threads = options.num_threads;
  opt.max_num_iterations = options.max_iterations;
  if (options.tight_tolerances) {
    opt.function_tolerance = 1e-12;
    opt.gradient_tolerance = 1e-14;
    opt.parameter_tolerance = 1e-12;
  }
  ceres::Solve(opt, &problem, summary);
}

}  // namespace pt::eval
