// Midpoint triangulation of a point from rays (origins o_i, unit directions
// d_i, one frame): P = argmin_P sum_i |(I - d_i d_i^T)(P - o_i)|^2, i.e. the
// solution of A P = b with A = sum (I - d_i d_i^T), b = sum (I - d_i d_i^T) o_i.
// Used by the vision-only seed (solver/vision_seed.cc) and the keyframed
// solve's structure pass (solver/keyframes.cc TriangulateObservations).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace pt {

// The conditioning test of the normal matrix A: the rays are near parallel
// when its smallest eigenvalue is below min_eigen_ratio x max(largest_floor,
// largest eigenvalue). Each caller keeps its own (measured with it):
//   the vision seed: 1e-10 x max(1, largest) (its candidates passed a widest
//     ray angle test before);
//   the keyframed structure pass: 1e-6 x max(1e-300, largest).
struct MidpointConditioning {
  double min_eigen_ratio = 1e-6;
  double largest_floor = 1e-300;
};

// P (midpoint above); false when the rays are near parallel (conditioning)
// or P is not finite (*P is then unspecified). At least two rays are the
// caller's to check.
bool TriangulateMidpoint(const std::vector<Eigen::Vector3d>& o,
                         const std::vector<Eigen::Vector3d>& d, const MidpointConditioning& cond,
                         Eigen::Vector3d* P);

// True if P lies in front of every ray: (P - o_i) . d_i > 0.
bool InFrontOfRays(const std::vector<Eigen::Vector3d>& o, const std::vector<Eigen::Vector3d>& d,
                   const Eigen::Vector3d& P);

}  // namespace pt
