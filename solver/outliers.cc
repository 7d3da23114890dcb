#include "solver/outliers.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "solver/frame_windows.h"
#include "solver/imu_weights.h"
#include "solver/median.h"

namespace pt {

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
  if (opt.model.noise_px <= 0 && sigma_robust > 0) *sigma = sigma_robust;
  const double thr = opt.outliers.threshold * (sigma_robust > 0 ? sigma_robust : *sigma);
  int rejected = 0;
  for (size_t i = 0; i < no; ++i) {
    use[i] = ok[i] && r[i].norm() <= thr;
    if (!use[i]) ++rejected;
  }
  Progress(opt, "outliers: robust sigma " + std::to_string(sigma_robust) + " px, " +
                    std::to_string(rejected) + " observations beyond " + std::to_string(thr) +
                    " px");
}

ImuChi2 InertialChi2(const SolverInput& in, const SolveOptions& opt, const SolveState& s) {
  ImuChi2 c;
  const FrameWindows win =
      PreintegrateFrameWindows(in, opt.model.imu_noise, s.td_s, WindowBiases(s));
  for (const SolveWindow& w : SolveWindows(s, win)) {
    Eigen::Matrix<double, 9, 1> r;
    if (!WindowResidual(s, w, &r)) continue;
    const Eigen::LLT<Eigen::Matrix3d> lth(w.pim.cov.topLeftCorner<3, 3>());
    const Eigen::LLT<Eigen::Matrix<double, 6, 6>> lvp(w.pim.cov.bottomRightCorner<6, 6>());
    if (lth.info() != Eigen::Success || lvp.info() != Eigen::Success) continue;
    c.th += r.head<3>().dot(lth.solve(r.head<3>()));
    c.vp += r.tail<6>().dot(lvp.solve(r.tail<6>()));
    ++c.windows;
  }
  return c;
}

void ProgressInertialChi2(const SolverInput& in, const SolveOptions& opt, const SolveState& s,
                          const std::string& prefix) {
  const ImuChi2 c = InertialChi2(in, opt, s);
  if (c.windows == 0) return;
  Progress(opt, prefix + "IMU chi2 per window: rotation " + std::to_string(c.th / c.windows) +
                    ", velocity/position " + std::to_string(c.vp / c.windows) + " (" +
                    std::to_string(c.windows) + " windows)");
}

WindowRejection RejectImuWindows(const SolverInput& in, const SolveOptions& opt, SolveState* s) {
  WindowRejection out;
  const int nf = int(in.frames.size());
  const FrameWindows win =
      PreintegrateFrameWindows(in, opt.model.imu_noise, s->td_s, WindowBiases(*s));
  std::vector<std::pair<SolveWindow, double>> chi;
  // Every covered window, the ones rejected so far included.
  for (SolveWindow& w : SolveWindows(*s, win, /*with_rejected=*/true)) {
    double x = 0;
    if (WindowChi2(*s, w, &x)) chi.emplace_back(std::move(w), x);
  }
  out.windows = int(chi.size());
  s->window_rejected.assign(nf > 0 ? nf - 1 : 0, false);
  if (out.windows < kWindowRejectMinWindows) return out;
  std::vector<double> x;
  for (const auto& c : chi) x.push_back(c.second);
  out.median = MedianOf(x);
  if (!(out.median > 0)) return out;
  for (const auto& [w, xw] : chi) {
    if (xw <= kWindowRejectFactor * out.median) {
      out.largest_kept = std::max(out.largest_kept, xw / out.median);
      continue;
    }
    for (int m = w.prev; m < w.k; ++m) s->window_rejected[m] = true;
    ++out.rejected;
    std::ostringstream l;
    l << "frames " << in.frames[w.prev].frame << "-" << in.frames[w.k].frame << ": chi2 " << xw
      << " (" << xw / out.median << " x the median " << out.median << ")";
    out.lines.push_back(l.str());
  }
  return out;
}

WindowRejection ProgressWindowRejection(const SolveOptions& opt, WindowRejection r,
                                        const std::string& prefix) {
  if (r.windows > 0) {
    Progress(opt, prefix + "IMU windows: median chi2 " + std::to_string(r.median) +
                      ", largest kept " + std::to_string(r.largest_kept) + " x the median");
  }
  if (r.rejected > 0) {
    Progress(opt, prefix + "IMU windows far off: " + std::to_string(r.rejected) + " of " +
                      std::to_string(r.windows) + " left out");
    for (const auto& l : r.lines) Progress(opt, prefix + "IMU window left out: " + l);
  }
  return r;
}
void WarnWindowRejection(const WindowRejection& r, const std::string& prefix,
                         std::vector<std::string>* warnings) {
  if (r.rejected == 0) return;
  std::string m = prefix + std::to_string(r.rejected) + " of " + std::to_string(r.windows) +
                  " IMU windows left out as far off (their chi-square over " +
                  std::to_string(kWindowRejectFactor) +
                  " x the median; the frames there rest on "
                  "the tracks): ";
  for (size_t i = 0; i < r.lines.size() && i < 10; ++i) m += (i ? "; " : "") + r.lines[i];
  if (r.lines.size() > 10) m += "; ...";
  warnings->push_back(m);
}

std::vector<ImuWindowReport> ReportImuWindows(const SolverInput& in, const SolveOptions& opt,
                                              const SolveResult& res) {
  std::vector<ImuWindowReport> out;
  const SolveState& s = res.state;
  const ImuNoiseParams noise =
      ScaledImuNoise(opt.model.imu_noise, {res.imu_noise_scale_accel, res.imu_noise_scale_gyro});
  const FrameWindows win = PreintegrateFrameWindows(in, noise, s.td_s, WindowBiases(s));
  for (const SolveWindow& w : SolveWindows(s, win, /*with_rejected=*/true)) {
    ImuWindowReport e{in.frames[w.prev].frame, in.frames[w.k].frame, 0.0, false};
    if (!WindowChi2(s, w, &e.chi2)) continue;
    for (int m = w.prev; m < w.k && m < int(s.window_rejected.size()); ++m)
      e.left_out = e.left_out || s.window_rejected[m];
    out.push_back(e);
  }
  return out;
}

}  // namespace pt
