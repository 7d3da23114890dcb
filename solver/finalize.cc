#include "solver/finalize.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "solver/frame_windows.h"
#include "solver/outliers.h"

namespace pt {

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
  // Histogram of the inlier |r| (report.json residual_histogram).
  constexpr int kResidualBins = 20;
  double r_max = 0;
  for (size_t i = 0; i < no; ++i)
    if (res.inlier[i]) r_max = std::max(r_max, r[i].norm());
  res.residual_hist_edges_px.clear();
  res.residual_hist_counts.clear();
  if (r_max > 0) {
    for (int b = 0; b <= kResidualBins; ++b)
      res.residual_hist_edges_px.push_back(r_max * b / kResidualBins);
    res.residual_hist_counts.assign(kResidualBins, 0);
    for (size_t i = 0; i < no; ++i) {
      if (!res.inlier[i]) continue;
      ++res.residual_hist_counts[std::min(kResidualBins - 1,
                                          int(r[i].norm() / r_max * kResidualBins))];
    }
  }
  for (int k = 0; k < nf; ++k) {
    FrameReport& f = res.frames[k];
    f.rms_px = f.inliers > 0 ? std::sqrt(sum2[k] / (2.0 * f.inliers)) : 0.0;
    bool finite = true;
    for (double x : s.T_W_B[k]) finite = finite && std::isfinite(x);
    if (!finite) {
      s.frame_valid[k] = false;
      f.note = "solution not finite";
    }
    if (s.frame_valid[k] && f.inliers < opt.outliers.min_observations_per_frame && !linked[k]) {
      s.frame_valid[k] = false;
      f.note = "too few inliers and no inertial link";
    }
    // Most of a frame's tracks disagreeing with the solution: not solved
    // (a failed solve, not an outlier-rich frame: generated outliers are 2 %).
    if (s.frame_valid[k] && f.observations >= opt.outliers.min_observations_per_frame &&
        f.inliers < opt.outliers.min_inlier_fraction * f.observations) {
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
  if (res.observations > 0 &&
      res.inliers < opt.outliers.degraded_inlier_fraction * res.observations) {
    res.warnings.push_back("solve degraded: only " +
                           std::to_string(100.0 * res.inliers / res.observations) +
                           " % of the observations are inliers (the solution disagrees with "
                           "most tracks; check the frames not solved)");
  }
}

std::vector<bool> ImuLinked(const SolverInput& in, const SolveOptions& opt) {
  const int nf = int(in.frames.size());
  std::vector<bool> linked(nf, false);
  if (!opt.use_imu) return linked;
  const FrameWindows win0 = PreintegrateFrameWindows(in, opt.model.imu_noise, 0.0);
  for (int k = 0; k < nf; ++k) {
    linked[k] = (k > 0 && win0.valid[k - 1]) || (k + 1 < nf && win0.valid[k]);
  }
  return linked;
}

}  // namespace pt
