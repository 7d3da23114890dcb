#include "solver/covariance.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>

namespace pt {

// One function of ~230 lines on purpose: one pass of an algorithm whose
// steps hand large intermediate structures to each other (the Jacobian's
// rows grouped by landmark -> the reduced matrix S by blocks -> its sparse
// lower triangle -> the equilibrated factorisation or, rank-deficient, the
// eigen-decomposition -> the wanted columns); each step is marked by its
// comment below and the contract is the header's (solver/covariance.h).
MarginalCovarianceResult ComputeMarginalCovariance(ceres::Problem* problem,
                                                   const std::vector<double*>& others,
                                                   const std::vector<double*>& points,
                                                   const std::vector<const double*>& wanted,
                                                   const MarginalCovarianceOptions& options) {
  MarginalCovarianceResult r;
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = others;
  eo.parameter_blocks.insert(eo.parameter_blocks.end(), points.begin(), points.end());
  eo.apply_loss_function = true;
  eo.num_threads = std::max(1, options.num_threads);
  ceres::CRSMatrix crs;
  double cost = 0;
  if (!problem->Evaluate(eo, &cost, nullptr, nullptr, &crs)) {
    r.message = "Jacobian evaluation failed";
    return r;
  }
  int nc = 0;
  for (double* b : others) {
    r.offset[b] = nc;
    nc += problem->ParameterBlockTangentSize(b);
  }
  const int np = int(points.size());
  const int nb = int(others.size());
  std::vector<int> blk_off(nb), blk_dim(nb), col_blk(nc);
  for (int b = 0; b < nb; ++b) {
    blk_off[b] = r.offset[others[b]];
    blk_dim[b] = problem->ParameterBlockTangentSize(others[b]);
    for (int i = 0; i < blk_dim[b]; ++i) col_blk[blk_off[b] + i] = b;
  }
  // S by blocks (upper triangle a <= b): sparse (a frame couples to its IMU
  // neighbours and to the frames it shares landmarks with).
  std::unordered_map<uint64_t, Eigen::MatrixXd> S;
  S.reserve(size_t(nb) * 8);
  auto block = [&](int a, int b) -> Eigen::MatrixXd& {
    const uint64_t key = uint64_t(a) * uint64_t(nb) + uint64_t(b);
    auto it = S.find(key);
    if (it != S.end()) return it->second;
    return S.emplace(key, Eigen::MatrixXd::Zero(blk_dim[a], blk_dim[b])).first->second;
  };
  // The rows of each landmark; rows without a landmark (inertial, priors).
  std::vector<std::vector<int>> rows_of(np);
  std::vector<int> free_rows;
  for (int row = 0; row < crs.num_rows; ++row) {
    int pj = -1;
    for (int k = crs.rows[row]; k < crs.rows[row + 1]; ++k) {
      if (crs.cols[k] >= nc) pj = (crs.cols[k] - nc) / 3;
    }
    (pj >= 0 ? rows_of[pj] : free_rows).push_back(row);
  }
  // J_o^T J_o of one row into S (pairs of its non-landmark entries).
  std::vector<std::pair<int, double>> cam;
  auto add_row = [&](int row) {
    cam.clear();
    for (int k = crs.rows[row]; k < crs.rows[row + 1]; ++k) {
      if (crs.cols[k] < nc) cam.push_back({crs.cols[k], crs.values[k]});
    }
    for (const auto& [ci, vi] : cam) {
      const int a = col_blk[ci];
      for (const auto& [cj, vj] : cam) {
        const int b = col_blk[cj];
        if (a > b) continue;
        block(a, b)(ci - blk_off[a], cj - blk_off[b]) += vi * vj;
      }
    }
  };
  for (int row : free_rows) add_row(row);

  // Landmarks, square-root elimination: S -= W^T W, W = U^T J_o (3 x k).
  std::vector<int> local_off(nb, -1);  // block -> first local column (this landmark)
  std::vector<int> touched;
  for (int j = 0; j < np; ++j) {
    const std::vector<int>& rows = rows_of[j];
    if (rows.empty()) continue;
    const int m = int(rows.size());
    Eigen::MatrixXd Jp = Eigen::MatrixXd::Zero(m, 3);
    touched.clear();
    for (int i = 0; i < m; ++i) {
      for (int k = crs.rows[rows[i]]; k < crs.rows[rows[i] + 1]; ++k) {
        const int c = crs.cols[k];
        if (c >= nc) {
          Jp(i, (c - nc) % 3) = crs.values[k];
        } else if (local_off[col_blk[c]] < 0) {
          local_off[col_blk[c]] = 0;
          touched.push_back(col_blk[c]);
        }
      }
    }
    std::sort(touched.begin(), touched.end());
    int kdim = 0;
    for (int b : touched) {
      local_off[b] = kdim;
      kdim += blk_dim[b];
    }
    bool keep = m >= 3;
    Eigen::MatrixXd U;
    if (keep) {
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Jp, Eigen::ComputeThinU);
      const Eigen::Vector3d sv = svd.singularValues();
      keep = sv[0] > 0 && sv[2] > options.landmark_rank_tol * sv[0];
      U = svd.matrixU();
    }
    if (keep) {
      Eigen::MatrixXd W = Eigen::MatrixXd::Zero(3, kdim);
      for (int i = 0; i < m; ++i) {
        add_row(rows[i]);
        for (int k = crs.rows[rows[i]]; k < crs.rows[rows[i] + 1]; ++k) {
          const int c = crs.cols[k];
          if (c >= nc) continue;
          const int b = col_blk[c];
          W.col(local_off[b] + c - blk_off[b]) += crs.values[k] * U.row(i).transpose();
        }
      }
      for (size_t ia = 0; ia < touched.size(); ++ia) {
        const int a = touched[ia];
        for (size_t ib = ia; ib < touched.size(); ++ib) {
          const int b = touched[ib];
          block(a, b).noalias() -= W.middleCols(local_off[a], blk_dim[a]).transpose() *
                                   W.middleCols(local_off[b], blk_dim[b]);
        }
      }
    } else {
      ++r.landmarks_left_out;
    }
    for (int b : touched) local_off[b] = -1;
  }

  // Lower triangle of S as a sparse matrix, in a fixed order (sorted keys).
  std::vector<uint64_t> keys;
  keys.reserve(S.size());
  for (const auto& kv : S) keys.push_back(kv.first);
  std::sort(keys.begin(), keys.end());
  std::vector<Eigen::Triplet<double>> trip;
  for (uint64_t key : keys) {
    const Eigen::MatrixXd& m = S.at(key);
    const int a = int(key / uint64_t(nb)), b = int(key % uint64_t(nb));
    for (int i = 0; i < m.rows(); ++i) {
      for (int k = 0; k < m.cols(); ++k) {
        const int gi = blk_off[a] + i, gk = blk_off[b] + k;
        if (a == b && gi > gk) continue;
        const double v = a == b ? 0.5 * (m(i, k) + m(k, i)) : m(i, k);
        trip.emplace_back(std::max(gi, gk), std::min(gi, gk), v);
      }
    }
  }
  S.clear();
  Eigen::SparseMatrix<double> Ssp(nc, nc);
  Ssp.setFromTriplets(trip.begin(), trip.end());
  trip.clear();
  trip.shrink_to_fit();

  // Equilibration D = diag(S)^-1/2.
  Eigen::VectorXd D(nc);
  for (int i = 0; i < nc; ++i) {
    const double d = Ssp.coeff(i, i);
    D[i] = d > 0 ? 1.0 / std::sqrt(d) : 1.0;
  }
  for (int k = 0; k < Ssp.outerSize(); ++k) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(Ssp, k); it; ++it) {
      it.valueRef() *= D[it.row()] * D[it.col()];
    }
  }

  int nw = 0;
  for (const double* b : wanted) {
    r.woffset[b] = nw;
    nw += problem->ParameterBlockTangentSize(const_cast<double*>(b));
  }
  r.undetermined.assign(nw, false);
  // E: the wanted unit columns, scaled by D (S'^-1 D E, then rows by D).
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(nc, nw);
  std::vector<int> wcol(nw);
  for (const double* b : wanted) {
    const int o = r.offset.at(b), w = r.woffset.at(b);
    const int m = problem->ParameterBlockTangentSize(const_cast<double*>(b));
    for (int i = 0; i < m; ++i) {
      E(o + i, w + i) = D[o + i];
      wcol[w + i] = o + i;
    }
  }
  auto finish = [&](Eigen::MatrixXd X) {
    r.cov = D.asDiagonal() * X;
    r.ok = r.cov.allFinite();
    if (!r.ok) r.message = "non-finite covariance";
  };
  {
    const SelectedInverse::Factor ldlt(Ssp);
    if (ldlt.info() == Eigen::Success && ldlt.vectorD().minCoeff() > options.pivot_tol) {
      if (options.selected_inverse) {
        r.selected = std::make_shared<const SelectedInverse>(ldlt);
        r.selected_scale = D;
      }
      finish(ldlt.solve(E));
      return r;
    }
  }
  if (nc > options.max_dense_unknowns) {
    r.message = "marginal information not positive definite (" + std::to_string(nc) +
                " unknowns: too many for the eigen-decomposition fallback)";
    return r;
  }
  // Rank-deficient: the eigen-decomposition of S'.
  Eigen::MatrixXd A = Eigen::MatrixXd(Ssp);
  A.triangularView<Eigen::StrictlyUpper>() = A.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A);
  if (es.info() != Eigen::Success) {
    r.message = "eigen decomposition failed";
    return r;
  }
  const Eigen::VectorXd ev = es.eigenvalues();
  const Eigen::MatrixXd& V = es.eigenvectors();
  const double tol = options.null_tol * std::max(1e-300, ev.cwiseAbs().maxCoeff());
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(nc);
  std::vector<double> in_null(nw, 0.0);
  for (int i = 0; i < nc; ++i) {
    if (ev[i] > tol) {
      inv[i] = 1.0 / ev[i];
    } else {
      ++r.rank_deficiency;
      for (int c = 0; c < nw; ++c) in_null[c] += V(wcol[c], i) * V(wcol[c], i);
    }
  }
  for (int c = 0; c < nw; ++c) r.undetermined[c] = in_null[c] > options.undetermined_tol;
  r.pseudo_inverse = true;
  if (options.selected_inverse) {
    r.dense_inverse = D.asDiagonal() * (V * inv.asDiagonal() * V.transpose()) * D.asDiagonal();
  }
  finish(V * (inv.asDiagonal() * (V.transpose() * E)));
  return r;
}

std::optional<double> MarginalCovarianceResult::InverseAt(int a, int b) const {
  if (selected) {
    const std::optional<double> z = selected->At(a, b);
    if (!z) return std::nullopt;
    return *z * selected_scale[a] * selected_scale[b];
  }
  if (a >= 0 && b >= 0 && a < dense_inverse.rows() && b < dense_inverse.cols()) {
    return dense_inverse(a, b);
  }
  return std::nullopt;
}

ParameterDetermination DetermineParameter(const std::string& name, double variance,
                                          double prior_sigma, bool undetermined) {
  ParameterDetermination d;
  d.name = name;
  d.prior_sigma = prior_sigma;
  d.sigma =
      variance > 0 && !undetermined ? std::sqrt(variance) : std::numeric_limits<double>::infinity();
  if (prior_sigma > 0 && std::isfinite(d.sigma) && d.sigma > 0) {
    d.data_information_ratio = std::max(0.0, (prior_sigma / d.sigma) * (prior_sigma / d.sigma) - 1);
  }
  if (undetermined || !std::isfinite(d.sigma)) {
    d.status = "not determined";
  } else if (prior_sigma > 0 && d.data_information_ratio < kNoDataRatio) {
    d.status = "not determined";
  } else if (prior_sigma > 0 && d.data_information_ratio < kWeakDataRatio) {
    d.status = "weak";
  } else {
    d.status = "determined";
  }
  return d;
}

std::vector<WeakDirection> WeakDirections(const std::vector<std::string>& names,
                                          const Eigen::VectorXd& prior_sigma,
                                          const Eigen::MatrixXd& cov) {
  std::vector<int> idx;
  for (int i = 0; i < int(names.size()); ++i) {
    if (prior_sigma[i] > 0) idx.push_back(i);
  }
  const int n = int(idx.size());
  std::vector<WeakDirection> out;
  if (n == 0 || !cov.allFinite()) return out;
  Eigen::MatrixXd Cn(n, n);
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) {
      Cn(a, b) = cov(idx[a], idx[b]) / (prior_sigma[idx[a]] * prior_sigma[idx[b]]);
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (Cn + Cn.transpose()));
  if (es.info() != Eigen::Success) return out;
  for (int e = n - 1; e >= 0; --e) {  // largest variance (weakest) first
    const double ev = es.eigenvalues()[e];
    if (!(ev > 0)) continue;
    const double ratio = std::max(0.0, 1.0 / ev - 1.0);
    if (ratio >= kWeakDataRatio) break;
    WeakDirection w;
    w.sigma_over_prior = std::sqrt(ev);
    w.data_information_ratio = ratio;
    Eigen::VectorXd v = es.eigenvectors().col(e);
    // Sign: the largest component positive (deterministic output).
    Eigen::Index imax = 0;
    v.cwiseAbs().maxCoeff(&imax);
    if (v[imax] < 0) v = -v;
    for (int a = 0; a < n; ++a) {
      if (std::abs(v[a]) >= 0.05) w.components.push_back({names[idx[a]], v[a]});
    }
    out.push_back(std::move(w));
  }
  return out;
}

}  // namespace pt
