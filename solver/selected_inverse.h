// Entries of the inverse of a sparse symmetric positive definite matrix on
// the pattern of its Cholesky factor: selected inversion (Takahashi, Fagan &
// Chen 1973; Erisman & Tinney 1975), the IMU noise estimate's covariance
// blocks without the dense inverse (issue 17: a 300-frame shot paid ~27 s per
// estimate for the dense nc x nc inverse of the marginal information).
//
// With P A P^T = L D L^T (L unit lower triangular, Eigen's SimplicialLDLT,
// AMD ordering) and Z = (L D L^T)^-1, Z L = L^-T D^-1 is upper triangular
// with diagonal D^-1, so for column j of L with below-diagonal pattern K_j:
//
//   Z(i, j) = - sum_{k in K_j} Z(i, k) L(k, j)          i in K_j,
//   Z(j, j) = 1 / D_j - sum_{k in K_j} Z(j, k) L(k, j).
//
// Every Z(i, k) with i, k in K_j lies in the pattern of L (the pattern of a
// column is a clique of the filled graph), so going j = n-1 .. 0 computes Z
// exactly on the pattern of L + L^T, at about the cost of the factorisation.
// The pattern holds every pair of unknowns that share a term of A (in
// particular the blocks of one residual: what the noise estimate reads), and
// A^-1(a, b) = Z(p(a), p(b)) with p the factor's permutation.
#pragma once

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <optional>
#include <vector>

namespace pt {

class SelectedInverse {
 public:
  using Factor = Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower>;

  // From the factor of A (ldlt.info() == Success, every pivot > 0).
  explicit SelectedInverse(const Factor& ldlt);

  int size() const { return int(diag_.size()); }
  // (A^-1)(a, b); nullopt where (a, b) is outside the factor's pattern.
  std::optional<double> At(int a, int b) const;

 private:
  std::vector<int> perm_;     // index in A -> index in the factor
  std::vector<int> colptr_;   // the below-diagonal pattern of L, by column
  std::vector<int> rows_;     // rows of each column, ascending
  std::vector<double> z_;     // Z on that pattern
  std::vector<double> diag_;  // Z(j, j)
};

}  // namespace pt
