#include "solver/triangulate.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>

namespace pt {

bool TriangulateMidpoint(const std::vector<Eigen::Vector3d>& o,
                         const std::vector<Eigen::Vector3d>& d, const MidpointConditioning& cond,
                         Eigen::Vector3d* P) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < o.size(); ++i) {
    const Eigen::Matrix3d Q = Eigen::Matrix3d::Identity() - d[i] * d[i].transpose();
    A += Q;
    b += Q * o[i];
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(A);
  if (es.eigenvalues()[0] <
      cond.min_eigen_ratio * std::max(cond.largest_floor, es.eigenvalues()[2])) {
    return false;
  }
  *P = A.ldlt().solve(b);
  return P->allFinite();
}

bool InFrontOfRays(const std::vector<Eigen::Vector3d>& o, const std::vector<Eigen::Vector3d>& d,
                   const Eigen::Vector3d& P) {
  for (size_t i = 0; i < o.size(); ++i) {
    if ((P - o[i]).dot(d[i]) <= 0) return false;
  }
  return true;
}

}  // namespace pt
