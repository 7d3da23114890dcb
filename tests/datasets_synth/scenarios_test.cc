// Regression test per scenario at test size: the shot passes the
// independent checker, decodes with the real readers (lensmodel, imu), and
// has the property that defines its scenario.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "core/csv.h"
#include "datasets_synth/synth.h"
#include "imu/decode.h"
#include "lensmodel/shot_lens.h"

namespace pt::synth {
namespace {

namespace fs = std::filesystem;

std::string RunCommand(const std::string& cmd) {
  std::string out;
  FILE* f = popen((cmd + " 2>&1").c_str(), "r");
  if (!f) return "popen failed";
  char buf[512];
  while (fgets(buf, sizeof(buf), f)) out += buf;
  pclose(f);
  return out;
}

// Builds and writes the scenario; checks what every scenario must satisfy.
SynthShot MakeAndCheck(const std::string& scenario, int frames) {
  SynthOptions o;
  o.scenario = scenario;
  o.frames = frames;
  o.seed = 21;
  auto shot = BuildSynthShot(o);
  EXPECT_TRUE(shot.ok()) << shot.error();
  const std::string dir =
      (fs::path(PT_BINARY_DIR) / "synth_test_tmp" / ("sc_" + scenario)).string();
  fs::remove_all(dir);
  const Status st = WriteSynthShot(dir, *shot);
  EXPECT_TRUE(st.ok()) << st.error();
  const std::string out =
      RunCommand("python3 " + std::string(PT_SHARED_DIR) + "/tools/check_shot.py " + dir);
  EXPECT_NE(out.find(" 0 problem(s)"), std::string::npos) << out;
  EXPECT_NE(out.find("tracks.csv " + std::to_string(shot->tracks.observations.size()) + " rows"),
            std::string::npos)
      << out;
  // The real readers.
  auto lens = ShotLens::Load(dir);
  EXPECT_TRUE(lens.ok()) << (lens.ok() ? "" : lens.error());
  if (lens.ok()) {
    EXPECT_EQ(lens->frames().size(), size_t(frames));
  }
  auto imu = DecodeShotImu(dir);
  EXPECT_TRUE(imu.ok()) << (imu.ok() ? "" : imu.error());
  if (imu.ok()) {
    EXPECT_EQ(imu->polls.size(), size_t(frames));
  }
  auto tracks = CsvTable::Read(dir + "/tracks.csv", {"frame", "track", "u", "v"});
  EXPECT_TRUE(tracks.ok());
  if (tracks.ok()) {
    EXPECT_EQ(tracks->rows(), shot->tracks.observations.size());
  }
  // Every frame has tracks, every track a point.
  for (size_t k = 0; k < shot->frames.size(); ++k) {
    EXPECT_GT(shot->tracks.visible_per_frame[k], 0) << scenario << " frame index " << k;
  }
  return std::move(shot).value();
}

double Mean(const std::vector<int>& v) {
  double s = 0;
  for (int x : v) s += x;
  return v.empty() ? 0 : s / double(v.size());
}

TEST(Scenario, Handheld) {
  const SynthShot s = MakeAndCheck("handheld", 48);
  // Whip pan: a camera rate above 100 deg/s; shake: rate never constant.
  double peak = 0;
  for (const FrameTruth& f : s.frames) peak = std::max(peak, f.body.omega_B.norm());
  EXPECT_GT(peak * 180 / M_PI, 100.0);
  EXPECT_GT(Mean(s.tracks.visible_per_frame), 100.0);
  EXPECT_GT(s.tracks.ended_left_image, 100);
  // Focus pull: the entrance pupil moves.
  EXPECT_GT(std::abs(s.frames.back().entrance_pupil_mm - s.frames.front().entrance_pupil_mm), 1.0);
}

TEST(Scenario, Dolly) {
  const SynthShot s = MakeAndCheck("dolly", 48);
  const double travel =
      (s.frames.back().T_W_C.translation() - s.frames.front().T_W_C.translation()).norm();
  EXPECT_GT(travel, 2.5);  // 3 m dolly (the first/last exposures are inside the move)
  EXPECT_LT(travel, 3.2);
  // The issue asks for ~200 tracks per frame (seeds 1-6 at 2000 frames: 179-251).
  EXPECT_GT(Mean(s.tracks.visible_per_frame), 150.0);
  EXPECT_LT(Mean(s.tracks.visible_per_frame), 260.0);
  EXPECT_GT(*std::min_element(s.tracks.visible_per_frame.begin(), s.tracks.visible_per_frame.end()),
            100);
}

TEST(Scenario, FocusPullUsesTheWideLensAndNearObjects) {
  const SynthShot s = MakeAndCheck("focus_pull", 48);
  EXPECT_EQ(s.manifest.lens_name, "S7/i 18mm");
  double fmin = 1e9, fmax = 0, emin = 1e9, emax = 0;
  for (const FrameTruth& f : s.frames) {
    fmin = std::min(fmin, f.focus_mm);
    fmax = std::max(fmax, f.focus_mm);
    emin = std::min(emin, f.entrance_pupil_mm);
    emax = std::max(emax, f.entrance_pupil_mm);
  }
  EXPECT_LT(fmin, 500.0);
  EXPECT_GT(fmax, 2000.0);
  EXPECT_GT(emax - emin, 5.0);  // the pupil moves several mm with focus
  // Objects seen from 0.3 m: the nearest visible point.
  double nearest = 1e9;
  size_t k = 0;
  std::map<int, Eigen::Vector3d> p;
  for (const TrackPoint& t : s.tracks.points) p[t.id] = t.p_W;
  for (const TrackObservation& o : s.tracks.observations) {
    while (s.frames[k].frame != o.frame) ++k;
    nearest = std::min(nearest, (s.frames[k].T_W_C.inverse() * p[o.track]).z());
  }
  EXPECT_LT(nearest, 0.4);
}

TEST(Scenario, NodalPanKeepsThePupilStill) {
  const SynthShot s = MakeAndCheck("nodal_pan", 48);
  double drift = 0, angle = 0;
  for (const FrameTruth& f : s.frames) {
    drift = std::max(drift, (f.T_W_C.translation() - s.frames[0].T_W_C.translation()).norm());
    angle = std::max(angle, (s.frames[0].T_W_C.so3().inverse() * f.T_W_C.so3()).log().norm());
  }
  EXPECT_LT(drift, 1e-9);             // rotation about the entrance pupil
  EXPECT_GT(angle * 180 / M_PI, 50);  // a real pan
}

TEST(Scenario, LowTextureFallsToAHandful) {
  const SynthShot s = MakeAndCheck("low_texture", 96);
  const auto& v = s.tracks.visible_per_frame;
  int mid_max = 0;
  for (size_t k = 40; k < 56; ++k) mid_max = std::max(mid_max, v[k]);  // facing the plain wall
  EXPECT_LE(mid_max, 12);
  EXPECT_GT(v.front(), 150);
  EXPECT_GT(v.back(), 100);
}

TEST(Scenario, CraneLongDefaultsTo2000FramesAndHasHundredsOfTracks) {
  const ScenarioInfo* info = FindScenario("crane_long");
  ASSERT_NE(info, nullptr);
  EXPECT_EQ(std::lround(info->default_duration_s * 24.0), 2000);
  const SynthShot s = MakeAndCheck("crane_long", 48);
  // The issue asks for ~200 tracks per frame (seeds 1-6 at 2000 frames: 179-251).
  EXPECT_GT(Mean(s.tracks.visible_per_frame), 150.0);
  EXPECT_LT(Mean(s.tracks.visible_per_frame), 260.0);
  EXPECT_GT(*std::min_element(s.tracks.visible_per_frame.begin(), s.tracks.visible_per_frame.end()),
            100);
  const double rise =
      s.frames.back().T_W_C.translation().z() - s.frames.front().T_W_C.translation().z();
  EXPECT_GT(rise, 4.0);
}

// crane_repeat (issue 17): crane_long's scene and arc, but the 500-frame move
// up and back, rest to rest, however long the take. At 1000 frames (one leg
// up, one down): the top reached at the end of the first leg, the start
// position again at the end of the second (within 1 cm: the roll's sway is
// the only part that is not periodic), at rest at each turn, and peak
// accelerations those of a 500-frame move: >= 3x crane_long stretched over
// the same 1000 frames, whose accelerations fall with the square of the
// length (measured: 0.35 against 0.089 m/s^2, seed 21).
TEST(Scenario, CraneRepeatGoesUpAndBackAtCraneDynamics) {
  const ScenarioInfo* info = FindScenario("crane_repeat");
  ASSERT_NE(info, nullptr);
  EXPECT_EQ(std::lround(info->default_duration_s * 24.0), 2000);
  const SynthShot s = MakeAndCheck("crane_repeat", 1000);
  // crane_long's density rule; more time near the ends of the arc than
  // crane_long spends there (276 a frame at seed 21).
  EXPECT_GT(Mean(s.tracks.visible_per_frame), 150.0);
  EXPECT_LT(Mean(s.tracks.visible_per_frame), 350.0);
  const Eigen::Vector3d p0 = s.frames[0].T_W_C.translation();
  const Eigen::Vector3d p_top = s.frames[500].T_W_C.translation();
  const Eigen::Vector3d p_end = s.frames[999].T_W_C.translation();
  EXPECT_GT(p_top.z() - p0.z(), 5.0);
  EXPECT_GT((p_top - p0).head<2>().norm(), 15.0);  // the 90 deg arc of radius 15 m: 21 m
  EXPECT_LT((p_end - p0).norm(), 0.01);
  const double fps = 24.0, TL = 500 / fps;
  auto max_accel = [](const SynthShot& shot, double T) {
    double a = 0;
    for (double t = 0; t <= T; t += 0.05) a = std::max(a, shot.trajectory->At(t).a_W.norm());
    return a;
  };
  for (double t : {TL, 2 * TL}) {
    EXPECT_LT(s.trajectory->At(t).v_W.norm(), 0.02) << "at rest at the turn, t = " << t;
  }
  SynthOptions o;
  o.scenario = "crane_long";
  o.frames = 1000;
  o.seed = 21;
  auto stretched = BuildSynthShot(o);
  ASSERT_TRUE(stretched.ok()) << stretched.error();
  const double a_repeat = max_accel(s, 2 * TL), a_long = max_accel(*stretched, 2 * TL);
  std::cerr << "peak acceleration: crane_repeat " << a_repeat << " m/s^2, crane_long " << a_long
            << " m/s^2 (1000 frames)\n";
  EXPECT_GT(a_repeat, 3.0 * a_long);
}

TEST(Scenario, CookeExampleHasNoScene) {
  SynthOptions o;
  o.frames = 30;
  auto s = BuildSynthShot(o);
  ASSERT_TRUE(s.ok());
  EXPECT_TRUE(s->scene.points().empty());
  EXPECT_TRUE(s->tracks.observations.empty());
}

}  // namespace
}  // namespace pt::synth
