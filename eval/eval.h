// Scoring a solve against a synthetic shot's truth (`pupiltrack eval SHOT
// SOLVE_DIR`; docs/eval.md).
//
// Trajectory. SOLVE_DIR/camera.csv and SHOT/truth/camera.csv are matched by
// frame number. What the solve leaves free is aligned with eval/align.h's
// AlignAndScore (one alignment implementation in the project):
//   IMU-aided (kYawTranslation): b ~= Rz(psi) a + t
//   vision-only (kSimilarity):   b ~= s R a + t, Umeyama on the positions
//     when the true positions span a plane (second principal spread >=
//     min_spread_m); else (a line, a shake, a nodal pan: the positions leave
//     R to their noise, up to 180 deg off) R from the camera rotations
//     (kRigidFromRotations) and s, t the least-squares fit given R;
//     rotation_from_rotations says so.
// Mode: EvalOptions::mode, or (kAuto) SOLVE_DIR/report.json's options.imu
// (false: vision-only), IMU-aided when there is no report.
// Per matched frame i (a_i, R_i estimated, b_i, Q_i true; (s, R, t) the
// alignment):
//   position error  |s R a_i + t - b_i|                              m
//   rotation error  angle(Q_i^T R R_i)                               deg
//   gravity error   angle between (R R_i)^T z and Q_i^T z: the error of
//                   the world vertical seen in the camera (roll/pitch),
//                   invariant to yaw                                  deg
// Scale error: 1 / s_sim - 1 with s_sim the scale of that similarity fit
// (in both modes: the solve's distances are (1 + scale_error) times the
// true ones).
// Time offset: report.json time_offset.td_s against truth/params.json
// time_offset_td_s, when the report has one.
//
// Tracks (optional, a tracks.csv of the shot's truth point ids: the shot's
// own tracks.csv or tracks derived from it; see TrackAccuracy::ids_correspond
// for image tracks): each track is associated with the truth
// point whose clean projection (truth/tracks_clean.csv) is nearest to the
// track's first observation, within `associate_px`; its error at each frame
// is the distance to that point's clean projection there. Statistics: median
// and 95th percentile over all observations, and by track age (frames since
// the track's first observation) in bins [0,1) [1,5) [5,20) [20,100)
// [100,inf). Observations without a truth projection of their point at that
// frame, and tracks with no truth point within associate_px, are counted.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/result.h"
#include "core/tracks_csv.h"
#include "eval/align.h"

namespace pt::eval {

enum class EvalMode { kAuto, kImuAided, kVisionOnly };

struct EvalOptions {
  EvalMode mode = EvalMode::kAuto;
  std::string tracks_path;     // empty: no track accuracy
  double associate_px = 3.0;   // track -> truth point association radius
  double min_spread_m = 0.05;  // AlignAndScore's nodal-pan threshold
};

struct FrameError {
  long long frame = 0;
  double position_m = 0, rotation_deg = 0, gravity_deg = 0;
  // The rotation error after the best constant rotation (rotation_shape_rmse_deg's alignment).
  double rotation_shape_deg = 0;
};

struct AgeBin {
  int age_min = 0, age_max = 0;  // [age_min, age_max), age_max < 0: unbounded
  int n = 0;
  double median_px = 0, p95_px = 0;
};

struct TrackAccuracy {
  int n_tracks = 0, n_tracks_associated = 0;
  // Associated tracks whose id equals the truth point id they were
  // associated with. The shot's tracks.csv (and any tracks made from it)
  // keep the point ids (FORMATS.md); tracks found in the images (pupiltrack
  // track) have their own ids and follow image features, not the truth
  // points: nearest-point association then scores the distance from a
  // feature to a nearby point's projection (the initial offset included),
  // not the tracker's accuracy. ids_correspond: at least half match.
  int n_tracks_id_match = 0;
  bool ids_correspond = false;
  int n_observations = 0;   // compared with a truth projection
  int n_without_truth = 0;  // observations whose point has no truth there
  double median_px = 0, p95_px = 0, max_px = 0;
  std::vector<AgeBin> by_age;
};

struct EvalResult {
  bool vision_only = false;
  std::string mode_reason;  // "--vision-only", "report.json options.imu = false", ...
  int matched_frames = 0, solve_frames = 0, truth_frames = 0;
  // Alignment applied to the estimate: b ~= scale R a + t.
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double scale = 1.0, yaw_deg = 0;
  bool yaw_from_rotations = false;
  // Vision-only: the true positions span less than min_spread_m in their
  // second principal direction (a line, a shake, a point), so the
  // similarity's rotation is taken from the camera rotations (ScoreTrajectory).
  bool rotation_from_rotations = false;
  Eigen::Vector3d position_spreads_m = Eigen::Vector3d::Zero();  // principal, largest first
  double min_spread_m = 0.05;
  double position_rmse_m = 0, position_max_m = 0;
  double rotation_rmse_deg = 0, rotation_max_deg = 0;
  // The rotations' shape: their RMSE after the best constant rotation
  // (AlignAndScore kRigidFromRotations), whatever the alignment above; the
  // yaw gauge and the tilt removed (issue 17's rotation target, <= 0.02 deg).
  double rotation_shape_rmse_deg = 0;
  double gravity_rmse_deg = 0, gravity_max_deg = 0;
  // 1 / s_similarity - 1; absent when the positions span less than
  // min_spread_m (a nodal pan: no scale to measure).
  std::optional<double> scale_error;
  double path_length_m = 0;
  std::optional<double> td_estimated_s, td_true_s, td_error_s;
  std::vector<FrameError> per_frame;
  std::optional<TrackAccuracy> tracks;
};

// Scores SOLVE_DIR against SHOT. Errors (Result) name the file.
Result<EvalResult> EvaluateSolve(const std::string& shot_dir, const std::string& solve_dir,
                                 const EvalOptions& options = EvalOptions());

// The alignment and errors of an estimate against the truth (the core of
// EvaluateSolve, for tests). Throws std::invalid_argument if fewer than 3
// frames match.
EvalResult ScoreTrajectory(const std::vector<CameraRow>& estimate,
                           const std::vector<CameraRow>& truth, bool vision_only,
                           double min_spread_m = 0.05);

// Track accuracy of tracks.csv rows against tracks_clean.csv rows (both
// read by core/tracks_csv.h).
using ::pt::TrackRow;
TrackAccuracy ScoreTracks(const std::vector<TrackRow>& tracks, const std::vector<TrackRow>& clean,
                          double associate_px);
// pt::ReadTracksCsv under the name eval's callers know (the one reader of
// the format is core/tracks_csv.h).
inline Result<std::vector<TrackRow>> ReadTrackRows(const std::string& path) {
  return ReadTracksCsv(path);
}

// The JSON of eval.json (docs/eval.md) and a short text summary.
std::string EvalJson(const EvalResult& r);
std::string EvalSummary(const EvalResult& r);

}  // namespace pt::eval
