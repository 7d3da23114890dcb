#include "solver/resect.h"

#include <algorithm>
#include <memory>

#include "ceres/ceres.h"
#include "lie/manifold.h"
#include "solver/residuals.h"

namespace pt {

namespace {

// Inliers of frame k's observations `obs` at pose T_W_B (data of SE3d).
int CountInliers(const SolverInput& in, const SolveState& s, int k, const std::vector<size_t>& obs,
                 const std::array<double, 7>& T_W_B, double thr_px) {
  const SE3d T_W_C = SE3d::FromData(T_W_B.data()) * in.frames[k].T_B_C;
  const SE3d T_C_W = T_W_C.inverse();
  int n = 0;
  for (size_t i : obs) {
    const Observation& o = in.observations[i];
    const Eigen::Vector3d p_C = T_C_W * Eigen::Vector3d(s.points[o.landmark_index].data());
    Eigen::Vector2d uv;
    if (!in.cameras[k].Project(p_C, &uv)) continue;
    if ((uv - o.uv).norm() <= thr_px) ++n;
  }
  return n;
}

// Pose-only fit of frame k from `start` (Huber at `huber_px`).
std::array<double, 7> FitPose(const SolverInput& in, const SolveState& s, int k,
                              const std::vector<size_t>& obs, std::array<double, 7> start,
                              double sigma_px, double huber_px) {
  ceres::Problem::Options po;
  ceres::Problem problem(po);
  problem.AddParameterBlock(start.data(), 7, new SE3Manifold);
  std::vector<std::array<double, 3>> pts;
  pts.reserve(obs.size());
  for (size_t i : obs) pts.push_back(s.points[in.observations[i].landmark_index]);
  for (size_t n = 0; n < obs.size(); ++n) {
    const Observation& o = in.observations[obs[n]];
    problem.AddParameterBlock(pts[n].data(), 3);
    problem.SetParameterBlockConstant(pts[n].data());
    problem.AddResidualBlock(
        new ReprojectionCostAnalytic(&in.cameras[k], in.frames[k].T_B_C.inverse(), o.uv, sigma_px),
        new ceres::HuberLoss(huber_px / sigma_px), start.data(), pts[n].data());
  }
  ceres::Solver::Options so;
  so.max_num_iterations = 50;
  so.num_threads = 1;
  so.linear_solver_type = ceres::DENSE_QR;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary sum;
  ceres::Solve(so, &problem, &sum);
  return start;
}

}  // namespace

ResectOutcome ResectFrames(const SolverInput& in, const SolveOptions& opt,
                           const std::vector<bool>& needs, double points_sigma_px,
                           SolveState* state) {
  ResectOutcome out;
  SolveState& s = *state;
  const int nf = int(in.frames.size());
  // Views of each point over the frames in use.
  std::vector<int> views(in.track_ids.size(), 0);
  for (const Observation& o : in.observations) {
    if (s.frame_valid[o.frame_index]) ++views[o.landmark_index];
  }
  std::vector<std::vector<size_t>> by_frame(nf);
  for (size_t i = 0; i < in.observations.size(); ++i) {
    const Observation& o = in.observations[i];
    if (!needs[o.frame_index] || !s.point_valid[o.landmark_index]) continue;
    if (views[o.landmark_index] - 1 < kResectMinOtherViews) continue;
    by_frame[o.frame_index].push_back(i);
  }
  const double sigma = opt.model.StartNoisePx();
  const double thr = opt.outliers.threshold * std::max(sigma, points_sigma_px);
  for (int k = 1; k < nf; ++k) {
    if (!needs[k] || !s.frame_valid[k]) continue;
    const std::vector<size_t>& obs = by_frame[k];
    if (int(obs.size()) < opt.outliers.min_observations_per_frame) continue;
    ++out.frames_tried;
    const int before = CountInliers(in, s, k, obs, s.T_W_B[k], thr);
    std::array<double, 7> best = s.T_W_B[k];
    int best_n = before;
    std::vector<std::array<double, 7>> starts = {s.T_W_B[k]};
    if (s.frame_valid[k - 1]) starts.push_back(s.T_W_B[k - 1]);
    for (const auto& start : starts) {
      std::array<double, 7> T = FitPose(in, s, k, obs, start, sigma, kResectWideHuberPx);
      T = FitPose(in, s, k, obs, T, sigma, opt.ba.huber_sigmas * sigma);
      bool finite = true;
      for (double x : T) finite = finite && std::isfinite(x);
      if (!finite) continue;
      const int n = CountInliers(in, s, k, obs, T, thr);
      if (n > best_n) {
        best_n = n;
        best = T;
      }
    }
    if (best_n > before) {
      s.T_W_B[k] = best;
      ++out.frames_replaced;
      out.lines.push_back("frame " + std::to_string(in.frames[k].frame) + ": " +
                          std::to_string(before) + " -> " + std::to_string(best_n) +
                          " inliers of " + std::to_string(obs.size()));
    }
  }
  return out;
}

}  // namespace pt
