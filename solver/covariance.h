// Marginal covariance of a solved bundle adjustment, landmarks eliminated,
// computed so that it is deterministic and stable for weakly determined
// directions (issue 12; docs/solver.md "Covariance: stability and weak
// directions").
//
// With J the Jacobian at the solution (robust loss applied: Ceres'
// corrected, tangent-space Jacobian), split into the columns of the "other"
// blocks (poses, velocities, biases, td, ...) and of the landmarks, the
// information is H = J^T J and the marginal information of the others is the
// Schur complement
//
//   S = sum_rows J_o^T J_o - sum_j B_j C_j^-1 B_j^T,
//   C_j = J_pj^T J_pj,  B_j = J_oj^T J_pj   (rows of landmark j only).
//
// Landmark elimination in square-root form. With the thin SVD of landmark
// j's own columns J_pj = U_j Sigma_j V_j^T (m_j x 3), B_j C_j^-1 B_j^T =
// W_j^T W_j with W_j = U_j^T J_oj (3 x k_j): the orthogonal projection of the
// landmark's rows onto the span of its own columns (the nullspace projection
// of MSCKF / square-root marginalisation, Demmel et al. 2021). The usual
// form inverts C_j, whose condition is the square of J_pj's: on a nodal pan
// the depth of a far point is determined 1e-6 as well as its direction, C_j^-1
// has a relative error of ~1e-4 in that direction and S came out with
// negative eigenvalues (-1.7e6 against a largest of 2.4e11; seed 1 of
// nodal_pan). U_j is accurate to eps * sigma_max / sigma_min.
//   A landmark whose smallest singular value is below landmark_rank_tol of
// its largest has a direction the data do not determine (a point seen along
// one ray): it is left out of the marginal (neither its information nor its
// elimination; conservative) and counted in landmarks_left_out.
//
// Factorisation. S is equilibrated, S' = D S D with D = diag(S)^-1/2 (unit
// diagonal: td in s, biases in m/s^2 and positions in m no longer spread the
// pivots over 12 orders of magnitude), and factored by a sparse LDL^T (AMD).
// S' is positive definite when every pivot exceeds pivot_tol (1e-12 of the
// unit diagonal); then Cov = D S'^-1 D on the wanted columns. Otherwise a
// dense eigen-decomposition of S' (up to max_dense_unknowns): eigenvalues
// below null_tol x the largest span the undetermined subspace N; a wanted
// scalar whose unit vector has more than undetermined_tol of its squared
// length in N is reported not determined (undetermined[c]); the rest of the
// covariance is the pseudo-inverse on the determined subspace.
//
// Deterministic: rows are visited in Ceres' residual order, landmarks in
// block order and the blocks of S are assembled in a fixed order, so the same
// problem gives the same bits whatever the thread count of the Jacobian
// evaluation (its values do not depend on it).
#pragma once

#include <Eigen/Core>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ceres/ceres.h"
#include "solver/selected_inverse.h"

namespace pt {

struct MarginalCovarianceOptions {
  int num_threads = 1;              // Jacobian evaluation (values independent of it)
  double landmark_rank_tol = 1e-8;  // sigma_min / sigma_max of a landmark's columns
  double pivot_tol = 1e-12;         // LDL^T pivots of the equilibrated S
  double null_tol = 1e-12;          // eigenvalues of the equilibrated S, x the largest
  double undetermined_tol = 1e-6;   // squared length of a wanted unit vector in N
  int max_dense_unknowns = 6000;    // eigen-decomposition fallback up to this size
  // Also S^-1 on the pattern of its factor (MarginalCovarianceResult::InverseAt;
  // the IMU noise estimate's blocks, selected_inverse.h).
  bool selected_inverse = false;
};

struct MarginalCovarianceResult {
  bool ok = false;
  Eigen::MatrixXd cov;                   // rows: all of S; columns: the wanted blocks
  std::map<const double*, int> offset;   // tangent offset in S
  std::map<const double*, int> woffset;  // column offset in cov (wanted blocks)
  std::vector<bool> undetermined;        // per column of cov: in the undetermined subspace
  int rank_deficiency = 0;               // dimension of the undetermined subspace
  int landmarks_left_out = 0;            // structure not determined (landmark_rank_tol)
  bool pseudo_inverse = false;           // the eigen-decomposition fallback was used
  std::string message;

  // With MarginalCovarianceOptions::selected_inverse (and ok): S^-1 at the
  // tangent offsets (a, b) of `offset`, on the pattern of the factor of S
  // (every pair of unknowns S couples directly; selected_inverse.h), or
  // anywhere when the eigen-decomposition fallback ran; nullopt outside.
  std::optional<double> InverseAt(int a, int b) const;
  std::shared_ptr<const SelectedInverse> selected;  // of the equilibrated S' = D S D
  Eigen::VectorXd selected_scale;                   // D
  Eigen::MatrixXd dense_inverse;                    // the fallback's pseudo-inverse of S
};

// The marginal covariance of `others` (tangent space) on the columns of the
// `wanted` blocks (a subset of others), landmarks (`points`, 3-vectors)
// eliminated. others must not contain constant blocks.
MarginalCovarianceResult ComputeMarginalCovariance(ceres::Problem* problem,
                                                   const std::vector<double*>& others,
                                                   const std::vector<double*>& points,
                                                   const std::vector<const double*>& wanted,
                                                   const MarginalCovarianceOptions& options = {});

// How well one reported scalar is determined (report.json "determination").
// sigma: its marginal 1-sigma (the priors included); prior_sigma: the 1-sigma
// of its prior alone (0: no prior). data_information_ratio = (prior_sigma /
// sigma)^2 - 1: the information the data add, in units of the prior's.
//   status: "not determined" (in the undetermined subspace, or the data add
// less than 0.1 prior), "weak" (the data add less than kWeakDataRatio = 3
// priors: sigma > prior_sigma / 2), "determined" otherwise.
struct ParameterDetermination {
  std::string name;
  double sigma = 0;
  double prior_sigma = 0;
  double data_information_ratio = 0;  // meaningful only with a prior
  std::string status;
  // Why the status is not the covariance's own (empty: it is): the verdict
  // overrides it where the shot cannot determine the scalar although the
  // covariance claims it does (ApplyVerdictToDetermination, solver/verdict.h).
  std::string status_note;
};
constexpr double kWeakDataRatio = 3.0;
constexpr double kNoDataRatio = 0.1;
ParameterDetermination DetermineParameter(const std::string& name, double variance,
                                          double prior_sigma, bool undetermined);

// The weakest combinations of the prior-bearing scalars (names[i] with
// prior_sigma[i] > 0, covariance cov): the eigen-decomposition of the
// covariance normalised by the priors, C_n = P^-1/2 C P^-1/2. An eigenvalue
// e of C_n in (0, 1] is the variance along that direction in prior units:
// data_information_ratio = 1 / e - 1. Directions with ratio below
// kWeakDataRatio, weakest first, each with its unit vector (in prior units)
// on the names, components below 0.05 dropped.
struct WeakDirection {
  double sigma_over_prior = 0;  // sqrt(e)
  double data_information_ratio = 0;
  std::vector<std::pair<std::string, double>> components;
};
std::vector<WeakDirection> WeakDirections(const std::vector<std::string>& names,
                                          const Eigen::VectorXd& prior_sigma,
                                          const Eigen::MatrixXd& cov);

}  // namespace pt
