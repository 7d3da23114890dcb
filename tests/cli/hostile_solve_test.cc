// Hostile solves (issue 15): each shot written by `pupiltrack synth`
// (handheld, 48 frames, seed 1 unless said), then made hostile, solved through
// the binary. Every case must solve or fail clearly: an exit code of the
// verdict (0 good, 2 degraded, 3 failed; never 1 for a readable shot, never
// a crash), report.json with a verdict, and no NaN / Inf in any output. Where
// the shot still determines the camera, the accuracy against the truth is
// asserted too (eval, yaw + translation alignment), with bounds 3-5x the
// clean shot's figures (0.19 mm position, td error 0.01 ms):
//  - 20 % and 40 % gross outliers (5-50 px): good or degraded, position
//    RMSE < 1 mm / 2 mm;
//  - a moving object: the tracks starting in a 400 x 300 px block slide
//    rigidly by 3 px a frame (a car crossing): their observations rejected,
//    position RMSE < 1 mm;
//  - a pure rotation with the entrance pupil off the pivot (nodal_pan): the
//    rotations' shape < 0.05 deg;
//  - an IMU gap of 2 s (48 polls dropped with their bursts, 96 frames):
//    good, every frame solved at < 2 mm (0.55 mm), the tilt within 3 of its
//    sigmas, the init's start from the vision-only structure named;
//  - a 50 ms time offset: td within 4 of its sigmas of 50 ms;
//  - gyro saturation in a whip (full scale 1.5 rad/s on the handheld, whose
//    rate peaks above it; 113 samples clipped): the saturation named, every
//    frame solved, position RMSE < 2 mm (0.54 mm);
//  - a wrong fps in shot.json (30 for a 24 fps take): the poll times rule,
//    a warning names shot.json and both rates, position RMSE < 1 mm.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tests/cli/cli_test_util.h"
#include "tests/solver/solver_test_util.h"

namespace pt::cli_test {
namespace {

namespace fs = std::filesystem;

nlohmann::json ReadJson(const fs::path& p) { return ReadJsonFile(p); }

fs::path Dir() { return fs::path(Scratch("hostile_solve")); }

fs::path Synth(const std::string& name, const std::string& flags) {
  const fs::path dir = Dir() / name;
  const RunResult r = SynthOnce(dir, flags);
  EXPECT_EQ(r.code, 0) << r.output;
  return dir;
}

struct Solved {
  int code = -1;
  std::string output;
  nlohmann::json report, eval;
};

// Solves SHOT into SHOT_out; checks the exit code is a verdict's and the
// outputs finite; scores against the truth.
Solved SolveAndScore(const fs::path& shot) {
  Solved s;
  const fs::path out = shot.string() + "_out";
  const RunResult r =
      Pupiltrack("solve " + shot.string() + " -o " + out.string() + " --no-export");
  s.code = r.code;
  s.output = r.output;
  EXPECT_TRUE(r.code == 0 || r.code == 2 || r.code == 3) << r.output;
  if (!fs::exists(out / "report.json")) {
    ADD_FAILURE() << "no report.json: " << r.output;
    return s;
  }
  s.report = ReadJson(out / "report.json");
  EXPECT_TRUE(s.report.contains("verdict")) << shot;
  EXPECT_EQ(s.report["verdict"]["exit_code"].get<int>(), r.code);
  for (const char* f : {"camera.csv", "points.csv", "report.json"}) {
    EXPECT_FALSE(pt::FileHasNonFinite((out / f).string())) << out / f;
  }
  const fs::path ev = out / "eval.json";
  const RunResult e = Pupiltrack("eval " + shot.string() + " " + out.string() + " -q -o " +
                                 ev.string());
  if (e.code == 0) s.eval = ReadJson(ev);
  std::cerr << shot.filename().string() << ": exit " << r.code << ", verdict "
            << s.report["verdict"]["level"] << ", position "
            << (s.eval.is_null() ? -1.0 : s.eval["position_rmse_m"].get<double>() * 1e3)
            << " mm, rotation "
            << (s.eval.is_null() ? -1.0 : s.eval["rotation_rmse_deg"].get<double>()) << " deg\n";
  for (const auto& reason : s.report["verdict"]["reasons"]) {
    std::cerr << "  " << reason["level"].get<std::string>() << ": "
              << reason["message"].get<std::string>() << "\n";
  }
  return s;
}

double PositionMm(const Solved& s) {
  return s.eval.is_null() ? 1e9 : s.eval["position_rmse_m"].get<double>() * 1e3;
}

TEST(HostileSolve, Outliers20And40Percent) {
  for (const char* share : {"0.2", "0.4"}) {
    const fs::path shot = Synth(std::string("outliers_") + share,
                                "--scenario handheld --frames 48 --outliers " + std::string(share));
    const Solved s = SolveAndScore(shot);
    EXPECT_LE(s.code, 2) << s.output;
    EXPECT_LT(PositionMm(s), std::string(share) == "0.2" ? 1.0 : 2.0) << share;
  }
}

TEST(HostileSolve, MovingObject) {
  const fs::path src = Synth("clean", "--scenario handheld --frames 48");
  const fs::path shot = Dir() / "moving_object";
  fs::remove_all(shot);
  fs::copy(src, shot, fs::copy_options::recursive);
  // Tracks whose first observation lies in the block slide with it.
  std::map<long long, long long> first_frame;
  std::map<long long, bool> in_block;
  int moved = 0;
  RewriteTracks(shot, [&](long long frame, long long track, double* u, double* v) {
    if (!first_frame.count(track)) {
      first_frame[track] = frame;
      in_block[track] = *u > 700 && *u < 1100 && *v > 400 && *v < 700;
    }
    if (!in_block[track]) return true;
    *u += 3.0 * double(frame - first_frame[track]);
    if (*u >= 1919) return false;
    ++moved;
    return true;
  });
  ASSERT_GT(moved, 300);
  const Solved s = SolveAndScore(shot);
  EXPECT_LE(s.code, 2) << s.output;
  EXPECT_LT(PositionMm(s), 1.0);
}

TEST(HostileSolve, PureRotationPupilOffPivot) {
  const fs::path shot = Synth("nodal_pan", "--scenario nodal_pan --frames 48");
  const Solved s = SolveAndScore(shot);
  EXPECT_LE(s.code, 2) << s.output;
  ASSERT_FALSE(s.eval.is_null());
  EXPECT_LT(s.eval["rotation_rmse_deg"].get<double>() - s.eval["gravity_rmse_deg"].get<double>(),
            0.05);
}

TEST(HostileSolve, ImuGapOfTwoSeconds) {
  std::string polls;
  for (int p = 30; p < 78; ++p) polls += " " + std::to_string(p);
  const fs::path shot = Synth("imu_gap", "--scenario handheld --frames 96 --drop-polls" + polls);
  const Solved s = SolveAndScore(shot);
  // Solved to the truth. Before the init's start from the vision-only
  // structure (vi_init.cc VisionStructureStart, issue 13): failed, exit 3
  // (23-24 of 96 frames unsolved, rotations 60 deg off): the gyro chain
  // bridged the gap with the pairs' Wahba rotations and no gyro-bias
  // candidate gave a plausible alignment (|b_a| 0.79 m/s^2, ray sigma 2.15
  // px). Now: 96/96, 0.55 mm, good.
  EXPECT_EQ(s.code, 0) << s.output;
  EXPECT_EQ(s.report["frames"]["solved"], 96) << s.output;
  EXPECT_LT(PositionMm(s), 2.0);
  EXPECT_NE(s.output.find("started again from the vision-only structure"), std::string::npos)
      << s.output;
  ASSERT_FALSE(s.eval.is_null());
  EXPECT_LT(s.eval["gravity_rmse_deg"].get<double>(),
            3.0 * s.report["gravity_tilt"]["sigma_deg"].get<double>());
}

TEST(HostileSolve, FiftyMillisecondTimeOffset) {
  const fs::path shot = Synth("td50", "--scenario handheld --frames 48 --td-ms 50");
  const Solved s = SolveAndScore(shot);
  EXPECT_LE(s.code, 2) << s.output;
  const double td = s.report["time_offset"]["td_s"], sd = s.report["time_offset"]["sigma_s"];
  EXPECT_LT(std::abs(td - 0.050), 4.0 * sd) << td << " +- " << sd;
}

TEST(HostileSolve, GyroSaturationInAWhip) {
  const fs::path shot = Synth("saturated", "--scenario handheld --frames 48 --gyro-range 1.5");
  const auto params = ReadJson(shot / "truth" / "params.json");
  std::cerr << "clipped: " << params["imu"]["gyro"].dump().substr(0, 300) << "\n";
  const Solved s = SolveAndScore(shot);
  EXPECT_GT(params["imu"]["gyro"]["n_clipped"].get<int>(), 0);
  // The decoder flags the samples at the int16 full scale and the windows
  // holding them are left out (before: 17 of 48 frames unsolved, 705 mm,
  // rotations 75 deg off, exit 2).
  EXPECT_NE(s.output.find("gyro samples at the int16 full scale"), std::string::npos)
      << s.output;
  EXPECT_LE(s.code, 2) << s.output;
  EXPECT_EQ(s.report["frames"]["solved"], 48) << s.output;
  EXPECT_LT(PositionMm(s), 2.0);
}

TEST(HostileSolve, WrongFpsInShotJson) {
  const fs::path src = Synth("clean", "--scenario handheld --frames 48");
  const fs::path shot = Dir() / "wrong_fps";
  fs::remove_all(shot);
  fs::copy(src, shot, fs::copy_options::recursive);
  auto j = ReadJson(shot / "shot.json");
  j["fps"] = 30.0;
  std::ofstream(shot / "shot.json") << j.dump(1);
  const Solved s = SolveAndScore(shot);
  EXPECT_EQ(s.code, 0) << s.output;
  EXPECT_NE(s.output.find("shot.json"), std::string::npos) << s.output;
  EXPECT_LT(PositionMm(s), 1.0);
}

}  // namespace
}  // namespace pt::cli_test
