#include "eval/eval.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <unordered_map>


namespace pt::eval {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

// Rotation angle of R, deg (from the quaternion: well conditioned near 0).
double AngleDeg(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w())) * kRadToDeg;
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  // Linear interpolation between order statistics (type 7).
  const double h = q * double(v.size() - 1);
  const size_t lo = size_t(std::floor(h));
  const size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (h - double(lo)) * (v[hi] - v[lo]);
}

// The similarity b ~= s R a + t of the estimate onto the truth. Umeyama on
// the positions (AlignAndScore kSimilarity) fixes R only if the true
// positions span a plane: a line (dolly), a short shake or a point (nodal
// pan) leaves the rotation about the line (or all of it) to the position
// noise, and the fitted R can be anything up to 180 deg off. So: spreads =
// square roots of the eigenvalues of the true positions' covariance,
// largest first; if spreads[1] < min_spread_m, R is taken from the
// rotations instead (AlignAndScore kRigidFromRotations: chordal mean of
// Q_i R_i^T), and s, t are the least-squares fit given R:
//   s = sum (b_i - b_bar) . R (a_i - a_bar) / sum |a_i - a_bar|^2,
//   t = b_bar - s R a_bar
// (with Umeyama's R this is Umeyama's s: trace(D S) = trace(R^T N)).
struct Similarity {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double scale = 1.0;
  bool rotation_from_rotations = false;
};

Similarity FitSimilarity(const std::vector<CameraRow>& est, const std::vector<CameraRow>& tru,
                         const Eigen::Vector3d& spreads, double min_spread_m) {
  Similarity sim;
  if (spreads(1) >= min_spread_m) {
    const TrajectoryScore s = AlignAndScore(est, tru, AlignMode::kSimilarity, min_spread_m);
    sim.R = s.R;
    sim.t = s.t;
    sim.scale = s.scale;
    return sim;
  }
  sim.R = AlignAndScore(est, tru, AlignMode::kRigidFromRotations, min_spread_m).R;
  sim.rotation_from_rotations = true;
  Eigen::Vector3d ma = Eigen::Vector3d::Zero(), mb = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < est.size(); ++i) {
    ma += est[i].t;
    mb += tru[i].t;
  }
  ma /= double(est.size());
  mb /= double(est.size());
  double num = 0, den = 0;
  for (size_t i = 0; i < est.size(); ++i) {
    num += (tru[i].t - mb).dot(sim.R * (est[i].t - ma));
    den += (est[i].t - ma).squaredNorm();
  }
  sim.scale = den > 0 ? num / den : 1.0;
  sim.t = mb - sim.scale * (sim.R * ma);
  return sim;
}

// Square roots of the eigenvalues of the positions' covariance, largest first (m).
Eigen::Vector3d PrincipalSpreads(const std::vector<CameraRow>& rows) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const CameraRow& c : rows) mean += c.t;
  mean /= double(rows.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const CameraRow& c : rows) C += (c.t - mean) * (c.t - mean).transpose();
  C /= double(rows.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  const Eigen::Vector3d ev = es.eigenvalues();  // ascending
  return Eigen::Vector3d(std::sqrt(std::max(0.0, ev(2))), std::sqrt(std::max(0.0, ev(1))),
                         std::sqrt(std::max(0.0, ev(0))));
}

}  // namespace

EvalResult ScoreTrajectory(const std::vector<CameraRow>& estimate,
                           const std::vector<CameraRow>& truth, bool vision_only,
                           double min_spread_m) {
  EvalResult r;
  r.vision_only = vision_only;
  r.min_spread_m = min_spread_m;
  r.solve_frames = int(estimate.size());
  r.truth_frames = int(truth.size());
  std::map<long long, const CameraRow*> by_frame;
  for (const CameraRow& c : truth) by_frame[c.frame] = &c;
  std::vector<CameraRow> est, tru;
  for (const CameraRow& e : estimate) {
    auto it = by_frame.find(e.frame);
    if (it == by_frame.end()) continue;
    est.push_back(e);
    tru.push_back(*it->second);
  }
  if (est.size() < 3) throw std::invalid_argument("ScoreTrajectory: fewer than 3 common frames");
  r.position_spreads_m = PrincipalSpreads(tru);
  const Similarity sim = FitSimilarity(est, tru, r.position_spreads_m, min_spread_m);
  if (vision_only) {
    const TrajectoryScore s = AlignAndScore(est, tru, AlignMode::kSimilarity, min_spread_m);
    r.matched_frames = s.matched;
    r.path_length_m = s.path_length_m;
    r.R = sim.R;
    r.t = sim.t;
    r.scale = sim.scale;
    r.rotation_from_rotations = sim.rotation_from_rotations;
  } else {
    const TrajectoryScore s = AlignAndScore(est, tru, AlignMode::kYawTranslation, min_spread_m);
    r.matched_frames = s.matched;
    r.R = s.R;
    r.t = s.t;
    r.scale = s.scale;
    r.yaw_deg = s.yaw_deg;
    r.yaw_from_rotations = s.yaw_from_rotations;
    r.path_length_m = s.path_length_m;
  }
  // Per-frame errors from the alignment (the shape's from the best constant rotation).
  const TrajectoryScore shape = AlignAndScore(est, tru, AlignMode::kRigidFromRotations, min_spread_m);
  r.rotation_shape_rmse_deg = shape.rotation_rmse_deg;
  double sp = 0, sr = 0, sg = 0;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  for (size_t i = 0; i < est.size(); ++i) {
    FrameError f;
    f.frame = est[i].frame;
    const Eigen::Vector3d a = r.scale * (r.R * est[i].t) + r.t;
    f.position_m = (a - tru[i].t).norm();
    const Eigen::Matrix3d Re = r.R * est[i].q.toRotationMatrix();
    const Eigen::Matrix3d Rt = tru[i].q.toRotationMatrix();
    f.rotation_deg = AngleDeg(Rt.transpose() * Re);
    f.rotation_shape_deg = AngleDeg(Rt.transpose() * shape.R * est[i].q.toRotationMatrix());
    const Eigen::Vector3d ge = Re.transpose() * z, gt = Rt.transpose() * z;
    f.gravity_deg = std::atan2(ge.cross(gt).norm(), ge.dot(gt)) * kRadToDeg;
    sp += f.position_m * f.position_m;
    sr += f.rotation_deg * f.rotation_deg;
    sg += f.gravity_deg * f.gravity_deg;
    r.position_max_m = std::max(r.position_max_m, f.position_m);
    r.rotation_max_deg = std::max(r.rotation_max_deg, f.rotation_deg);
    r.gravity_max_deg = std::max(r.gravity_max_deg, f.gravity_deg);
    r.per_frame.push_back(f);
  }
  const double n = double(est.size());
  r.position_rmse_m = std::sqrt(sp / n);
  r.rotation_rmse_deg = std::sqrt(sr / n);
  r.gravity_rmse_deg = std::sqrt(sg / n);
  // Scale: from a similarity fit, when the positions span enough.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const CameraRow& c : tru) mean += c.t;
  mean /= n;
  double spread = 0;
  for (const CameraRow& c : tru) spread = std::max(spread, (c.t - mean).norm());
  if (spread >= min_spread_m) r.scale_error = 1.0 / sim.scale - 1.0;
  return r;
}

TrackAccuracy ScoreTracks(const std::vector<TrackRow>& tracks, const std::vector<TrackRow>& clean,
                          double associate_px) {
  TrackAccuracy acc;
  // Truth by frame, and by (point, frame).
  std::map<long long, std::vector<const TrackRow*>> clean_by_frame;
  std::map<std::pair<long long, long long>, Eigen::Vector2d> clean_at;
  for (const TrackRow& c : clean) {
    clean_by_frame[c.frame].push_back(&c);
    clean_at[{c.track, c.frame}] = c.uv;
  }
  // Each track's observations in frame order.
  std::map<long long, std::vector<const TrackRow*>> by_track;
  for (const TrackRow& t : tracks) by_track[t.track].push_back(&t);
  const int bins[6] = {0, 1, 5, 20, 100, -1};
  std::vector<std::vector<double>> bin_err(5);
  std::vector<double> all;
  for (auto& [id, obs] : by_track) {
    std::sort(obs.begin(), obs.end(),
              [](const TrackRow* a, const TrackRow* b) { return a->frame < b->frame; });
    acc.n_tracks++;
    const TrackRow& first = *obs.front();
    long long point = -1;
    double best = associate_px;
    auto it = clean_by_frame.find(first.frame);
    if (it != clean_by_frame.end()) {
      for (const TrackRow* c : it->second) {
        const double d = (c->uv - first.uv).norm();
        if (d <= best) {
          best = d;
          point = c->track;
        }
      }
    }
    if (point < 0) continue;
    acc.n_tracks_associated++;
    if (point == id) acc.n_tracks_id_match++;
    for (const TrackRow* o : obs) {
      auto c = clean_at.find({point, o->frame});
      if (c == clean_at.end()) {
        acc.n_without_truth++;
        continue;
      }
      const double e = (o->uv - c->second).norm();
      all.push_back(e);
      acc.max_px = std::max(acc.max_px, e);
      const long long age = o->frame - first.frame;
      for (int b = 0; b < 5; ++b) {
        if (age >= bins[b] && (bins[b + 1] < 0 || age < bins[b + 1]))
          bin_err[size_t(b)].push_back(e);
      }
    }
  }
  acc.ids_correspond =
      acc.n_tracks_associated > 0 && 2 * acc.n_tracks_id_match >= acc.n_tracks_associated;
  acc.n_observations = int(all.size());
  acc.median_px = Quantile(all, 0.5);
  acc.p95_px = Quantile(all, 0.95);
  for (int b = 0; b < 5; ++b) {
    AgeBin bin;
    bin.age_min = bins[b];
    bin.age_max = bins[b + 1];
    bin.n = int(bin_err[size_t(b)].size());
    bin.median_px = Quantile(bin_err[size_t(b)], 0.5);
    bin.p95_px = Quantile(bin_err[size_t(b)], 0.95);
    acc.by_age.push_back(bin);
  }
  return acc;
}

Result<EvalResult> EvaluateSolve(const std::string& shot_dir, const std::string& solve_dir,
                                 const EvalOptions& options) {
  using R = Result<EvalResult>;
  namespace fs = std::filesystem;
  auto truth = ReadCameraCsv((fs::path(shot_dir) / "truth" / "camera.csv").string());
  if (!truth.ok()) return R::Fail(truth.error());
  auto est = ReadCameraCsv((fs::path(solve_dir) / "camera.csv").string());
  if (!est.ok()) return R::Fail(est.error());

  // report.json (optional): vision-only flag and time offset.
  nlohmann::json report;
  const std::string report_path = (fs::path(solve_dir) / "report.json").string();
  bool have_report = false;
  if (fs::exists(report_path)) {
    std::ifstream in(report_path);
    try {
      report = nlohmann::json::parse(in);
      have_report = true;
    } catch (const std::exception& e) {
      return R::Fail(report_path + ": not valid JSON (" + e.what() + ")");
    }
  }
  bool vision_only = false;
  std::string reason;
  if (options.mode == EvalMode::kVisionOnly) {
    vision_only = true;
    reason = "--vision-only";
  } else if (options.mode == EvalMode::kImuAided) {
    reason = "--imu";
  } else if (have_report && report.contains("options") && report["options"].contains("imu") &&
             report["options"]["imu"].is_boolean()) {
    vision_only = !report["options"]["imu"].get<bool>();
    reason = std::string("report.json options.imu = ") + (vision_only ? "false" : "true");
  } else {
    reason = "default (no report.json options.imu): IMU-aided";
  }
  EvalResult r;
  try {
    r = ScoreTrajectory(*est, *truth, vision_only, options.min_spread_m);
  } catch (const std::invalid_argument&) {
    return R::Fail(solve_dir + "/camera.csv: fewer than 3 frames in common with " + shot_dir +
                   "/truth/camera.csv");
  }
  r.mode_reason = reason;

  // Time offset.
  if (have_report && report.contains("time_offset") && report["time_offset"].contains("td_s") &&
      report["time_offset"]["td_s"].is_number()) {
    r.td_estimated_s = report["time_offset"]["td_s"].get<double>();
    const std::string params_path = (fs::path(shot_dir) / "truth" / "params.json").string();
    std::ifstream in(params_path);
    if (!in) return R::Fail(params_path + ": cannot open (needed for the time-offset error)");
    try {
      const nlohmann::json p = nlohmann::json::parse(in);
      if (!p.contains("time_offset_td_s") || !p["time_offset_td_s"].is_number()) {
        return R::Fail(params_path + ": no number time_offset_td_s");
      }
      r.td_true_s = p["time_offset_td_s"].get<double>();
      r.td_error_s = *r.td_estimated_s - *r.td_true_s;
    } catch (const std::exception& e) {
      return R::Fail(params_path + ": not valid JSON (" + e.what() + ")");
    }
  }

  if (!options.tracks_path.empty()) {
    auto tracks = ReadTracksCsv(options.tracks_path);
    if (!tracks.ok()) return R::Fail(tracks.error());
    const std::string clean_path = (fs::path(shot_dir) / "truth" / "tracks_clean.csv").string();
    auto clean = ReadTracksCsv(clean_path);
    if (!clean.ok()) return R::Fail(clean.error());
    r.tracks = ScoreTracks(*tracks, *clean, options.associate_px);
  }
  return r;
}

std::string EvalJson(const EvalResult& r) {
  nlohmann::json j;
  j["format"] = "pupiltrack-eval/1";
  j["alignment"] = {{"mode", r.vision_only ? "similarity" : "yaw+translation"},
                    {"reason", r.mode_reason},
                    {"scale", r.scale},
                    {"yaw_deg", r.yaw_deg},
                    {"yaw_from_rotations", r.yaw_from_rotations},
                    {"rotation_from_rotations", r.rotation_from_rotations},
                    {"position_spreads_m",
                     {r.position_spreads_m(0), r.position_spreads_m(1), r.position_spreads_m(2)}},
                    {"t_m", {r.t.x(), r.t.y(), r.t.z()}}};
  j["frames"] = {
      {"matched", r.matched_frames}, {"solve", r.solve_frames}, {"truth", r.truth_frames}};
  j["position_rmse_m"] = r.position_rmse_m;
  j["position_max_m"] = r.position_max_m;
  j["rotation_rmse_deg"] = r.rotation_rmse_deg;
  j["rotation_max_deg"] = r.rotation_max_deg;
  j["rotation_shape_rmse_deg"] = r.rotation_shape_rmse_deg;
  j["gravity_rmse_deg"] = r.gravity_rmse_deg;
  j["gravity_max_deg"] = r.gravity_max_deg;
  j["scale_error"] = r.scale_error ? nlohmann::json(*r.scale_error) : nlohmann::json(nullptr);
  j["path_length_m"] = r.path_length_m;
  if (r.td_error_s) {
    j["time_offset"] = {
        {"estimated_s", *r.td_estimated_s}, {"true_s", *r.td_true_s}, {"error_s", *r.td_error_s}};
  }
  nlohmann::json per = nlohmann::json::array();
  for (const FrameError& f : r.per_frame) {
    per.push_back({{"frame", f.frame},
                   {"position_m", f.position_m},
                   {"rotation_deg", f.rotation_deg},
                   {"rotation_shape_deg", f.rotation_shape_deg},
                   {"gravity_deg", f.gravity_deg}});
  }
  j["per_frame"] = per;
  if (r.tracks) {
    const TrackAccuracy& t = *r.tracks;
    nlohmann::json bins = nlohmann::json::array();
    for (const AgeBin& b : t.by_age) {
      bins.push_back(
          {{"age_min", b.age_min},
           {"age_max", b.age_max < 0 ? nlohmann::json(nullptr) : nlohmann::json(b.age_max)},
           {"n", b.n},
           {"median_px", b.median_px},
           {"p95_px", b.p95_px}});
    }
    j["tracks"] = {{"n_tracks", t.n_tracks},
                   {"n_tracks_associated", t.n_tracks_associated},
                   {"n_tracks_id_match", t.n_tracks_id_match},
                   {"ids_correspond", t.ids_correspond},
                   {"n_observations", t.n_observations},
                   {"n_without_truth", t.n_without_truth},
                   {"median_px", t.median_px},
                   {"p95_px", t.p95_px},
                   {"max_px", t.max_px},
                   {"by_age", bins}};
  }
  return j.dump(1) + "\n";
}

std::string EvalSummary(const EvalResult& r) {
  char buf[512];
  std::string s;
  std::snprintf(buf, sizeof(buf),
                "%d frames matched; alignment %s (%s), scale %.6f, yaw %.4f deg\n"
                "position RMSE %.6f m, max %.6f m (path %.3f m)\n"
                "rotation RMSE %.5f deg, max %.5f deg; gravity RMSE %.5f deg, max %.5f deg\n"
                "rotation shape (a constant rotation removed) RMSE %.5f deg\n",
                r.matched_frames, r.vision_only ? "similarity" : "yaw+translation",
                r.mode_reason.c_str(), r.scale, r.yaw_deg, r.position_rmse_m, r.position_max_m,
                r.path_length_m, r.rotation_rmse_deg, r.rotation_max_deg, r.gravity_rmse_deg,
                r.gravity_max_deg, r.rotation_shape_rmse_deg);
  s += buf;
  if (r.vision_only && r.scale <= 0) {
    s += "scale <= 0: the solve's positions run against its rotations (the solve is not a "
         "similarity of the truth)\n";
  }
  if (r.rotation_from_rotations) {
    std::snprintf(buf, sizeof(buf),
                  "similarity degenerate: true positions span %.4g m, %.4g m, %.4g m (principal "
                  "axes; < 2 directions over the %.3g m limit): alignment rotation taken from "
                  "the camera rotations, scale and translation fitted to the positions\n",
                  r.position_spreads_m(0), r.position_spreads_m(1), r.position_spreads_m(2),
                  r.min_spread_m);
    s += buf;
  }
  if (r.scale_error) {
    std::snprintf(buf, sizeof(buf), "scale error %+.6f\n", *r.scale_error);
    s += buf;
  }
  if (r.td_error_s) {
    std::snprintf(buf, sizeof(buf), "time offset %.6f s (true %.6f s), error %+.6f s\n",
                  *r.td_estimated_s, *r.td_true_s, *r.td_error_s);
    s += buf;
  }
  if (r.tracks) {
    std::snprintf(buf, sizeof(buf),
                  "tracks: %d of %d associated, %d observations: median %.4f px, p95 %.4f px, "
                  "max %.3f px\n",
                  r.tracks->n_tracks_associated, r.tracks->n_tracks, r.tracks->n_observations,
                  r.tracks->median_px, r.tracks->p95_px, r.tracks->max_px);
    s += buf;
    if (!r.tracks->ids_correspond) {
      std::snprintf(buf, sizeof(buf),
                    "WARNING: only %d of %d associated track ids equal their truth point id: "
                    "these are not tracks of the truth points (e.g. image tracks from "
                    "pupiltrack track), so the figures above are distances from tracked "
                    "features to the nearest truth point's projection, not tracking "
                    "accuracy (docs/eval.md)\n",
                    r.tracks->n_tracks_id_match, r.tracks->n_tracks_associated);
      s += buf;
    }
  }
  return s;
}

}  // namespace pt::eval
