#include "solver/init_rays.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <stdexcept>

#include "core/frames.h"
#include "solver/residuals.h"

namespace pt {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

Rays BodyRays(const SolverInput& in) {
  Rays r;
  const size_t no = in.observations.size();
  const int nl = int(in.track_ids.size());
  r.d_B.assign(no, Vec3::Zero());
  r.o_B.assign(no, Vec3::Zero());
  r.ok.assign(no, false);
  r.first_obs.assign(nl, -1);
  r.last_obs.assign(nl, -1);
  for (size_t i = 0; i < no; ++i) {
    const Observation& o = in.observations[i];
    const CameraRay ray = in.cameras[o.frame_index].RayFromPixel(o.uv);
    if (!ray.direction_C.allFinite() || !ray.origin_C.allFinite()) continue;
    const SE3d& T_B_C = in.frames[o.frame_index].T_B_C;
    r.d_B[i] = (T_B_C.so3() * ray.direction_C).normalized();
    r.o_B[i] = T_B_C * ray.origin_C;
    r.ok[i] = true;
    const int j = o.landmark_index;
    if (r.first_obs[j] < 0 || o.frame_index < in.observations[r.first_obs[j]].frame_index) {
      r.first_obs[j] = int(i);
    }
    if (r.last_obs[j] < 0 || o.frame_index > in.observations[r.last_obs[j]].frame_index) {
      r.last_obs[j] = int(i);
    }
  }
  return r;
}

std::vector<std::pair<int, int>> CommonObservations(const SolverInput& in,
                                                    const std::vector<std::vector<int>>& of, int a,
                                                    int b) {
  std::vector<std::pair<int, int>> c;
  const auto& A = of[a];
  const auto& B = of[b];
  size_t i = 0, j = 0;
  while (i < A.size() && j < B.size()) {
    const int la = in.observations[A[i]].landmark_index;
    const int lb = in.observations[B[j]].landmark_index;
    if (la < lb) {
      ++i;
    } else if (lb < la) {
      ++j;
    } else {
      c.push_back({A[i], B[j]});
      ++i;
      ++j;
    }
  }
  return c;
}

Eigen::Matrix3d WahbaRotation(const std::vector<Eigen::Vector3d>& a,
                              const std::vector<Eigen::Vector3d>& b, const std::vector<double>& w) {
  if (a.size() != b.size() || (!w.empty() && w.size() != a.size())) {
    throw std::invalid_argument("WahbaRotation: sizes differ");
  }
  Mat3 M = Mat3::Zero();
  for (size_t i = 0; i < a.size(); ++i) M += (w.empty() ? 1.0 : w[i]) * a[i] * b[i].transpose();
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Mat3 U = svd.matrixU(), V = svd.matrixV();
  Mat3 D = Mat3::Identity();
  D(2, 2) = (U * V.transpose()).determinant() < 0 ? -1.0 : 1.0;
  return U * D * V.transpose();
}

ceres::Solver::Options SchurOptions(const SolveOptions& options, int max_iterations) {
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::SPARSE_SCHUR;
  if (!ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) &&
      !ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
    o.linear_solver_type = ceres::DENSE_SCHUR;
  }
  o.num_threads = std::max(1, options.ceres_threads);
  o.max_num_iterations = max_iterations;
  o.function_tolerance = 1e-7;
  o.logging_type = ceres::SILENT;
  return o;
}

Vec3 LinearBaseline(const Mat3& R0, const std::vector<Vec3>& da, const std::vector<Vec3>& db) {
  const size_t n = da.size();
  Mat3 M = Mat3::Zero();
  for (size_t m = 0; m < n; ++m) {
    const Vec3 q = da[m].cross(R0 * db[m]);
    if (q.norm() > 1e-12) M += q.normalized() * q.normalized().transpose();
  }
  Eigen::SelfAdjointEigenSolver<Mat3> es(M);
  return es.eigenvectors().col(0);
}

}  // namespace pt
