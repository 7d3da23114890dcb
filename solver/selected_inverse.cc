#include "solver/selected_inverse.h"

#include <algorithm>
#include <stdexcept>

namespace pt {

SelectedInverse::SelectedInverse(const Factor& ldlt) {
  if (ldlt.info() != Eigen::Success) throw std::invalid_argument("SelectedInverse: no factor");
  const Eigen::SparseMatrix<double>& L = ldlt.matrixL().nestedExpression();
  const Eigen::VectorXd d = ldlt.vectorD();
  const int n = int(L.cols());
  // The strictly lower pattern of L, rows ascending within each column (the
  // unit diagonal is implicit in Eigen's LDL^T; skipped should it be stored).
  colptr_.assign(n + 1, 0);
  std::vector<double> l;
  for (int j = 0; j < n; ++j) {
    const size_t first = rows_.size();
    for (Eigen::SparseMatrix<double>::InnerIterator it(L, j); it; ++it) {
      if (it.row() <= j) continue;
      rows_.push_back(int(it.row()));
      l.push_back(it.value());
    }
    // At() searches a column: sorted here should Eigen not append its rows
    // in order (it does; checked, not relied upon).
    if (!std::is_sorted(rows_.begin() + first, rows_.end())) {
      std::vector<std::pair<int, double>> col;
      for (size_t p = first; p < rows_.size(); ++p) col.push_back({rows_[p], l[p]});
      std::sort(col.begin(), col.end());
      for (size_t p = first; p < rows_.size(); ++p) {
        rows_[p] = col[p - first].first;
        l[p] = col[p - first].second;
      }
    }
    colptr_[j + 1] = int(rows_.size());
  }
  z_.assign(rows_.size(), 0.0);
  diag_.assign(n, 0.0);
  // Workspace: y = Z(K_j, K_j) l_j scattered by row; lj[i] = L(i, j) for i in
  // K_j (mark[i] == j), the others unread.
  std::vector<double> y(n, 0.0), lj(n, 0.0);
  std::vector<int> mark(n, -1);
  for (int j = n - 1; j >= 0; --j) {
    const int b = colptr_[j], e = colptr_[j + 1];
    for (int p = b; p < e; ++p) {
      mark[rows_[p]] = j;
      lj[rows_[p]] = l[p];
      y[rows_[p]] = 0.0;
    }
    // Symmetric product over the pairs (i, k) of K_j: Z(i, k), i > k, is
    // stored in column k of Z.
    for (int p = b; p < e; ++p) {
      const int k = rows_[p];
      const double lk = l[p];
      double yk = diag_[k] * lk;
      for (int q = colptr_[k]; q < colptr_[k + 1]; ++q) {
        const int i = rows_[q];
        if (mark[i] != j) continue;
        y[i] += z_[q] * lk;
        yk += z_[q] * lj[i];
      }
      y[k] += yk;
    }
    double s = 0.0;
    for (int p = b; p < e; ++p) {
      z_[p] = -y[rows_[p]];
      s += z_[p] * l[p];
    }
    diag_[j] = 1.0 / d[j] - s;
  }
  const Eigen::VectorXi& ind = ldlt.permutationP().indices();
  perm_.assign(ind.data(), ind.data() + ind.size());
}

std::optional<double> SelectedInverse::At(int a, int b) const {
  if (a < 0 || b < 0 || a >= size() || b >= size()) return std::nullopt;
  int i = perm_[a], k = perm_[b];
  if (i == k) return diag_[i];
  if (i < k) std::swap(i, k);
  const auto first = rows_.begin() + colptr_[k], last = rows_.begin() + colptr_[k + 1];
  const auto it = std::lower_bound(first, last, i);
  if (it == last || *it != i) return std::nullopt;
  return z_[size_t(it - rows_.begin())];
}

}  // namespace pt
