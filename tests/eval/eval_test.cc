// pupiltrack eval's scoring: a known perturbation of the truth must be
// reported exactly.
#include "eval/eval.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "datasets_synth/synth.h"

namespace pt::eval {
namespace {

namespace fs = std::filesystem;

// A moving, rotating truth trajectory (handheld-like, 40 frames).
std::vector<CameraRow> Truth() {
  std::vector<CameraRow> t;
  for (int i = 0; i < 40; ++i) {
    CameraRow r;
    r.frame = 1001 + i;
    r.time_s = i / 24.0;
    r.t = Eigen::Vector3d(0.05 * i, 0.3 * std::sin(0.2 * i), 1.5 + 0.1 * std::cos(0.3 * i));
    r.q = Eigen::AngleAxisd(0.02 * i, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(-1.6 + 0.01 * i, Eigen::Vector3d::UnitX());
    t.push_back(r);
  }
  return t;
}

Eigen::Matrix3d Rz(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).matrix(); }

TEST(ScoreTrajectory, ImuModeReportsAKnownYawTranslationAndPerFrameErrors) {
  const std::vector<CameraRow> truth = Truth();
  // estimate = gauge^-1 (truth + error): b = Rz(psi) a + t.
  const double psi = 0.7;
  const Eigen::Vector3d t(3.0, -2.0, 0.5);
  // Per-frame vertical position errors e_i of zero mean: they change neither
  // the yaw fit (which only sees x, y) nor the centroid, so the alignment is
  // exactly (psi, t) and each frame's position error is exactly |e_i|.
  std::vector<double> e(truth.size());
  double mean_e = 0;
  for (size_t i = 0; i < e.size(); ++i) {
    e[i] = (i % 2 ? -1.0 : 1.0) * 0.001 * double(1 + i % 3);
    mean_e += e[i] / double(e.size());
  }
  std::vector<CameraRow> est = truth;
  std::vector<double> pos_err, rot_err;
  for (size_t i = 0; i < est.size(); ++i) {
    const double ei = e[i] - mean_e;
    pos_err.push_back(std::abs(ei));
    const Eigen::Vector3d b_err = truth[i].t + Eigen::Vector3d(0, 0, ei);
    // Rotation error: a rotation about the camera's own x axis of known angle.
    const double tilt = 0.002 * double(i % 5);
    rot_err.push_back(tilt * 180 / M_PI);
    const Eigen::Matrix3d R_err =
        truth[i].q.toRotationMatrix() * Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()).matrix();
    est[i].t = Rz(psi).transpose() * (b_err - t);
    est[i].q = Eigen::Quaterniond(Rz(psi).transpose() * R_err);
  }
  const EvalResult r = ScoreTrajectory(est, truth, /*vision_only=*/false);
  EXPECT_EQ(r.matched_frames, 40);
  EXPECT_NEAR(r.yaw_deg, psi * 180 / M_PI, 1e-9);
  EXPECT_NEAR((r.t - t).norm(), 0.0, 1e-9);
  EXPECT_EQ(r.scale, 1.0);
  double s2 = 0, r2 = 0, pmax = 0;
  for (size_t i = 0; i < est.size(); ++i) {
    EXPECT_NEAR(r.per_frame[i].position_m, pos_err[i], 1e-12) << i;
    EXPECT_NEAR(r.per_frame[i].rotation_deg, rot_err[i], 1e-9) << i;
    s2 += pos_err[i] * pos_err[i];
    r2 += rot_err[i] * rot_err[i];
    pmax = std::max(pmax, pos_err[i]);
  }
  EXPECT_NEAR(r.position_rmse_m, std::sqrt(s2 / 40), 1e-12);
  EXPECT_NEAR(r.position_max_m, pmax, 1e-12);
  EXPECT_NEAR(r.rotation_rmse_deg, std::sqrt(r2 / 40), 1e-9);
}

TEST(ScoreTrajectory, GravityErrorIsTheTiltOfTheVertical) {
  const std::vector<CameraRow> truth = Truth();
  std::vector<CameraRow> est = truth;
  // A world-frame tilt of 0.01 rad about W x applied to every orientation:
  // the vertical seen by every camera is off by exactly 0.01 rad; a yaw
  // error (about W z) is none.
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitX()).matrix();
  for (CameraRow& c : est) c.q = Eigen::Quaterniond(tilt.transpose() * c.q.toRotationMatrix());
  const EvalResult r = ScoreTrajectory(est, truth, false);
  EXPECT_NEAR(r.gravity_rmse_deg, 0.01 * 180 / M_PI, 1e-9);
  EXPECT_NEAR(r.gravity_max_deg, 0.01 * 180 / M_PI, 1e-9);
  std::vector<CameraRow> est2 = truth;
  for (CameraRow& c : est2) c.q = Eigen::Quaterniond(Rz(0.3) * c.q.toRotationMatrix());
  const EvalResult r2 = ScoreTrajectory(est2, truth, false);
  EXPECT_LT(r2.gravity_max_deg, 1e-9);
}

// The rotations' shape: a constant world rotation (tilt and yaw) is none of
// it; world rotations of +a and -a about z on alternate frames (their best
// constant rotation is the identity, by symmetry) leave exactly a.
TEST(ScoreTrajectory, RotationShapeRemovesTheBestConstantRotation) {
  const std::vector<CameraRow> truth = Truth();
  const Eigen::Matrix3d G = Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitX()).matrix() * Rz(0.3);
  std::vector<CameraRow> est = truth;
  for (CameraRow& c : est) c.q = Eigen::Quaterniond(G * c.q.toRotationMatrix());
  const EvalResult r = ScoreTrajectory(est, truth, false);
  EXPECT_GT(r.gravity_rmse_deg, 0.5);
  EXPECT_LT(r.rotation_shape_rmse_deg, 1e-9);
  const double a = 0.003;
  std::vector<CameraRow> est2 = truth;
  for (size_t i = 0; i < est2.size(); ++i) {
    est2[i].q = Eigen::Quaterniond(Rz(i % 2 ? a : -a) * est2[i].q.toRotationMatrix());
  }
  const EvalResult r2 = ScoreTrajectory(est2, truth, false);
  EXPECT_NEAR(r2.rotation_shape_rmse_deg, a * 180 / M_PI, 1e-9);
  for (const FrameError& f : r2.per_frame) EXPECT_NEAR(f.rotation_shape_deg, a * 180 / M_PI, 1e-9);
  for (const FrameError& f : r.per_frame) EXPECT_LT(f.rotation_shape_deg, 1e-9);
  const nlohmann::json j = nlohmann::json::parse(EvalJson(r2));
  EXPECT_DOUBLE_EQ(j["rotation_shape_rmse_deg"].get<double>(), r2.rotation_shape_rmse_deg);
}

TEST(ScoreTrajectory, VisionModeReportsAKnownSimilarity) {
  const std::vector<CameraRow> truth = Truth();
  const double s = 0.37;  // the solve's unit is 1 / 0.37 of a metre
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  const Eigen::Vector3d t(-1, 4, 2);
  std::vector<CameraRow> est = truth;
  for (size_t i = 0; i < est.size(); ++i) {
    est[i].t = R.transpose() * (truth[i].t - t) / s;
    const double e = 0.003 * double(i % 4);  // a rotation error about camera z
    est[i].q = Eigen::Quaterniond(R.transpose() * truth[i].q.toRotationMatrix() *
                                  Eigen::AngleAxisd(e, Eigen::Vector3d::UnitZ()).matrix());
  }
  const EvalResult r = ScoreTrajectory(est, truth, /*vision_only=*/true);
  EXPECT_NEAR(r.scale, s, 1e-12);
  ASSERT_TRUE(r.scale_error.has_value());
  EXPECT_NEAR(*r.scale_error, 1 / s - 1, 1e-10);
  EXPECT_NEAR((r.R - R).norm(), 0.0, 1e-10);
  EXPECT_NEAR((r.t - t).norm(), 0.0, 1e-10);
  EXPECT_LT(r.position_max_m, 1e-10);
  for (size_t i = 0; i < est.size(); ++i) {
    EXPECT_NEAR(r.per_frame[i].rotation_deg, 0.003 * double(i % 4) * 180 / M_PI, 1e-8) << i;
  }
}

// estimate = similarity^-1 (truth): b = s R a + t, with per-frame rotation
// errors e_i about the camera z axis (none when e_scale = 0).
std::vector<CameraRow> Transformed(const std::vector<CameraRow>& truth, double s,
                                   const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  std::vector<CameraRow> est = truth;
  for (size_t i = 0; i < est.size(); ++i) {
    est[i].t = R.transpose() * (truth[i].t - t) / s;
    est[i].q = Eigen::Quaterniond(R.transpose() * truth[i].q.toRotationMatrix());
  }
  return est;
}

TEST(ScoreTrajectory, VisionModeReportsA170DegreeSimilarityOfAPlanarPath) {
  const std::vector<CameraRow> truth = Truth();  // spans a plane: Umeyama applies
  const double s = 2.5;
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(170 * M_PI / 180, Eigen::Vector3d(0.3, -1, 0.5).normalized()).matrix();
  const Eigen::Vector3d t(7, -3, 1);
  const EvalResult r = ScoreTrajectory(Transformed(truth, s, R, t), truth, true);
  EXPECT_FALSE(r.rotation_from_rotations);
  EXPECT_NEAR(r.scale, s, 1e-10);
  EXPECT_NEAR((r.R - R).norm(), 0.0, 1e-10);
  EXPECT_NEAR((r.t - t).norm(), 0.0, 1e-9);
  EXPECT_LT(r.position_max_m, 1e-9);
  EXPECT_LT(r.rotation_max_deg, 1e-8);
  ASSERT_TRUE(r.scale_error.has_value());
  EXPECT_NEAR(*r.scale_error, 1 / s - 1, 1e-10);
}

TEST(ScoreTrajectory, VisionModeOnALineTakesTheRotationFromTheRotations) {
  // A dolly: 1 m along a line, the rotation about it unseen by positions.
  // The estimate's positions carry a 1 mm error across the line, which
  // leaves a position-only Umeyama free to turn about the line by up to
  // 180 deg; the rotations fix the gauge rotation exactly.
  std::vector<CameraRow> truth = Truth();
  for (size_t i = 0; i < truth.size(); ++i) truth[i].t = Eigen::Vector3d(0.025 * i, 0.5, 1.5);
  const double s = 0.4;
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(170 * M_PI / 180, Eigen::Vector3d(1, 0.2, -0.4).normalized()).matrix();
  const Eigen::Vector3d t(-2, 1, 0.3);
  std::vector<CameraRow> est = Transformed(truth, s, R, t);
  const EvalResult exact = ScoreTrajectory(est, truth, true);
  EXPECT_TRUE(exact.rotation_from_rotations);
  EXPECT_NEAR(exact.position_spreads_m(1), 0.0, 1e-12);
  EXPECT_NEAR(exact.scale, s, 1e-10);
  EXPECT_NEAR((exact.R - R).norm(), 0.0, 1e-10);
  EXPECT_NEAR((exact.t - t).norm(), 0.0, 1e-9);
  EXPECT_LT(exact.position_max_m, 1e-9);
  EXPECT_LT(exact.rotation_max_deg, 1e-8);
  // Zero-mean errors across the line (alternating sign in y, in metres of
  // the truth): the rotation stays exact and each position error is 1 mm.
  for (size_t i = 0; i < est.size(); ++i) {
    const Eigen::Vector3d b = truth[i].t + Eigen::Vector3d(0, i % 2 ? -0.001 : 0.001, 0);
    est[i].t = R.transpose() * (b - t) / s;
  }
  const EvalResult r = ScoreTrajectory(est, truth, true);
  EXPECT_TRUE(r.rotation_from_rotations);
  EXPECT_NEAR((r.R - R).norm(), 0.0, 1e-10);
  EXPECT_LT(r.rotation_max_deg, 1e-8);
  // Least squares given R: the cross-line error enters only sum |a_c|^2, so
  // s_fit = s k with k = sum x_c^2 / (sum x_c^2 + n e^2) (x_c: centred truth
  // position along the line, e = 1 mm), and frame i's position error is
  // ((k - 1) x_c, +-k e).
  double sx2 = 0, mx = 0;
  const double n = double(truth.size()), e = 0.001;
  for (const CameraRow& c : truth) mx += c.t.x() / n;
  for (const CameraRow& c : truth) sx2 += (c.t.x() - mx) * (c.t.x() - mx);
  const double k = sx2 / (sx2 + n * e * e);
  EXPECT_NEAR(r.scale, s * k, 1e-12);
  double p2 = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    const double xc = truth[i].t.x() - mx;
    const double pe = std::hypot((k - 1) * xc, k * e);
    EXPECT_NEAR(r.per_frame[i].position_m, pe, 1e-12) << i;
    p2 += pe * pe;
  }
  EXPECT_NEAR(r.position_rmse_m, std::sqrt(p2 / n), 1e-12);
  EXPECT_NE(EvalSummary(r).find("similarity degenerate"), std::string::npos);
}

TEST(ScoreTrajectory, VisionModeOnANodalPanSaysTheSimilarityIsDegenerate) {
  // Camera position constant (to 1e-10 m, as a nodal pan's solve), a known
  // rotation offset of 120 deg: rotation errors 0, the degeneracy reported,
  // no scale error.
  std::vector<CameraRow> truth = Truth();
  for (size_t i = 0; i < truth.size(); ++i)
    truth[i].t = Eigen::Vector3d(1, 2, 1.6) + 1e-10 * Eigen::Vector3d(std::sin(i), 0, 0);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(120 * M_PI / 180, Eigen::Vector3d(0.2, 0.4, 1).normalized()).matrix();
  std::vector<CameraRow> est = Transformed(truth, 1e-8, R, Eigen::Vector3d(0, 0, 0));
  const EvalResult r = ScoreTrajectory(est, truth, true);
  EXPECT_TRUE(r.rotation_from_rotations);
  EXPECT_NEAR((r.R - R).norm(), 0.0, 1e-10);
  EXPECT_LT(r.rotation_max_deg, 1e-8);
  EXPECT_LT(r.position_max_m, 1e-9);
  EXPECT_FALSE(r.scale_error.has_value());
  const nlohmann::json j = nlohmann::json::parse(EvalJson(r));
  EXPECT_EQ(j["alignment"]["rotation_from_rotations"], true);
}

TEST(ScoreTracks, MediansAndAgesOfAKnownOffset) {
  // Truth: 3 points over 30 frames; tracks: point 0 offset 0.5 px, point 1
  // offset 1 px after age 10, point 2 not tracked, an extra track far away.
  std::vector<TrackRow> clean, tracks;
  for (int k = 0; k < 30; ++k) {
    for (int p = 0; p < 3; ++p)
      clean.push_back({1001 + k, p, Eigen::Vector2d(100 + 300 * p + k, 200)});
    tracks.push_back({1001 + k, 7, Eigen::Vector2d(100 + k + 0.5, 200)});
    tracks.push_back({1001 + k, 8, Eigen::Vector2d(400 + k, 200 + (k >= 10 ? 1.0 : 0.0))});
  }
  tracks.push_back({1001, 9, Eigen::Vector2d(1500, 900)});
  const TrackAccuracy a = ScoreTracks(tracks, clean, 3.0);
  EXPECT_EQ(a.n_tracks, 3);
  EXPECT_EQ(a.n_tracks_associated, 2);
  // Track ids 7, 8 are not the point ids 0, 1 they were associated with.
  EXPECT_EQ(a.n_tracks_id_match, 0);
  EXPECT_FALSE(a.ids_correspond);
  EXPECT_EQ(a.n_observations, 60);
  // Errors: 30 x 0.5, 10 x 0, 20 x 1: median of 60 = 0.5 (type-7 between the
  // 30th and 31st order statistics 0.5, 0.5), p95 = 1.
  EXPECT_DOUBLE_EQ(a.median_px, 0.5);
  EXPECT_DOUBLE_EQ(a.p95_px, 1.0);
  EXPECT_DOUBLE_EQ(a.max_px, 1.0);
  // Age bins [0,1) [1,5) [5,20) [20,100): counts 2, 8, 30, 20.
  ASSERT_EQ(a.by_age.size(), 5u);
  EXPECT_EQ(a.by_age[0].n, 2);
  EXPECT_EQ(a.by_age[1].n, 8);
  EXPECT_EQ(a.by_age[2].n, 30);
  EXPECT_EQ(a.by_age[3].n, 20);
  EXPECT_DOUBLE_EQ(a.by_age[3].median_px, 0.75);  // ten 0.5 and ten 1.0
}

TEST(EvaluateSolve, ReadsTheReportForModeAndTimeOffset) {
  synth::SynthOptions o;
  o.scenario = "dolly";
  o.frames = 24;
  const std::string shot = (fs::path(PT_BINARY_DIR) / "eval_test_tmp" / "shot").string();
  const std::string solve = (fs::path(PT_BINARY_DIR) / "eval_test_tmp" / "solve").string();
  fs::remove_all(fs::path(shot).parent_path());
  ASSERT_TRUE(synth::GenerateSynthShot(o, shot).ok());
  fs::create_directories(solve);
  fs::copy_file(shot + "/truth/camera.csv", solve + "/camera.csv");
  {
    std::ofstream rep(solve + "/report.json");
    rep << R"({"options": {"imu": false}, "time_offset": {"td_s": 0.0031}})";
  }
  EvalOptions opt;
  opt.tracks_path = shot + "/tracks.csv";
  auto r = EvaluateSolve(shot, solve, opt);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_TRUE(r->vision_only);
  EXPECT_NEAR(r->scale, 1.0, 1e-9);
  EXPECT_LT(r->position_max_m, 1e-8);
  ASSERT_TRUE(r->td_error_s.has_value());
  EXPECT_NEAR(*r->td_error_s, 0.0031 - o.td_s, 1e-12);
  ASSERT_TRUE(r->tracks.has_value());
  // The shot's own tracks: 0.3 px per axis, so the median distance is
  // 0.3 sqrt(2 ln 2) = 0.353 px (Rayleigh), within sampling error.
  const double expect = 0.3 * std::sqrt(2 * std::log(2.0));
  EXPECT_NEAR(r->tracks->median_px, expect, 0.03);
  // They keep the truth point ids (FORMATS.md): the ids correspond, and the
  // summary carries no warning.
  EXPECT_TRUE(r->tracks->ids_correspond);
  EXPECT_GT(r->tracks->n_tracks_id_match, r->tracks->n_tracks_associated * 9 / 10);
  EXPECT_EQ(EvalSummary(*r).find("WARNING"), std::string::npos);
  // The same observations under other ids (as image tracks have): warned.
  {
    auto rows = ReadTracksCsv(shot + "/tracks.csv");
    ASSERT_TRUE(rows.ok());
    std::ofstream out(shot + "/renumbered_tracks.csv");
    out << "frame,track,u,v\n";
    out.precision(10);
    for (const TrackRow& t : *rows)
      out << t.frame << "," << t.track + 100000 << "," << t.uv.x() << "," << t.uv.y() << "\n";
  }
  EvalOptions opt2 = opt;
  opt2.tracks_path = shot + "/renumbered_tracks.csv";
  auto r2 = EvaluateSolve(shot, solve, opt2);
  ASSERT_TRUE(r2.ok()) << r2.error();
  ASSERT_TRUE(r2->tracks.has_value());
  EXPECT_EQ(r2->tracks->n_tracks_id_match, 0);
  EXPECT_FALSE(r2->tracks->ids_correspond);
  EXPECT_NE(EvalSummary(*r2).find("WARNING"), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(EvalJson(*r));
  EXPECT_EQ(j["alignment"]["mode"], "similarity");
  EXPECT_EQ(j["per_frame"].size(), 24u);
  // A missing camera.csv is an error naming the file.
  auto bad = EvaluateSolve(shot, shot);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("camera.csv"), std::string::npos) << bad.error();
}

}  // namespace
}  // namespace pt::eval
