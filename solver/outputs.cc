#include "solver/outputs.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/csv.h"

namespace pt {
namespace {

// Non-finite -> null in JSON (never NaN in a file).
nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

}  // namespace

Status WriteText(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  if (!f) return Status::Fail(path + ": cannot open for writing");
  f << text;
  f.close();
  if (!f) return Status::Fail(path + ": write failed");
  return Status::Ok();
}

Status WriteCameraCsv(const std::string& path, const SolverInput& in, const SolveResult& res) {
  std::string s = "frame,time_s,tx,ty,tz,qw,qx,qy,qz\n";
  char buf[256];
  for (size_t k = 0; k < in.frames.size(); ++k) {
    if (!res.state.frame_valid[k]) continue;
    const SE3d T = CameraPose(in, res.state, int(k));
    Eigen::Quaterniond q = T.unit_quaternion();
    if (q.w() < 0) q.coeffs() *= -1.0;
    const double t = double(in.frames[k].poll_ns) * 1e-9 + res.state.td_s;
    const Eigen::Vector3d p = T.translation();
    const double vals[8] = {t, p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z()};
    bool finite = true;
    for (double v : vals) finite = finite && std::isfinite(v);
    if (!finite) continue;  // SolveLoaded marks such frames unsolved; belt and braces
    std::snprintf(buf, sizeof(buf), "%lld,%.9f,%.10f,%.10f,%.10f,%.12f,%.12f,%.12f,%.12f\n",
                  in.frames[k].frame, t, p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z());
    s += buf;
  }
  return WriteText(path, s);
}

Status WritePointsCsv(const std::string& path, const SolverInput& in, const SolveResult& res) {
  std::string s = "point,x,y,z\n";
  char buf[160];
  for (size_t j = 0; j < in.track_ids.size(); ++j) {
    if (!res.state.point_valid[j]) continue;
    const auto& p = res.state.points[j];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) continue;
    std::snprintf(buf, sizeof(buf), "%lld,%.10f,%.10f,%.10f\n", in.track_ids[j], p[0], p[1], p[2]);
    s += buf;
  }
  return WriteText(path, s);
}

// ~205 lines on purpose: report.json written top to bottom, one block per
// section (format, options, frames, verdict, residuals, ...) in
// the order they appear in the file; the contract is FORMATS.md ("A
// solve's output folder").
Status WriteReportJson(const std::string& path, const SolverInput& in, const SolveResult& res,
                       const SolveOptions& opt) {
  nlohmann::json j;
  j["format"] = "pupiltrack-solve-report/1";
  j["shot"] = in.shot_dir;
  j["options"] = {{"imu", opt.use_imu},
                  {"pupil_shift", opt.input.pupil_shift},
                  {"fixed_focus", opt.input.fixed_focus},
                  {"threads", opt.num_threads},
                  {"ceres_threads", opt.ceres_threads},
                  {"noise_px_given", Num(opt.model.noise_px)}};
  int solved = 0;
  for (const auto& f : res.frames) solved += f.solved ? 1 : 0;
  j["frames"] = {{"total", int(res.frames.size())}, {"solved", solved}};
  {
    // The verdict first among the results (solver/verdict.h).
    const SolveVerdict& v = res.verdict;
    nlohmann::json reasons = nlohmann::json::array();
    for (const VerdictReason& r : v.reasons) {
      nlohmann::json e = {{"check", r.check}, {"level", VerdictName(r.level)},
                          {"message", r.message}};
      if (!r.frames.empty()) e["frames"] = r.frames;
      reasons.push_back(e);
    }
    j["verdict"] = {
        {"level", VerdictName(v.level)},
        {"exit_code", VerdictExitCode(v.level)},
        {"reasons", reasons},
        {"not_determined", v.not_determined},
        {"figures",
         {{"frames_solved", v.frames_solved},
          {"frames_total", v.frames_total},
          {"inlier_fraction", Num(v.inlier_fraction)},
          {"rms_px", Num(v.rms_px)},
          {"median_parallax_deg", Num(v.median_parallax_deg)},
          {"points_checked", v.points_checked},
          {"points_behind_camera", v.points_behind},
          {"points_depth_undetermined", v.points_depth_undetermined},
          {"points_depth_undetermined_ids", v.depth_undetermined_ids},
          {"camera_path_m", Num(v.path_length_m)},
          {"rotation_span_deg", Num(v.rotation_span_deg)},
          {"position_span_m", Num(v.position_span_m)},
          {"static_camera", v.static_camera},
          {"max_speed_m_s", Num(v.max_speed_mps)}}},
        {"note",
         "good (exit 0): every check passed; degraded (exit 2): solved, usable with care, the "
         "reasons say what is weak; failed (exit 3): not a camera solve, outputs kept for "
         "inspection. docs/solver.md \"Verdict and exit codes\""}};
  }
  j["residuals"] = {{"rms_px", Num(res.rms_px)},
                    {"rms_all_px", Num(res.rms_all_px)},
                    {"rms_note", "per-axis RMS of (u, v) residuals, pixels"},
                    {"noise_px_used", Num(res.noise_px)},
                    {"observations", res.observations},
                    {"inliers", res.inliers},
                    {"rejected", res.rejected}};
  if (!res.residual_hist_counts.empty()) {
    nlohmann::json edges = nlohmann::json::array();
    for (double e : res.residual_hist_edges_px) edges.push_back(Num(e));
    j["residual_histogram"] = {
        {"bin_edges_px", edges},
        {"counts", res.residual_hist_counts},
        {"note",
         "inlier observations by the norm of their 2D residual |r| (px): counts[i] for "
         "bin_edges_px[i] <= |r| < bin_edges_px[i + 1], the last bin closed"}};
  }
  j["landmarks"] = res.landmarks;
  if (!res.segments.empty()) {
    nlohmann::json segs = nlohmann::json::array();
    for (const SegmentSolve& seg : res.segments) {
      const SolveResult& r = *seg.result;
      const bool here = seg.segment.label == res.segment;
      segs.push_back({{"label", seg.segment.label},
                      {"first_frame", seg.input.frames.front().frame},
                      {"last_frame", seg.input.frames.back().frame},
                      {"frames", seg.input.frames.size()},
                      {"frames_solved", r.verdict.frames_solved},
                      {"verdict", VerdictName(r.verdict.level)},
                      {"rms_px", Num(r.rms_px)},
                      {"folder", here ? std::string(".") : "segments/" + seg.segment.label},
                      {"this_solve", here}});
    }
    j["segments"] = {
        {"list", segs},
        {"note",
         "--no-imu: no tracks link the shot whole, so vision alone cannot put its parts in one "
         "frame; each segment is solved on its own, up to its own similarity (origin, rotation, "
         "scale), and they are never joined. camera.csv holds the segment with this_solve; the "
         "others are full solves in their folders (docs/solver.md \"Segments\")"}};
  }
  j["keyframes"] = {
      {"stride", res.keyframe_stride},
      {"count", res.keyframe_stride > 1 ? res.keyframes : int(in.frames.size())},
      {"note", res.keyframe_stride > 1
                   ? "long shot: solved on every stride-th frame, then densified to all frames "
                     "(docs/solver.md \"Long shots: keyframes\"); covariance from the keyframe "
                     "solve"
                   : "every frame solved jointly"}};
  // Biases: first solved frame with an inertial link, and the mean.
  nlohmann::json b;
  if (opt.use_imu) {
    int k0 = -1;
    Eigen::Matrix<double, 6, 1> mean = Eigen::Matrix<double, 6, 1>::Zero();
    int n = 0;
    for (size_t k = 0; k < in.frames.size(); ++k) {
      if (!res.state.frame_valid[k]) continue;
      if (k0 < 0) k0 = int(k);
      for (int i = 0; i < 6; ++i) mean[i] += res.state.bias[k][i];
      ++n;
    }
    if (n > 0) mean /= n;
    if (k0 >= 0) {
      const auto& bf = res.state.bias[k0];
      b["accel_first_m_s2"] = {Num(bf[0]), Num(bf[1]), Num(bf[2])};
      b["gyro_first_rad_s"] = {Num(bf[3]), Num(bf[4]), Num(bf[5])};
      b["accel_mean_m_s2"] = {Num(mean[0]), Num(mean[1]), Num(mean[2])};
      b["gyro_mean_rad_s"] = {Num(mean[3]), Num(mean[4]), Num(mean[5])};
      b["accel_first_sigma"] = {Num(res.uncertainty.bias_sigma[0]),
                                Num(res.uncertainty.bias_sigma[1]),
                                Num(res.uncertainty.bias_sigma[2])};
      b["gyro_first_sigma"] = {Num(res.uncertainty.bias_sigma[3]),
                               Num(res.uncertainty.bias_sigma[4]),
                               Num(res.uncertainty.bias_sigma[5])};
    }
    j["biases"] = b;
    j["time_offset"] = {{"td_s", Num(res.state.td_s)},
                        {"sigma_s", Num(res.uncertainty.td_sigma_s)},
                        {"note", "exposure = poll time + td, lens clock"}};
    j["gravity_tilt"] = {{"sigma_deg", Num(res.uncertainty.tilt_sigma_rad * 180.0 / M_PI)},
                         {"note", "1-sigma of the gravity direction (first frame tilt)"}};
    j["imu_noise_scale"] = {
        {"estimated", res.imu_noise_estimated},
        {"accel", Num(res.imu_noise_scale_accel)},
        {"gyro", Num(res.imu_noise_scale_gyro)},
        {"accel_last_estimate", Num(res.imu_noise_estimate_accel)},
        {"gyro_last_estimate", Num(res.imu_noise_estimate_gyro)},
        {"accel_relative_sigma", Num(res.imu_noise_scale_rel_sigma_accel)},
        {"gyro_relative_sigma", Num(res.imu_noise_scale_rel_sigma_gyro)},
        {"note",
         "variance factors (true / assumed noise variance, white noise and bias random walk) "
         "the final solve used (last_estimate: from its residuals; within 10 % when settled); "
         "estimated from the inertial residuals (variance component estimation) unless "
         "--no-imu-noise-estimation"}};
    j["scale"] = {{"relative_sigma", Num(res.uncertainty.scale_sigma_rel)},
                  {"note",
                   "1-sigma of the body distance from the first frame to the solved frame "
                   "farthest from it, over that distance (covariance of that pose; the first "
                   "is fixed by the gauge)"}};
  }
  j["covariance_ok"] = res.uncertainty.covariance_ok;
  if (opt.use_imu && res.uncertainty.covariance_ok) {
    // How well each reported scalar is determined (solver/covariance.h).
    nlohmann::json params = nlohmann::json::array();
    for (const ParameterDetermination& d : res.uncertainty.determination) {
      nlohmann::json e = {{"name", d.name}, {"sigma", Num(d.sigma)}, {"status", d.status}};
      if (!d.status_note.empty()) e["status_note"] = d.status_note;
      if (d.prior_sigma > 0) {
        e["prior_sigma"] = Num(d.prior_sigma);
        e["data_information_ratio"] = Num(d.data_information_ratio);
      }
      params.push_back(e);
    }
    nlohmann::json weak = nlohmann::json::array();
    for (const WeakDirection& w : res.uncertainty.weak_directions) {
      nlohmann::json comp = nlohmann::json::object();
      for (const auto& [name, c] : w.components) comp[name] = Num(c);
      weak.push_back({{"sigma_over_prior", Num(w.sigma_over_prior)},
                      {"data_information_ratio", Num(w.data_information_ratio)},
                      {"components_in_prior_units", comp}});
    }
    j["determination"] = {
        {"parameters", params},
        {"weak_directions", weak},
        {"landmarks_left_out", res.uncertainty.landmarks_left_out},
        {"note",
         "sigma: marginal 1-sigma (priors included; null: not determined, the information has "
         "no component along it). data_information_ratio = (prior_sigma / sigma)^2 - 1, the "
         "information the data add in units of the prior's. status: 'determined' (ratio >= 3), "
         "'weak' (the prior carries a quarter or more: ratio < 3), 'not determined' (ratio < "
         "0.1 or no information). weak_directions: combinations of td and the first-frame "
         "biases with ratio < 3 (eigenvectors of their covariance in prior units). "
         "landmarks_left_out: landmarks whose own structure is undetermined, left out of the "
         "covariance (conservative). docs/solver.md \"Covariance: stability and weak "
         "directions\""}};
  }
  if (opt.use_imu) {
    nlohmann::json windows = nlohmann::json::array();
    for (const ImuWindowReport& w : res.imu_windows) {
      windows.push_back({{"from_frame", w.from_frame},
                         {"to_frame", w.to_frame},
                         {"chi2", Num(w.chi2)},
                         {"left_out", w.left_out}});
    }
    j["imu_windows"] = windows;
    j["imu_windows_note"] =
        "per inertial window between consecutive solved frames, at the solution and the final "
        "IMU noise: chi2 = r^T Sigma^-1 r of the raw preintegration residual (9 dof, expected "
        "9 for a consistent noise model); left_out: far off (over 20 x the median), left out "
        "of the solve (docs/solver.md \"Far-off inertial windows\")";
  }
  j["ceres"] = {{"iterations", res.ceres_iterations}, {"final_cost", Num(res.final_cost)}};
  nlohmann::json t = nlohmann::json::object();
  for (const auto& s : res.timings) t[s.stage + "_s"] = Num(s.seconds);
  j["timings"] = t;
  nlohmann::json per = nlohmann::json::array();
  for (const auto& f : res.frames) {
    nlohmann::json e = {{"frame", f.frame},
                        {"observations", f.observations},
                        {"inliers", f.inliers},
                        {"rms_px", Num(f.rms_px)},
                        {"solved", f.solved}};
    if (!f.note.empty()) e["note"] = f.note;
    nlohmann::json flags = nlohmann::json::array();
    for (const VerdictReason& r : res.verdict.reasons) {
      if (std::find(r.frames.begin(), r.frames.end(), f.frame) != r.frames.end()) {
        flags.push_back(r.check);
      }
    }
    if (!flags.empty()) e["verdict_flags"] = flags;
    per.push_back(e);
  }
  j["per_frame"] = per;
  j["warnings"] = res.warnings;
  return WriteText(path, j.dump(1) + "\n");
}

namespace {
// Removes DIR/name.partial when it is a file (a folder of a temporary name
// is not one a set wrote).
void RemovePartial(const std::string& dir, const std::string& name) {
  std::error_code ec;
  const std::string p = ShotPath(dir, name + ".partial");
  if (std::filesystem::is_regular_file(std::filesystem::symlink_status(p, ec))) {
    std::filesystem::remove(p, ec);
  }
}
}  // namespace

OutputSet::~OutputSet() {
  if (committed_) return;
  std::error_code ec;
  for (const auto& n : names_) RemovePartial(dir_, n);
  // Deepest first; a folder that is not empty (files of others) stays.
  for (auto it = created_dirs_.rbegin(); it != created_dirs_.rend(); ++it) {
    std::filesystem::remove(*it, ec);
  }
  if (began_) std::filesystem::remove(ShotPath(dir_, kIncompleteMarker), ec);
}

Status OutputSet::Begin() {
  const Status st = WriteText(
      ShotPath(dir_, kIncompleteMarker),
      "pupiltrack: a run is writing into this folder; if this file stays, the run did not "
      "finish: its files are the *.partial ones, the others are of the previous complete run\n");
  if (st.ok()) began_ = true;
  return st;
}

void OutputSet::DiscardSince(size_t mark) {
  if (mark >= names_.size()) return;
  for (size_t i = mark; i < names_.size(); ++i) RemovePartial(dir_, names_[i]);
  names_.resize(mark);
  // Folders created for them stay until the set ends (removed then if empty).
}

std::string OutputSet::TempPath(const std::string& name) {
  if (std::find(names_.begin(), names_.end(), name) == names_.end()) names_.push_back(name);
  const std::string path = ShotPath(dir_, name + ".partial");
  // Missing folders of the name, outermost first (a failure shows when the
  // writer opens the file, with the file's name).
  std::vector<std::filesystem::path> missing;
  std::error_code ec;
  for (auto p = std::filesystem::path(path).parent_path(); !p.empty() && p != p.root_path();
       p = p.parent_path()) {
    if (std::filesystem::exists(p, ec)) break;
    missing.push_back(p);
  }
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    if (std::filesystem::create_directory(*it, ec)) created_dirs_.push_back(it->string());
  }
  return path;
}

Status OutputSet::Commit() {
  const std::string marker = ShotPath(dir_, kIncompleteMarker);
  std::string list = "pupiltrack: renaming a complete output set; if this file stays, the run "
                     "stopped between renames and these files may be of two runs:\n";
  for (const auto& n : names_) list += n + "\n";
  Status st = WriteText(marker, list);
  if (!st.ok()) return st;
  for (const auto& n : names_) {
    std::error_code ec;
    std::filesystem::rename(ShotPath(dir_, n + ".partial"), ShotPath(dir_, n), ec);
    if (ec) return Status::Fail(ShotPath(dir_, n) + ": cannot rename into place: " + ec.message());
  }
  std::error_code ec;
  // Folders created for names discarded since (DiscardSince), when empty.
  for (auto it = created_dirs_.rbegin(); it != created_dirs_.rend(); ++it) {
    std::filesystem::remove(*it, ec);
  }
  std::filesystem::remove(marker, ec);
  committed_ = true;
  return Status::Ok();
}

Status PrepareOutputFolder(const std::string& out_dir) {
  std::error_code ec;
  if (std::filesystem::exists(out_dir, ec) && !std::filesystem::is_directory(out_dir, ec)) {
    return Status::Fail(out_dir + ": output folder exists and is not a folder");
  }
  std::filesystem::create_directories(out_dir, ec);
  if (ec) return Status::Fail(out_dir + ": cannot create folder: " + ec.message());
  return Status::Ok();
}

Status WriteSolveOutputsTo(OutputSet* set, const SolverInput& in, const SolveResult& res,
                           const SolveOptions& opt, const std::string& prefix) {
  Status s = WriteCameraCsv(set->TempPath(prefix + "camera.csv"), in, res);
  if (!s.ok()) return s;
  s = WritePointsCsv(set->TempPath(prefix + "points.csv"), in, res);
  if (!s.ok()) return s;
  s = WriteReportJson(set->TempPath(prefix + "report.json"), in, res, opt);
  if (!s.ok()) return s;
  // The other segments of a vision-only shot solved in segments
  // (solver/segments.h), each its own solve.
  for (const SegmentSolve& seg : res.segments) {
    if (seg.segment.label == res.segment || !seg.result) continue;
    s = WriteSolveOutputsTo(set, seg.input, *seg.result, opt,
                            prefix + "segments/" + seg.segment.label + "/");
    if (!s.ok()) return s;
  }
  return Status::Ok();
}

Status WriteSolveOutputs(const std::string& out_dir, const SolverInput& in, const SolveResult& res,
                         const SolveOptions& opt) {
  Status s = PrepareOutputFolder(out_dir);
  if (!s.ok()) return s;
  OutputSet set(out_dir);
  s = WriteSolveOutputsTo(&set, in, res, opt);
  if (!s.ok()) return s;
  return set.Commit();
}

}  // namespace pt
