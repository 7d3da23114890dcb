// Bundle Adjustment in the Large (Agarwal et al. 2010,
// grail.cs.washington.edu/projects/bal): the published problems the solve is
// measured against (../shared/reference/data/README.md): the Ceres plumbing
// check (tests/solver/bal_test.cc) and the engine's own cost per
// observation, the yardstick of the solve's speed (issue 17,
// bench/solve_bench.cc).
#pragma once

#include <string>
#include <vector>

#include "ceres/ceres.h"
#include "ceres/rotation.h"
#include "core/result.h"

namespace pt::eval {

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

// A BAL problem file: "nc np no", then no lines "camera point u v", then
// 9 nc camera parameters and 3 np point coordinates, whitespace-separated.
struct BalProblem {
  int nc = 0, np = 0, no = 0;
  std::vector<int> ci, pi;
  std::vector<double> uv, cams, pts;
};

// Reads `path`; errors name the file (and the count it failed at).
Result<BalProblem> LoadBal(const std::string& path);

struct BalSolveOptions {
  int max_iterations = 50;
  int num_threads = 2;
  // Tight tolerances make the run a fixed number of iterations of the
  // engine (the plumbing check); Ceres' defaults stop at convergence.
  bool tight_tolerances = false;
};

// Solves `b` in place: autodiff SnavelyReprojection, no loss, Levenberg-
// Marquardt, SPARSE_SCHUR (DENSE_SCHUR without a sparse library), points in
// elimination group 0, as the solve sets up its own problems. *initial: the
// cost before.
void SolveBal(BalProblem* b, const BalSolveOptions& options, double* initial,
              ceres::Solver::Summary* summary);

}  // namespace pt::eval
