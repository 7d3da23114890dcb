#include "solver/solve.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <unordered_map>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <sstream>

#include "ceres/ceres.h"
#include "core/frames.h"
#include "imu/preintegration_factor.h"
#include "lie/manifold.h"
#include "solver/imu_weights.h"
#include "solver/keyframes.h"
#include "solver/residuals.h"
#include "solver/vi_init.h"

namespace pt {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a) {
  return std::chrono::duration<double>(Clock::now() - a).count();
}

void Progress(const SolveOptions& o, const std::string& msg) {
  if (o.progress) o.progress(msg);
}

// Residual (pixels) of every observation at the current state; ok[i] false
// when it does not project or its frame / point is not solved.
void ComputeResiduals(const SolverInput& in, const SolveState& s, std::vector<Eigen::Vector2d>* r,
                      std::vector<bool>* ok) {
  const size_t n = in.observations.size();
  r->assign(n, Eigen::Vector2d::Zero());
  ok->assign(n, false);
  for (size_t i = 0; i < n; ++i) {
    const Observation& o = in.observations[i];
    if (!s.frame_valid[o.frame_index] || !s.point_valid[o.landmark_index]) continue;
    const SE3d T_W_C = CameraPose(in, s, o.frame_index);
    const Eigen::Vector3d p_W(s.points[o.landmark_index].data());
    const Eigen::Vector3d p_C = T_W_C.inverse() * p_W;
    Eigen::Vector2d uv;
    if (!in.cameras[o.frame_index].Project(p_C, &uv)) continue;
    (*r)[i] = uv - o.uv;
    (*ok)[i] = (*r)[i].allFinite();
  }
}

double MedianOf(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Marginal covariance of the `others` blocks (tangent space), landmarks
// eliminated: with J the Jacobian at the solution (robust loss applied, Ceres'
// tangent-space Jacobian), H = J^T J = [[A, B], [B^T, C]] (C block-diagonal
// 3x3 per landmark), the marginal information of the others is the Schur
// complement S = A - sum_j B_j C_j^-1 B_j^T and their covariance S^-1
// (pseudo-inverse on eigenvalues > 1e-12 max; the dropped ones are counted).
struct MarginalCovarianceResult {
  bool ok = false;
  Eigen::MatrixXd cov;  // rows: all of S; columns: the wanted blocks
  std::map<const double*, int> offset;   // tangent offset in S
  std::map<const double*, int> woffset;  // column offset in cov (wanted blocks)
  int rank_deficiency = 0;
  std::string message;
};

MarginalCovarianceResult MarginalCovariance(ceres::Problem* problem,
                                            const std::vector<double*>& others,
                                            const std::vector<double*>& points,
                                            const std::vector<const double*>& wanted) {
  MarginalCovarianceResult r;
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = others;
  eo.parameter_blocks.insert(eo.parameter_blocks.end(), points.begin(), points.end());
  eo.apply_loss_function = true;
  eo.num_threads = 2;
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
  // Block structure of the others: column -> block.
  const int nb = int(others.size());
  std::vector<int> blk_off(nb), blk_dim(nb), col_blk(nc);
  for (int b = 0; b < nb; ++b) {
    blk_off[b] = r.offset[others[b]];
    blk_dim[b] = problem->ParameterBlockTangentSize(others[b]);
    for (int i = 0; i < blk_dim[b]; ++i) col_blk[blk_off[b] + i] = b;
  }
  // S kept by blocks (upper triangle, a <= b): S stays sparse (a frame
  // couples to its IMU neighbours and to the frames it shares landmarks
  // with), so long shots fit in memory (a dense S was ~7 GB at 2000 frames).
  std::unordered_map<uint64_t, Eigen::MatrixXd> S;
  auto block = [&](int a, int b) -> Eigen::MatrixXd& {
    auto it = S.find(uint64_t(a) * uint64_t(nb) + uint64_t(b));
    if (it != S.end()) return it->second;
    return S.emplace(uint64_t(a) * uint64_t(nb) + uint64_t(b),
                     Eigen::MatrixXd::Zero(blk_dim[a], blk_dim[b]))
        .first->second;
  };
  // Per landmark: C_j (3x3) and B_j by block (dim x 3).
  std::vector<Eigen::Matrix3d> C(np, Eigen::Matrix3d::Zero());
  std::vector<std::map<int, Eigen::MatrixXd>> B(np);
  std::vector<std::pair<int, double>> cam;
  for (int row = 0; row < crs.num_rows; ++row) {
    cam.clear();
    int pj = -1;
    Eigen::RowVector3d jp = Eigen::RowVector3d::Zero();
    for (int k = crs.rows[row]; k < crs.rows[row + 1]; ++k) {
      const int c = crs.cols[k];
      if (c < nc) {
        cam.push_back({c, crs.values[k]});
      } else {
        pj = (c - nc) / 3;
        jp[(c - nc) % 3] = crs.values[k];
      }
    }
    for (const auto& [ci, vi] : cam) {
      const int a = col_blk[ci];
      for (const auto& [cj, vj] : cam) {
        const int b = col_blk[cj];
        if (a > b) continue;
        block(a, b)(ci - blk_off[a], cj - blk_off[b]) += vi * vj;
      }
    }
    if (pj >= 0) {
      C[pj] += jp.transpose() * jp;
      for (const auto& [ci, vi] : cam) {
        const int a = col_blk[ci];
        auto it = B[pj].find(a);
        if (it == B[pj].end()) {
          it = B[pj].emplace(a, Eigen::MatrixXd::Zero(blk_dim[a], 3)).first;
        }
        it->second.row(ci - blk_off[a]) += vi * jp;
      }
    }
  }
  for (int j = 0; j < np; ++j) {
    if (B[j].empty()) continue;
    Eigen::LDLT<Eigen::Matrix3d> ldlt(C[j]);
    if (ldlt.info() != Eigen::Success || C[j].determinant() <= 0) continue;
    const Eigen::Matrix3d Ci = C[j].inverse();
    for (const auto& [a, Ba] : B[j]) {
      const Eigen::MatrixXd BaC = Ba * Ci;
      for (const auto& [b, Bb] : B[j]) {
        if (a > b) continue;
        block(a, b).noalias() -= BaC * Bb.transpose();
      }
    }
    B[j].clear();
  }
  std::vector<Eigen::Triplet<double>> trip;
  for (const auto& [key, m] : S) {
    const int a = int(key / uint64_t(nb)), b = int(key % uint64_t(nb));
    for (int i = 0; i < m.rows(); ++i) {
      for (int k = 0; k < m.cols(); ++k) {
        const int gi = blk_off[a] + i, gk = blk_off[b] + k;
        if (a == b && gi > gk) continue;  // the upper triangle of a diagonal block
        // Lower triangle of S (Eigen's SimplicialLLT reads the Lower part);
        // the diagonal blocks symmetrised.
        const double v = a == b ? 0.5 * (m(i, k) + m(k, i)) : m(i, k);
        trip.emplace_back(std::max(gi, gk), std::min(gi, gk), v);
      }
    }
  }
  S.clear();
  // Only the `wanted` blocks' covariance is needed: S X = E (E their unit
  // columns) by a sparse LDL^T of S (AMD ordering), instead of the full
  // eigen-decomposition (~10x slower) or a dense Cholesky (memory growing
  // with the square of the shot length). When S is not numerically positive
  // definite (pivot ratio below 1e-12, the pseudo-inverse threshold) the
  // eigen-decomposition pseudo-inverse is used as before, for up to 6000
  // unknowns.
  int nw = 0;
  for (const double* b : wanted) {
    r.woffset[b] = nw;
    nw += problem->ParameterBlockTangentSize(const_cast<double*>(b));
  }
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(nc, nw);
  for (const double* b : wanted) {
    const int o = r.offset.at(b), w = r.woffset.at(b);
    const int m = problem->ParameterBlockTangentSize(const_cast<double*>(b));
    for (int i = 0; i < m; ++i) E(o + i, w + i) = 1.0;
  }
  Eigen::SparseMatrix<double> Ssp(nc, nc);
  Ssp.setFromTriplets(trip.begin(), trip.end());
  trip.clear();
  trip.shrink_to_fit();
  const Eigen::VectorXd diagS = Ssp.diagonal();
  {
    // Sparse LDL^T with a fill-reducing ordering (AMD).
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> llt(Ssp);
    if (llt.info() == Eigen::Success) {
      const Eigen::VectorXd d = llt.vectorD();
      const double dmax = diagS.cwiseAbs().maxCoeff();
      if (d.minCoeff() > 1e-12 * std::max(1e-300, dmax)) {
        if (nw == nc && nc > 1000 && r.woffset == r.offset) {
          // Every column (the IMU noise estimate): a dense Cholesky of S and
          // its inverse; the fill of L makes nc sparse solves ~5x slower
          // (dolly 300 frames, 4500 unknowns: ~50 s against ~11 s).
          E.resize(0, 0);
          const Eigen::SparseMatrix<double> full = Ssp.selfadjointView<Eigen::Lower>();
          const Eigen::LLT<Eigen::MatrixXd> dense{Eigen::MatrixXd(full)};
          if (dense.info() == Eigen::Success) {
            r.cov = dense.solve(Eigen::MatrixXd::Identity(nc, nc));
            r.ok = r.cov.allFinite();
            if (!r.ok) r.message = "non-finite covariance";
            return r;
          }
          E = Eigen::MatrixXd::Identity(nc, nc);
        }
        r.cov = llt.solve(E);
        r.ok = r.cov.allFinite();
        if (!r.ok) r.message = "non-finite covariance";
        return r;
      }
    }
  }
  if (nc > 6000) {
    r.message = "marginal information not positive definite (" + std::to_string(nc) +
                " unknowns: too many for the eigen-decomposition fallback)";
    return r;
  }
  Eigen::MatrixXd A = Eigen::MatrixXd(Ssp);
  A.triangularView<Eigen::StrictlyUpper>() = A.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A);
  if (es.info() != Eigen::Success) {
    r.message = "eigen decomposition failed";
    return r;
  }
  const Eigen::VectorXd ev = es.eigenvalues();
  const double tol = 1e-12 * std::max(1e-300, ev.cwiseAbs().maxCoeff());
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(nc);
  for (int i = 0; i < nc; ++i) {
    if (ev[i] > tol) {
      inv[i] = 1.0 / ev[i];
    } else {
      ++r.rank_deficiency;
    }
  }
  r.cov = es.eigenvectors() * (inv.asDiagonal() * (es.eigenvectors().transpose() * E));
  r.ok = r.cov.allFinite();
  if (!r.ok) r.message = "non-finite covariance";
  return r;
}

// The inertial windows of the solve: between consecutive solved frames
// prev < k, the frame windows prev..k-1 composed (ComposePreintegrated);
// left out when a frame window in between is not covered.
struct SolveWindow {
  int prev = 0, k = 0;
  PreintegratedImu pim;
};
std::vector<SolveWindow> SolveWindows(const SolveState& s, const FrameWindows& win) {
  std::vector<SolveWindow> out;
  const int nf = int(s.frame_valid.size());
  int prev = -1;
  for (int k = 0; k < nf; ++k) {
    if (!s.frame_valid[k]) continue;
    if (prev >= 0) {
      bool covered = true;
      SolveWindow w{prev, k, {}};
      for (int m = prev; m < k; ++m) {
        if (!win.valid[m]) {
          covered = false;
          break;
        }
        w.pim = (m == prev) ? win.pim[m] : ComposePreintegrated(w.pim, win.pim[m]);
      }
      if (covered) out.push_back(std::move(w));
    }
    prev = k;
  }
  return out;
}

// Chi-square of the inertial residuals at the current state, split into the
// rotation rows (gyro noise) and the velocity / position rows (accelerometer
// noise): per window, r = the raw preintegration residual (9), Sigma = its
// covariance, chi2_th = r_th^T Sigma_th^-1 r_th, chi2_vp = r_vp^T Sigma_vp^-1
// r_vp with the marginal blocks (docs/solver.md "IMU noise from the
// residuals").
struct ImuChi2 {
  double th = 0, vp = 0;
  int windows = 0;
};
ImuChi2 InertialChi2(const SolverInput& in, const SolveOptions& opt, const SolveState& s) {
  ImuChi2 c;
  const FrameWindows win = PreintegrateFrameWindows(in, opt.imu_noise, s.td_s, s.bias);
  for (const SolveWindow& w : SolveWindows(s, win)) {
    const SE3d Ti = SE3d::FromData(s.T_W_B[w.prev].data());
    const SE3d Tj = SE3d::FromData(s.T_W_B[w.k].data());
    const auto& b = s.bias[w.prev];
    Eigen::Matrix<double, 9, 1> r;
    if (!PreintegrationResidual<double>(w.pim, GravityW(), Ti.so3(), Ti.translation(),
                                        Eigen::Vector3d(s.v_W[w.prev].data()), Tj.so3(),
                                        Tj.translation(), Eigen::Vector3d(s.v_W[w.k].data()),
                                        Eigen::Vector3d(b[0], b[1], b[2]),
                                        Eigen::Vector3d(b[3], b[4], b[5]), 0.0, &r)) {
      continue;
    }
    const Eigen::LLT<Eigen::Matrix3d> lth(w.pim.cov.topLeftCorner<3, 3>());
    const Eigen::LLT<Eigen::Matrix<double, 6, 6>> lvp(w.pim.cov.bottomRightCorner<6, 6>());
    if (lth.info() != Eigen::Success || lvp.info() != Eigen::Success) continue;
    c.th += r.head<3>().dot(lth.solve(r.head<3>()));
    c.vp += r.tail<6>().dot(lvp.solve(r.tail<6>()));
    ++c.windows;
  }
  return c;
}

// Progress line: the inertial chi-square per window (InertialChi2).
void ProgressInertialChi2(const SolverInput& in, const SolveOptions& opt, const SolveState& s,
                          const std::string& prefix) {
  const ImuChi2 c = InertialChi2(in, opt, s);
  if (c.windows == 0) return;
  Progress(opt, prefix + "IMU chi2 per window: rotation " + std::to_string(c.th / c.windows) +
                    ", velocity/position " + std::to_string(c.vp / c.windows) + " (" +
                    std::to_string(c.windows) + " windows)");
}

struct BaOutcome {
  int iterations = 0;
  double cost = 0;
  bool usable = false;
  std::string message;
  double td_sigma = 0;
  std::array<double, 6> bias_sigma{};
  double scale_sigma_rel = 0;
  double tilt_sigma_rad = 0;
  bool covariance_ok = false;
};

// One bundle adjustment over the observations with use[i] = true, at the
// state's current biases / td as the preintegration linearisation point.
// motion_only (the densify stage of a keyframed solve, solver/keyframes.h):
// the landmarks are held, up to one similarity sim = [scale, tilt x, tilt y]
// of the whole structure about the first frame's position when sim is given
// (ReprojectionSimilarityCost; IMU-aided solves), fixed otherwise; every
// frame's pose, velocity and biases and td are solved.
// vce: the sums of the IMU noise estimate at the solution (solver/imu_weights.h;
// blocks = 0 when not computed).
BaOutcome BundleAdjust(const SolverInput& in, const SolveOptions& opt, double sigma_px,
                       const std::vector<bool>& use, bool covariance, SolveState* s,
                       std::vector<std::string>* warnings, bool motion_only = false,
                       double* sim = nullptr, VceSums* vce = nullptr) {
  BaOutcome out;
  const int nf = int(in.frames.size());
  const int nl = int(in.track_ids.size());
  ceres::Problem::Options popt;
  popt.manifold_ownership = ceres::TAKE_OWNERSHIP;
  popt.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  popt.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(popt);

  // Observation counts per point and frame (only points seen twice are used).
  std::vector<int> nobs_point(nl, 0);
  for (size_t i = 0; i < use.size(); ++i) {
    if (use[i]) ++nobs_point[in.observations[i].landmark_index];
  }
  const double td_lin = s->td_s;
  FrameWindows win;
  if (opt.use_imu) win = PreintegrateFrameWindows(in, opt.imu_noise, td_lin, s->bias);
  // The accelerometer / gyro parts of the window covariances (IMU noise estimate).
  std::vector<SolveWindow> win_a, win_g;
  std::vector<VceBlock> vce_blocks;
  if (opt.use_imu && vce) {
    *vce = VceSums{};
    win_a = SolveWindows(
        *s, PreintegrateFrameWindows(in, AccelOnlyNoise(opt.imu_noise), td_lin, s->bias));
    win_g = SolveWindows(
        *s, PreintegrateFrameWindows(in, GyroOnlyNoise(opt.imu_noise), td_lin, s->bias));
  }

  int first = -1, last = -1;
  for (int k = 0; k < nf; ++k) {
    if (!s->frame_valid[k]) continue;
    if (first < 0) first = k;
    last = k;
  }
  if (first < 0) {
    out.message = "no frame to solve";
    return out;
  }
  auto add_pose = [&](int k) {
    double* x = s->T_W_B[k].data();
    if (problem.HasParameterBlock(x)) return;
    if (k == first) {
      const SE3d T = SE3d::FromData(x);
      if (opt.use_imu) {
        problem.AddParameterBlock(x, 7,
                                  new FirstPoseGaugeManifold(new FirstPoseGaugeChart(
                                      T.unit_quaternion(), T.translation())));
      } else {
        problem.AddParameterBlock(x, 7, new SE3Manifold);
        problem.SetParameterBlockConstant(x);
      }
    } else {
      problem.AddParameterBlock(x, 7, new SE3Manifold);
    }
  };
  add_pose(first);

  // Reprojection.
  for (size_t i = 0; i < use.size(); ++i) {
    if (!use[i]) continue;
    const Observation& o = in.observations[i];
    if (!s->frame_valid[o.frame_index] || !s->point_valid[o.landmark_index]) continue;
    if (nobs_point[o.landmark_index] < 2) continue;
    add_pose(o.frame_index);
    if (motion_only && sim != nullptr) {
      const Eigen::Vector3d c(s->T_W_B[first][4], s->T_W_B[first][5], s->T_W_B[first][6]);
      problem.AddResidualBlock(
          new ReprojectionSimilarityCost(&in.cameras[o.frame_index],
                                         in.frames[o.frame_index].T_B_C.inverse(), o.uv, sigma_px,
                                         Eigen::Vector3d(s->points[o.landmark_index].data()), c),
          new ceres::HuberLoss(opt.huber_sigmas), s->T_W_B[o.frame_index].data(), sim);
      continue;
    }
    problem.AddResidualBlock(
        new ReprojectionCostAnalytic(&in.cameras[o.frame_index],
                                     in.frames[o.frame_index].T_B_C.inverse(), o.uv, sigma_px),
        new ceres::HuberLoss(opt.huber_sigmas), s->T_W_B[o.frame_index].data(),
        s->points[o.landmark_index].data());
  }

  // Inertial.
  bool any_imu = false;
  double* td = &s->td_s;
  if (opt.use_imu) {
    const std::vector<SolveWindow> wins = SolveWindows(*s, win);
    for (size_t wi = 0; wi < wins.size(); ++wi) {
      const SolveWindow& w = wins[wi];
      ceres::CostFunction* imu_cost = nullptr;
      ceres::CostFunction* rw_cost = nullptr;
      try {
        imu_cost = ImuPreintegrationCost::Create(w.pim, GravityW(), td_lin);
        rw_cost = ImuBiasRandomWalkCost::Create(w.pim.bias_rw_cov);
      } catch (const std::exception& e) {
        delete imu_cost;
        warnings->push_back("frame " + std::to_string(in.frames[w.prev].frame) +
                            ": IMU window skipped (" + e.what() + ")");
      }
      if (imu_cost && rw_cost) {
        add_pose(w.prev);
        add_pose(w.k);
        const auto id_imu = problem.AddResidualBlock(
            imu_cost, nullptr, s->T_W_B[w.prev].data(), s->v_W[w.prev].data(),
            s->bias[w.prev].data(), s->T_W_B[w.k].data(), s->v_W[w.k].data(), td);
        const auto id_rw = problem.AddResidualBlock(rw_cost, nullptr, s->bias[w.prev].data(),
                                                    s->bias[w.k].data());
        any_imu = true;
        if (vce && wi < win_a.size() && wi < win_g.size() && win_a[wi].k == w.k &&
            win_g[wi].k == w.k) {
          vce_blocks.push_back({id_imu, w.pim.cov, win_a[wi].pim.cov, win_g[wi].pim.cov});
          vce_blocks.push_back({id_rw, w.pim.bias_rw_cov, win_a[wi].pim.bias_rw_cov,
                                win_g[wi].pim.bias_rw_cov});
        }
      }
    }
  }
  if (any_imu) {
    // Weak priors: biases of the first IMU frame, td.
    int fb = -1;
    for (int k = first; k <= last && fb < 0; ++k) {
      if (problem.HasParameterBlock(s->bias[k].data())) fb = k;
    }
    Eigen::Matrix<double, 6, 1> b0 = Eigen::Matrix<double, 6, 1>::Zero(), sig;
    sig << Eigen::Vector3d::Constant(opt.accel_bias_prior_sigma),
        Eigen::Vector3d::Constant(opt.gyro_bias_prior_sigma);
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<BiasPriorResidual, 6, 6>(new BiasPriorResidual(b0, sig)),
        nullptr, s->bias[fb].data());
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ScalarPriorResidual, 1, 1>(
                                 new ScalarPriorResidual{0.0, 1.0 / opt.td_prior_sigma_s}),
                             nullptr, td);
  } else if (!opt.use_imu && last != first) {
    // Vision only: hold the scale by the first-last distance.
    const Eigen::Vector3d ta(s->T_W_B[first][4], s->T_W_B[first][5], s->T_W_B[first][6]);
    const Eigen::Vector3d tb(s->T_W_B[last][4], s->T_W_B[last][5], s->T_W_B[last][6]);
    const double d = std::max((tb - ta).norm(), 1e-3);
    if (problem.HasParameterBlock(s->T_W_B[last].data())) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<DistancePriorResidual, 1, 7, 7>(
                                   new DistancePriorResidual(d, 1e-4 * d)),
                               nullptr, s->T_W_B[first].data(), s->T_W_B[last].data());
    }
  }

  ceres::Solver::Options so;
  const bool sparse = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ||
                      ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE);
  if (motion_only) {
    // Landmarks held (up to sim): what is left is a chain of frames coupled
    // by the IMU windows, plus the few shot-wide unknowns (td, sim).
    std::vector<double*> blocks;
    problem.GetParameterBlocks(&blocks);
    for (double* b : blocks) {
      const bool is_point = problem.ParameterBlockSize(b) == 3 && b >= s->points.front().data() &&
                            b <= s->points.back().data();
      if (is_point) problem.SetParameterBlockConstant(b);
    }
    so.linear_solver_type = sparse ? ceres::SPARSE_NORMAL_CHOLESKY : ceres::DENSE_QR;
  } else {
    so.linear_solver_type = sparse ? ceres::SPARSE_SCHUR : ceres::DENSE_SCHUR;
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    std::vector<double*> blocks;
    problem.GetParameterBlocks(&blocks);
    for (double* b : blocks) {
      const bool is_point = problem.ParameterBlockSize(b) == 3 && b >= s->points.front().data() &&
                            b <= s->points.back().data();
      ordering->AddElementToGroup(b, is_point ? 0 : 1);
    }
    so.linear_solver_ordering = ordering;
  }
  so.num_threads = std::max(1, opt.num_threads);
  so.max_num_iterations = opt.max_iterations;
  so.function_tolerance = 1e-6;
  so.gradient_tolerance = 1e-10;
  so.parameter_tolerance = 1e-8;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  out.iterations = int(summary.iterations.size());
  out.cost = summary.final_cost;
  out.usable = summary.IsSolutionUsable();
  out.message = summary.BriefReport();
  LogCeresSummary(motion_only ? "motion-only adjustment" : "bundle adjustment", summary);

  const bool want_vce = vce && out.usable && !vce_blocks.empty();
  if ((covariance || want_vce) && out.usable && any_imu) {
    int fb = -1;
    for (int k = first; k <= last && fb < 0; ++k) {
      if (problem.HasParameterBlock(s->bias[k].data())) fb = k;
    }
    const bool has_last = last != first && problem.HasParameterBlock(s->T_W_B[last].data());
    // Marginal covariance of the non-landmark blocks (landmarks eliminated
    // by their Schur complement; see MarginalCovariance).
    std::vector<double*> others;
    std::vector<double*> point_blocks;
    {
      std::vector<double*> all;
      problem.GetParameterBlocks(&all);
      for (double* b : all) {
        const bool is_point = problem.ParameterBlockSize(b) == 3 && b >= s->points.front().data() &&
                              b <= s->points.back().data();
        if (problem.IsParameterBlockConstant(b)) continue;
        (is_point ? point_blocks : others).push_back(b);
      }
    }
    std::vector<const double*> wanted = {td, s->bias[fb].data()};
    if (problem.ParameterBlockTangentSize(s->T_W_B[first].data()) == 2 &&
        !problem.IsParameterBlockConstant(s->T_W_B[first].data())) {
      wanted.push_back(s->T_W_B[first].data());
    }
    if (has_last) wanted.push_back(s->T_W_B[last].data());
    // The IMU noise estimate needs the covariance of every non-landmark block
    // (a dense nc x nc solve; up to kMaxVceUnknowns).
    constexpr int kMaxVceUnknowns = 6000;
    int nc_all = 0;
    for (double* b : others) nc_all += problem.ParameterBlockTangentSize(b);
    const bool vce_here = want_vce && nc_all <= kMaxVceUnknowns;
    if (want_vce && !vce_here) {
      warnings->push_back("IMU noise estimation skipped: " + std::to_string(nc_all) +
                          " unknowns (more than " + std::to_string(kMaxVceUnknowns) + ")");
    }
    if (vce_here) wanted.assign(others.begin(), others.end());
    MarginalCovarianceResult mc = MarginalCovariance(&problem, others, point_blocks, wanted);
    if (vce_here && mc.ok) {
      try {
        *vce = AccumulateVarianceComponents(&problem, others, mc.offset, mc.cov, vce_blocks);
      } catch (const std::exception& e) {
        warnings->push_back(e.what());
      }
    }
    const bool computed = mc.ok && covariance;
    if (covariance && mc.rank_deficiency > 0) {
      warnings->push_back("covariance: " + std::to_string(mc.rank_deficiency) +
                          " unobservable direction(s) (pseudo-inverse used)");
    }
    auto block = [&](const double* b, int n) {
      return Eigen::MatrixXd(mc.cov.block(mc.offset.at(b), mc.woffset.at(b), n, n));
    };
    if (computed) {
      out.td_sigma = std::sqrt(std::max(0.0, block(td, 1)(0, 0)));
      const Eigen::MatrixXd cb = block(s->bias[fb].data(), 6);
      if (mc.offset.count(s->T_W_B[first].data()) &&
          problem.ParameterBlockTangentSize(s->T_W_B[first].data()) == 2) {
        out.tilt_sigma_rad = std::sqrt(std::max(0.0, block(s->T_W_B[first].data(), 2).trace()));
      }
      for (int i = 0; i < 6; ++i) out.bias_sigma[i] = std::sqrt(std::max(0.0, cb(i, i)));
      if (has_last) {
        const Eigen::MatrixXd cp = block(s->T_W_B[last].data(), 6);
        const SE3d Tl = SE3d::FromData(s->T_W_B[last].data());
        const SE3d Tf = SE3d::FromData(s->T_W_B[first].data());
        const Eigen::Matrix3d Rl = Tl.so3().matrix();
        const Eigen::Matrix3d c_t = Rl * cp.topLeftCorner<3, 3>() * Rl.transpose();
        const Eigen::Vector3d d = Tl.translation() - Tf.translation();
        if (d.norm() > 1e-6) {
          const Eigen::Vector3d u = d.normalized();
          out.scale_sigma_rel = std::sqrt(std::max(0.0, u.dot(c_t * u))) / d.norm();
        }
      }
      out.covariance_ok = true;
    } else if (covariance) {
      warnings->push_back("covariance: not computed (" + mc.message + ")");
    }
  }
  return out;
}

// Outlier rejection at the current state: robust sigma = 1.4826 MAD of the
// per-axis residuals of the observations in use; use[i] = it projects and
// its norm <= outlier_threshold * robust sigma. sigma (in/out) becomes the
// robust sigma unless the noise is given (--noise-px).
void RejectOutliers(const SolverInput& in, const SolveState& s, const SolveOptions& opt,
                    std::vector<bool>* use_io, double* sigma) {
  std::vector<bool>& use = *use_io;
  const size_t no = in.observations.size();
  std::vector<Eigen::Vector2d> r;
  std::vector<bool> ok;
  ComputeResiduals(in, s, &r, &ok);
  std::vector<double> axis;
  axis.reserve(2 * no);
  for (size_t i = 0; i < no; ++i) {
    if (!use[i] || !ok[i]) continue;
    axis.push_back(std::abs(r[i].x()));
    axis.push_back(std::abs(r[i].y()));
  }
  const double sigma_robust = 1.4826 * MedianOf(axis);
  if (opt.noise_px <= 0 && sigma_robust > 0) *sigma = sigma_robust;
  const double thr = opt.outlier_threshold * (sigma_robust > 0 ? sigma_robust : *sigma);
  int rejected = 0;
  for (size_t i = 0; i < no; ++i) {
    use[i] = ok[i] && r[i].norm() <= thr;
    if (!use[i]) ++rejected;
  }
  Progress(opt, "outliers: robust sigma " + std::to_string(sigma_robust) + " px, " +
                    std::to_string(rejected) + " observations beyond " + std::to_string(thr) +
                    " px");
}

// Final statistics of a solve (its residuals at the state, per frame and
// overall; inliers = use): frames / points that are not finite, points with
// fewer than two inliers and frames with too few inliers and no inertial link
// are marked not solved (never written).
void FinalizeResult(const SolverInput& in, const SolveOptions& opt, const std::vector<bool>& linked,
                    const std::vector<bool>& use, SolveResult* result) {
  SolveResult& res = *result;
  SolveState& s = res.state;
  const int nf = int(in.frames.size());
  const size_t no = in.observations.size();
  std::vector<Eigen::Vector2d> r;
  std::vector<bool> ok;
  // Final statistics; frames / points that are not finite are not solved.
  ComputeResiduals(in, s, &r, &ok);
  std::vector<int> point_inliers(in.track_ids.size(), 0);
  for (size_t i = 0; i < no; ++i) {
    if (use[i] && ok[i]) ++point_inliers[in.observations[i].landmark_index];
  }
  for (size_t j = 0; j < s.points.size(); ++j) {
    const bool finite = std::isfinite(s.points[j][0]) && std::isfinite(s.points[j][1]) &&
                        std::isfinite(s.points[j][2]);
    if (!finite || point_inliers[j] < 2) s.point_valid[j] = false;
  }
  ComputeResiduals(in, s, &r, &ok);
  res.inlier.assign(no, false);
  std::vector<double> sum2(nf, 0.0);
  double tot2 = 0, all2 = 0;
  int nall = 0;
  for (size_t i = 0; i < no; ++i) {
    const int k = in.observations[i].frame_index;
    ++res.frames[k].observations;
    if (!ok[i]) continue;
    all2 += r[i].squaredNorm();
    ++nall;
    if (!use[i]) continue;
    res.inlier[i] = true;
    ++res.frames[k].inliers;
    sum2[k] += r[i].squaredNorm();
    tot2 += r[i].squaredNorm();
    ++res.inliers;
  }
  res.observations = int(no);
  res.rejected = res.observations - res.inliers;
  res.rms_px = res.inliers > 0 ? std::sqrt(tot2 / (2.0 * res.inliers)) : 0.0;
  res.rms_all_px = nall > 0 ? std::sqrt(all2 / (2.0 * nall)) : 0.0;
  for (int k = 0; k < nf; ++k) {
    FrameReport& f = res.frames[k];
    f.rms_px = f.inliers > 0 ? std::sqrt(sum2[k] / (2.0 * f.inliers)) : 0.0;
    bool finite = true;
    for (double x : s.T_W_B[k]) finite = finite && std::isfinite(x);
    if (!finite) {
      s.frame_valid[k] = false;
      f.note = "solution not finite";
    }
    if (s.frame_valid[k] && f.inliers < opt.min_observations_per_frame && !linked[k]) {
      s.frame_valid[k] = false;
      f.note = "too few inliers and no inertial link";
    }
    // Most of a frame's tracks disagreeing with the solution: not solved
    // (a failed solve, not an outlier-rich frame: generated outliers are 2 %).
    if (s.frame_valid[k] && f.observations >= opt.min_observations_per_frame &&
        f.inliers < opt.min_inlier_fraction * f.observations) {
      s.frame_valid[k] = false;
      f.note = "most observations disagree with the solution (" + std::to_string(f.inliers) +
               " inliers of " + std::to_string(f.observations) + ")";
    }
    f.solved = s.frame_valid[k];
    if (!f.solved) {
      res.warnings.push_back("frame " + std::to_string(f.frame) + " not solved: " + f.note);
    }
  }
  res.landmarks = int(std::count(s.point_valid.begin(), s.point_valid.end(), true));
  if (res.observations > 0 && res.inliers < opt.degraded_inlier_fraction * res.observations) {
    res.warnings.push_back("solve degraded: only " +
                           std::to_string(100.0 * res.inliers / res.observations) +
                           " % of the observations are inliers (the solution disagrees with "
                           "most tracks; check the frames not solved)");
  }
}

// Frames with an inertial window on either side (covered by the stream).
std::vector<bool> ImuLinked(const SolverInput& in, const SolveOptions& opt) {
  const int nf = int(in.frames.size());
  std::vector<bool> linked(nf, false);
  if (!opt.use_imu) return linked;
  const FrameWindows win0 = PreintegrateFrameWindows(in, opt.imu_noise, 0.0);
  for (int k = 0; k < nf; ++k) {
    linked[k] = (k > 0 && win0.valid[k - 1]) || (k + 1 < nf && win0.valid[k]);
  }
  return linked;
}

}  // namespace

SE3d CameraPose(const SolverInput& input, const SolveState& state, int k) {
  return SE3d::FromData(state.T_W_B[k].data()) * input.frames[k].T_B_C;
}

namespace {

int KeyframeStride(const SolveOptions& opt, const SolverInput& in) {
  if (opt.keyframe_stride > 0) return opt.keyframe_stride;
  if (int(in.frames.size()) <= opt.keyframe_auto_frames || in.track_ids.empty()) return 1;
  std::vector<double> len(in.track_ids.size(), 0.0);
  for (const Observation& o : in.observations) len[o.landmark_index] += 1.0;
  const double stride = std::round(MedianOf(len) / std::max(1.0, opt.keyframe_track_span));
  return int(std::clamp(stride, 2.0, 16.0));
}

// Long shots: the solve on the keyframes, then every frame (solver/keyframes.h).
Result<SolveResult> SolveKeyframed(const SolverInput& in, const SolveOptions& opt, int stride) {
  const auto t_all = Clock::now();
  const int nf = int(in.frames.size());
  const size_t no = in.observations.size();
  const std::vector<int> kf = SelectKeyframes(nf, stride);
  Progress(opt, "long shot: solving " + std::to_string(kf.size()) + " keyframes (every " +
                    std::to_string(stride) + " frames), then all " + std::to_string(nf) +
                    " frames");
  const SolverInput kin = SubsetFrames(in, kf);
  SolveOptions ko = opt;
  ko.keyframe_stride = 1;
  if (opt.progress) ko.progress = [&opt](const std::string& m) { opt.progress("keyframes: " + m); };
  auto kr = SolveLoaded(kin, ko);
  if (!kr.ok()) return Result<SolveResult>::Fail(kr.error());

  SolveResult res;
  for (const auto& w : in.warnings) res.warnings.push_back(w);
  for (const auto& w : kr->warnings) res.warnings.push_back("keyframes: " + w);
  for (const auto& t : kr->timings) {
    if (t.stage != "total") res.timings.push_back(t);
  }
  res.td_sigma_s = kr->td_sigma_s;
  res.bias_sigma = kr->bias_sigma;
  res.scale_sigma_rel = kr->scale_sigma_rel;
  res.tilt_sigma_rad = kr->tilt_sigma_rad;
  res.covariance_ok = kr->covariance_ok;
  res.ceres_iterations = kr->ceres_iterations;
  res.final_cost = kr->final_cost;
  res.keyframe_stride = stride;
  res.keyframes = int(kf.size());
  res.imu_noise_estimated = kr->imu_noise_estimated;
  res.imu_noise_scale_accel = kr->imu_noise_scale_accel;
  res.imu_noise_scale_gyro = kr->imu_noise_scale_gyro;
  res.imu_noise_scale_rel_sigma_accel = kr->imu_noise_scale_rel_sigma_accel;
  res.imu_noise_scale_rel_sigma_gyro = kr->imu_noise_scale_rel_sigma_gyro;
  res.imu_noise_estimate_accel = kr->imu_noise_estimate_accel;
  res.imu_noise_estimate_gyro = kr->imu_noise_estimate_gyro;
  double sigma = kr->noise_px;
  // The densify at the keyframe solve's IMU noise (estimated or assumed).
  SolveOptions dopt = opt;
  dopt.imu_noise =
      ScaledImuNoise(opt.imu_noise, {kr->imu_noise_scale_accel, kr->imu_noise_scale_gyro});

  // Every frame's state from the keyframes: keyframes copied; a frame in
  // between predicted by the IMU from the previous solved keyframe (biases
  // interpolated between the two keyframes), or a copy of the nearest solved
  // keyframe's pose when there is no inertial link.
  const auto t0 = Clock::now();
  SolveState& s = res.state;
  const SolveState& ks = kr->state;
  s.td_s = ks.td_s;
  s.points = ks.points;
  s.point_valid = ks.point_valid;
  s.T_W_B.assign(nf, {});
  s.v_W.assign(nf, {});
  s.bias.assign(nf, {});
  s.frame_valid.assign(nf, false);
  std::vector<int> prev_kf(nf, -1), next_kf(nf, -1);  // solved keyframes, as sub-shot indices
  for (int m = 0, n = 0, last = -1; m < nf; ++m) {
    for (; n < int(kf.size()) && kf[n] <= m; ++n) {
      if (ks.frame_valid[n]) last = n;
    }
    prev_kf[m] = last;
  }
  for (int m = nf - 1, n = int(kf.size()) - 1, last = -1; m >= 0; --m) {
    for (; n >= 0 && kf[n] >= m; --n) {
      if (ks.frame_valid[n]) last = n;
    }
    next_kf[m] = last;
  }
  // Keyframe a's bias was estimated when the stream covers the keyframe
  // window a -> a + 1 (else it is the initial value; the last frame's).
  const int64_t td_ns = int64_t(std::llround(s.td_s * 1e9));
  auto covered = [&](int a, int b) {
    return opt.use_imu && a >= 0 && b > a &&
           CoversWindow(in.imu.accel, in.imu.gyro, kin.frames[a].poll_ns + td_ns,
                        kin.frames[b].poll_ns + td_ns);
  };
  for (int k = 0; k < nf; ++k) {
    const int a = prev_kf[k], b = next_kf[k];
    const int src = a >= 0 ? a : b;
    if (src < 0) continue;
    s.frame_valid[k] = true;
    // Biases: linear between two keyframes joined by a window, else the
    // previous keyframe's.
    double w = 0;
    if (a >= 0 && b > a && covered(a, b)) w = double(k - kf[a]) / double(kf[b] - kf[a]);
    for (int i = 0; i < 6; ++i) s.bias[k][i] = (1 - w) * ks.bias[src][i] + w * (b >= 0 ? ks.bias[b][i] : 0.0);
    s.T_W_B[k] = ks.T_W_B[src];
    s.v_W[k] = ks.v_W[src];
    if (!opt.use_imu && a >= 0 && b > a) {
      // No inertial prediction: the pose interpolated between the keyframes
      // (rotation along the geodesic, translation linear).
      const SE3d Ta = SE3d::FromData(ks.T_W_B[a].data());
      const SE3d Tb = SE3d::FromData(ks.T_W_B[b].data());
      const double u = double(k - kf[a]) / double(kf[b] - kf[a]);
      const SO3d R = Ta.so3() * SO3d::exp(u * (Ta.so3().inverse() * Tb.so3()).log());
      SE3d(R, (1 - u) * Ta.translation() + u * Tb.translation()).WriteData(s.T_W_B[k].data());
    }
  }
  if (opt.use_imu) {
    const FrameWindows win = PreintegrateFrameWindows(in, opt.imu_noise, s.td_s, s.bias);
    for (int k = 1; k < nf; ++k) {
      const int a = prev_kf[k];
      if (a < 0 || kf[a] == k || prev_kf[k - 1] != a || !win.valid[k - 1]) continue;
      SE3d T;
      Eigen::Vector3d v;
      PropagateState(win.pim[k - 1], GravityW(), SE3d::FromData(s.T_W_B[k - 1].data()),
                     Eigen::Vector3d(s.v_W[k - 1].data()), &T, &v);
      T.WriteData(s.T_W_B[k].data());
      for (int i = 0; i < 3; ++i) s.v_W[k][i] = v[i];
    }
  }
  const std::vector<bool> linked = ImuLinked(in, opt);
  std::vector<int> nobs_frame(nf, 0);
  for (const auto& o : in.observations) ++nobs_frame[o.frame_index];
  res.frames.resize(nf);
  for (int k = 0; k < nf; ++k) {
    res.frames[k].frame = in.frames[k].frame;
    if (!s.frame_valid[k]) {
      res.frames[k].note = "no solved keyframe";
    } else if (nobs_frame[k] < opt.min_observations_per_frame && !linked[k]) {
      s.frame_valid[k] = false;
      res.frames[k].note = "too few observations and no inertial link";
    }
  }

  // Densify, densify_rounds times: a motion-only adjustment of all frames
  // (landmarks held), rejection over all observations, structure-only
  // refinement of every landmark from all its observations (the landmarks
  // the keyframes did not see are triangulated there); then the final
  // rejection.
  auto camera_poses = [&]() {
    std::vector<SE3d> T(nf);
    for (int k = 0; k < nf; ++k) T[k] = CameraPose(in, s, k);
    return T;
  };
  std::vector<bool> use;
  {
    std::vector<Eigen::Vector2d> r;
    ComputeResiduals(in, s, &r, &use);  // the keyframe landmarks that project
  }
  const int rounds = std::max(1, opt.densify_rounds);
  for (int round = 0; round < rounds; ++round) {
    if (round > 0) RejectOutliers(in, s, opt, &use, &sigma);
    // Points held up to one similarity (scale and tilt: all frames' inertial
    // data re-estimate them), which is then applied to every point.
    double sim[3] = {1.0, 0.0, 0.0};
    const BaOutcome o = BundleAdjust(in, dopt, sigma, use, false, &s, &res.warnings, true,
                                     opt.use_imu ? sim : nullptr);
    if (opt.use_imu) {
      const int f0 = int(std::find(s.frame_valid.begin(), s.frame_valid.end(), true) -
                         s.frame_valid.begin());
      const Eigen::Vector3d c(s.T_W_B[f0][4], s.T_W_B[f0][5], s.T_W_B[f0][6]);
      for (size_t j = 0; j < s.points.size(); ++j) {
        if (!s.point_valid[j]) continue;
        const Eigen::Vector3d q =
            SimilarityTransformPoint(sim, c, Eigen::Vector3d(s.points[j].data()));
        for (int a = 0; a < 3; ++a) s.points[j][a] = q[a];
      }
      std::ostringstream m;
      m << "densify " << round + 1 << ": structure scale 1 " << std::showpos << sim[0] - 1.0
        << std::noshowpos << ", tilt "
        << std::hypot(sim[1], sim[2]) * 180.0 / M_PI << " deg";
      Progress(opt, m.str());
    }
    res.ceres_iterations += o.iterations;
    Progress(opt, "densify " + std::to_string(round + 1) + ": all frames, " + o.message);
    if (opt.use_imu) ProgressInertialChi2(in, dopt, s, "densify: ");
    if (!o.usable) return Result<SolveResult>::Fail("solve: Ceres failed: " + o.message);
    RejectOutliers(in, s, opt, &use, &sigma);
    std::vector<bool> candidate = use;  // inliers, and every observation of an unsolved landmark
    for (size_t i = 0; i < no; ++i) {
      if (!s.point_valid[in.observations[i].landmark_index]) candidate[i] = true;
    }
    const int npts = RefinePoints(in, camera_poses(), s.frame_valid, candidate, sigma,
                                  opt.huber_sigmas, opt.num_threads, &s.points, &s.point_valid);
    Progress(opt, "densify " + std::to_string(round + 1) + ": " + std::to_string(npts) +
                      " landmarks from all frames");
  }
  RejectOutliers(in, s, opt, &use, &sigma);
  res.noise_px = sigma;
  res.timings.push_back({"densify", Seconds(t0)});
  FinalizeResult(in, opt, linked, use, &res);
  res.timings.push_back({"total", Seconds(t_all)});
  return res;
}

}  // namespace

Result<SolveResult> SolveLoaded(const SolverInput& in, const SolveOptions& opt) {
  const int stride = KeyframeStride(opt, in);
  if (stride > 1) return SolveKeyframed(in, opt, stride);
  SolveResult res;
  const auto t_all = Clock::now();
  const int nf = int(in.frames.size());
  const size_t no = in.observations.size();
  for (const auto& w : in.warnings) res.warnings.push_back(w);
  if (opt.use_imu && !in.has_imu) {
    return Result<SolveResult>::Fail("solve: the shot has no inertial stream; use --no-imu");
  }

  // Initialisation.
  auto t0 = Clock::now();
  Progress(opt, opt.use_imu ? "init: gyro rotations, vision structure, inertial alignment"
                           : "init: vision only (chained rotations, ray bundle adjustment)");
  InitReport init;
  SolveState& s = res.state;
  const Status st = InitializeStates(in, opt, &s, &init);
  if (!st.ok()) return Result<SolveResult>::Fail(st.error());
  for (const auto& w : init.warnings) res.warnings.push_back(w);
  res.timings.push_back({"init", Seconds(t0)});
  {
    std::ostringstream m;
    m << "init: vision ray RMS " << init.vision_rms_px << " px";
    if (opt.use_imu) {
      m << ", joint " << init.joint_rms_px << " px; " << init.imu_windows << " IMU windows ("
        << init.uncovered_windows << " not covered), scale " << init.scale << ", |g| "
        << init.gravity_norm << ", b_a " << init.accel_bias.transpose() << " m/s^2";
    }
    m << ", median depth " << init.median_depth_m << " m, median parallax " << init.parallax_deg
      << " deg";
    Progress(opt, m.str());
  }
  if (init.parallax_deg < 0.5) {
    res.warnings.push_back("little parallax (median " + std::to_string(init.parallax_deg) +
                           " deg): depths and translation are weakly observed");
  }

  // Frames that cannot be solved: no IMU link and too few observations.
  std::vector<int> nobs_frame(nf, 0);
  for (const auto& o : in.observations) ++nobs_frame[o.frame_index];
  const std::vector<bool> linked = ImuLinked(in, opt);
  res.frames.resize(nf);
  for (int k = 0; k < nf; ++k) {
    res.frames[k].frame = in.frames[k].frame;
    if (nobs_frame[k] < opt.min_observations_per_frame && !linked[k]) {
      s.frame_valid[k] = false;
      res.frames[k].note = "too few observations and no inertial link";
    }
  }

  // Observations usable at the initial state.
  std::vector<Eigen::Vector2d> r;
  std::vector<bool> ok;
  ComputeResiduals(in, s, &r, &ok);
  std::vector<bool> use = ok;

  double sigma = opt.noise_px > 0 ? opt.noise_px : opt.initial_noise_px;
  // Stage 1: solve from the initialisation (the outlier rounds below rebuild
  // the problem, i.e. relinearise the preintegration at the new biases and td).
  t0 = Clock::now();
  for (int pass = 0; pass < 1; ++pass) {
    const BaOutcome o = BundleAdjust(in, opt, sigma, use, false, &s, &res.warnings);
    res.ceres_iterations += o.iterations;
    Progress(opt, "solve " + std::to_string(pass + 1) + ": " + o.message);
    if (!o.usable) return Result<SolveResult>::Fail("solve: Ceres failed: " + o.message);
    ComputeResiduals(in, s, &r, &ok);
    for (size_t i = 0; i < no; ++i) use[i] = use[i] && ok[i];
  }
  res.timings.push_back({"bundle_adjustment", Seconds(t0)});

  // Stage 2: outlier rejection rounds, then (IMU noise estimation) re-solves
  // at the estimated noise until the factors settle (solver/imu_weights.h).
  // Every solve from the last outlier round on may be the final one: each
  // computes the covariance.
  t0 = Clock::now();
  BaOutcome last;
  const int rounds = std::max(1, opt.outlier_rounds);
  const bool vce = opt.use_imu && opt.estimate_imu_noise;
  ImuNoiseScale scale;     // factors of the next solve
  VceUpdate est;           // the estimate from the last solve
  SolveOptions ropt = opt;  // opt with the scaled IMU noise
  for (int round = 0; round < rounds + (vce ? std::max(0, opt.imu_noise_iterations) : 0); ++round) {
    if (round < rounds) {
      if (opt.use_imu) ProgressInertialChi2(in, ropt, s, "");
      RejectOutliers(in, s, opt, &use, &sigma);
    } else if (!est.ok ||
               (std::abs(est.scale.accel / scale.accel - 1.0) < opt.imu_noise_tolerance &&
                std::abs(est.scale.gyro / scale.gyro - 1.0) < opt.imu_noise_tolerance)) {
      break;  // settled: the last solve's noise is the estimate
    }
    if (est.ok) scale = est.scale;
    ropt.imu_noise = ScaledImuNoise(opt.imu_noise, scale);
    // Estimated from the last outlier round on (the final inliers; each
    // estimate needs the whole marginal covariance).
    VceSums sums;
    const bool estimate = vce && round + 1 >= rounds;
    last = BundleAdjust(in, ropt, sigma, use, round + 1 >= rounds && opt.compute_covariance, &s,
                        &res.warnings, false, nullptr, estimate ? &sums : nullptr);
    res.ceres_iterations += last.iterations;
    Progress(opt, "re-solve " + std::to_string(round + 1) + ": " + last.message);
    if (!last.usable) return Result<SolveResult>::Fail("solve: Ceres failed: " + last.message);
    if (estimate && sums.blocks > 0) {
      est = UpdateVarianceFactors(scale, sums, opt.imu_noise_scale_min, opt.imu_noise_scale_max);
      Progress(opt, "IMU noise variance factors (solved with accel " + std::to_string(scale.accel) +
                        ", gyro " + std::to_string(scale.gyro) + "): " + DescribeVceUpdate(est));
    } else if (estimate) {
      est = VceUpdate{};
    }
  }
  res.imu_noise_estimated = vce && est.ok;
  res.imu_noise_scale_accel = scale.accel;
  res.imu_noise_scale_gyro = scale.gyro;
  res.imu_noise_scale_rel_sigma_accel = est.rel_sigma.accel;
  res.imu_noise_scale_rel_sigma_gyro = est.rel_sigma.gyro;
  if (est.ok) {
    res.imu_noise_estimate_accel = est.scale.accel;
    res.imu_noise_estimate_gyro = est.scale.gyro;
  }
  res.timings.push_back({"outliers_and_resolve", Seconds(t0)});
  res.final_cost = last.cost;
  res.td_sigma_s = last.td_sigma;
  res.bias_sigma = last.bias_sigma;
  res.scale_sigma_rel = last.scale_sigma_rel;
  res.tilt_sigma_rad = last.tilt_sigma_rad;
  res.covariance_ok = last.covariance_ok;
  res.noise_px = sigma;

  FinalizeResult(in, opt, linked, use, &res);
  res.timings.push_back({"total", Seconds(t_all)});
  return res;
}

Result<SolveResult> SolveShot(const std::string& shot_dir, const SolveOptions& options,
                              SolverInput* input_out) {
  const auto t0 = Clock::now();
  SolverInputOptions io;
  io.lens.camera.pupil_shift = options.pupil_shift;
  io.lens.fixed_focus = options.fixed_focus;
  io.load_imu = options.use_imu;  // --no-imu: kdi.bin is not read at all
  io.tracks_path = options.tracks_path;
  Progress(options, "loading " + shot_dir);
  auto in = LoadSolverInput(shot_dir, io);
  if (!in.ok()) return Result<SolveResult>::Fail(in.error());
  const double load_s = Seconds(t0);
  {
    std::ostringstream m;
    m << "loaded " << in->frames.size() << " frames, " << in->track_ids.size() << " tracks, "
      << in->observations.size() << " observations, " << in->imu.accel.size() << " accel / "
      << in->imu.gyro.size() << " gyro samples";
    Progress(options, m.str());
  }
  auto res = SolveLoaded(in.value(), options);
  if (res.ok()) res->timings.insert(res->timings.begin(), {"load", load_s});
  if (input_out) *input_out = std::move(in.value());
  return res;
}

}  // namespace pt
