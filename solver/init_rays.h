// What the initialisation's stages share (solver/vi_init.h, vision_seed.h,
// visual_rotations.h): the body-frame rays of the observations, the tracks
// two frames have in common, the epipolar residual of a frame pair, Wahba's
// rotation, and the Ceres options of their Schur problems.
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "ceres/ceres.h"
#include "solver/options.h"
#include "solver/shot_input.h"

namespace pt {

// Inverse depths are kept above 1e-4 1/m (points within 10 km).
constexpr double kMinRho = 1e-4;

// Body-frame rays of all observations and the first observation of every
// landmark (lowest frame).
struct Rays {
  std::vector<Eigen::Vector3d> d_B, o_B;
  std::vector<bool> ok;
  std::vector<int> first_obs, last_obs;
};

Rays BodyRays(const SolverInput& in);

// The observations (index in frame a's list, index in frame b's) of the
// landmarks seen in both frames a and b; of[k]: frame k's observation
// indices in ascending landmark order (a merge of the two lists).
std::vector<std::pair<int, int>> CommonObservations(const SolverInput& in,
                                                    const std::vector<std::vector<int>>& of, int a,
                                                    int b);

// Rotation R maximising sum_i w_i a_i . (R b_i) (Wahba's problem, unit vectors
// a_i, b_i; Kabsch: SVD of M = sum w_i a_i b_i^T = U S V^T, R = U diag(1, 1,
// det(U V^T)) V^T). Throws std::invalid_argument if the sizes differ.
Eigen::Matrix3d WahbaRotation(const std::vector<Eigen::Vector3d>& a,
                              const std::vector<Eigen::Vector3d>& b,
                              const std::vector<double>& w = {});

// Epipolar residual of a frame pair (central approximation: the pupil-shift
// ray origins, < 1 mm, are left to the bundle adjustment). Bearings d_a,
// d_b in their body frames, R = R0 Exp(phi) the rotation b -> a, t the unit
// direction of the baseline in a:
//   e = d_a . (t x R d_b)   (coplanarity of d_a, R d_b and t),
//   r = weight * e / sqrt((|t x d_a|^2 + |t x R d_b|^2) / 2),
// approximately the angle (rad, times weight) by which the two rays miss a
// common epipolar plane; the normalisation keeps points far from the epipole
// from dominating. Blocks: phi (3), t (3, on the unit sphere).
template <typename T>
T EpipolarResidual(const Eigen::Matrix<T, 3, 3>& R, const Eigen::Matrix<T, 3, 1>& t,
                   const Eigen::Vector3d& d_a, const Eigen::Vector3d& d_b) {
  using V = Eigen::Matrix<T, 3, 1>;
  const V a = d_a.cast<T>();
  const V b = R * d_b.cast<T>();
  const T e = a.dot(t.cross(b));
  const T s = T(0.5) * (t.cross(a).squaredNorm() + t.cross(b).squaredNorm());
  return e / ceres::sqrt(s + T(1e-12));
}

struct EpipolarCost {
  Eigen::Matrix3d R0;
  Eigen::Vector3d d_a, d_b;
  double weight;
  template <typename T>
  bool operator()(const T* phi, const T* t, T* r) const {
    using V = Eigen::Matrix<T, 3, 1>;
    const Eigen::Matrix<T, 3, 3> R = R0.cast<T>() * SO3<T>::exp(V(phi[0], phi[1], phi[2])).matrix();
    r[0] = T(weight) * EpipolarResidual<T>(R, V(t[0], t[1], t[2]), d_a, d_b);
    return true;
  }
};

// The linear baseline direction of a frame pair for the rotation R0 (b -> a,
// bearings d_a, d_b): the t minimising sum ((d_a x R0 d_b)^ . t)^2 over the
// normalised cross products (those of norm <= 1e-12 left out), i.e. the
// eigenvector of the smallest eigenvalue of sum q q^T; unit, sign arbitrary.
Eigen::Vector3d LinearBaseline(const Eigen::Matrix3d& R0, const std::vector<Eigen::Vector3d>& da,
                               const std::vector<Eigen::Vector3d>& db);

// The refinement of a pair's pose on these residuals: solver/epipolar_pose.h.

// Ceres options of the init's Schur-complement problems (stage A, stage C,
// the seed's adjustment): sparse Schur when a sparse library is there, the
// iteration limit given, function tolerance 1e-7, options.ceres_threads.
ceres::Solver::Options SchurOptions(const SolveOptions& options, int max_iterations);

}  // namespace pt
