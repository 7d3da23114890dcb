// One inertial window far off (issue 13, "per-window robust weighting where
// one window is far off"): a glitch on the samples of one frame window, the
// first half of window 20 -> 21 of a 48-frame handheld (ideal take, seeds
// 1-3): +2 rad/s on the gyro's x axis (2.45 deg over the 5 samples, inside a
// 6.8 deg whip step on seed 1) and +15 m/s^2 on the accelerometer's z axis.
//
// Before: seed 1 ended with 43 of 48 frames, 4.9 mm and 1.58 deg, degraded.
// The glitch poisoned the init (the gyro chain carried the 2.45 deg into
// every later frame; the inertial alignment returned |b_a| 0.92 m/s^2 and a
// third of the scale) and the first bundle adjustment bent the frames around
// it, whose observations the outlier rejection then threw away.
// Now: the init bridges a gyro step far off the tracks' rotation and leaves a
// window far off the inertial alignment out (solver/vi_init.cc); both are
// handed to the solve as left out, and the solve leaves out any window whose
// chi-square is far above the median (RejectImuWindows, solver/solve.cc).
//
// Asserted, per seed: every frame solved, verdict good, a warning naming the
// window; over the three seeds the position RMSE summed within 1.5x of the
// same shots without the glitch (the dropped-poll target of issue 15 for a
// lost window: the frames there rest on the tracks). Also the glitch on one
// sensor at a time: the gyro alone (seed 1), the accelerometer alone (seeds
// 1-3, its position RMSE summed within 1.5x of the clean shots').
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>

#include "tests/solver/synth_solve_util.h"

namespace pt {
namespace {

namespace fs = std::filesystem;

struct Outcome {
  double pos_mm = 0, rot_deg = 0;
  int solved = 0, frames = 0;
  bool good = false, named = false;
};

Outcome SolveAndScore(const std::string& shot, const SolverInput& in, const std::string& out) {
  SolveOptions opt;
  if (std::getenv("PT_TEST_VERBOSE")) {
    opt.progress = [](const std::string& m) { std::cerr << m << "\n"; };
  }
  const SolvedSynth s = SolveLoadedSynth(shot, in, opt, out);
  const SolveResult* r = &s.result;
  const eval::EvalResult* ev = &s.ev;
  Outcome o;
  o.pos_mm = ev->position_rmse_m * 1e3;
  o.rot_deg = ev->rotation_rmse_deg;
  o.frames = int(r->frames.size());
  for (const auto& f : r->frames) o.solved += f.solved;
  o.good = r->verdict.level == VerdictLevel::kGood;
  for (const auto& w : r->warnings) {
    o.named = o.named || (w.find("IMU windows") != std::string::npos &&
                          w.find("1021-1022") != std::string::npos);
  }
  return o;
}

SolverInput Load(int seed, std::string* shot) {
  const std::string dir = std::string(PT_BINARY_DIR) + "/test_scratch/solver_imu_glitch/seed" +
                          std::to_string(seed);
  *shot = dir + "/shot";
  synth::SynthOptions so;
  so.scenario = "handheld";
  so.frames = 48;
  so.seed = uint64_t(seed);
  return LoadSynth(so, *shot);
}

// The clean shot's solve of a seed, once for both tests.
const Outcome& Clean(int seed, const std::string& shot, const SolverInput& in) {
  static std::map<int, Outcome> done;
  auto it = done.find(seed);
  if (it == done.end()) {
    it = done.emplace(seed, SolveAndScore(shot, in, fs::path(shot).parent_path().string() +
                                                        "/clean")).first;
  }
  return it->second;
}

// The glitch over the first half of window 20 -> 21 at the generator's td.
SolverInput Glitched(const SolverInput& in, double gyro_rad_s, double accel_m_s2) {
  SolverInput g = in;
  const int64_t td_ns = int64_t(std::llround(synth::SynthOptions{}.td_s * 1e9));
  const int64_t t0 = g.frames[20].poll_ns + td_ns, t1 = g.frames[21].poll_ns + td_ns;
  const int64_t end = t0 + (t1 - t0) / 2;
  int ng = 0, na = 0;
  for (auto& s : g.imu.gyro) {
    if (s.t_ns > t0 && s.t_ns < end) {
      s.value.x() += gyro_rad_s;
      ++ng;
    }
  }
  for (auto& s : g.imu.accel) {
    if (s.t_ns > t0 && s.t_ns < end) {
      s.value.z() += accel_m_s2;
      ++na;
    }
  }
  if (gyro_rad_s != 0) {
    EXPECT_GE(ng, 4);
  }
  if (accel_m_s2 != 0) {
    EXPECT_GE(na, 4);
  }
  return g;
}

TEST(ImuGlitch, OneWindowFarOffCostsNoMoreThanTheWindow) {
  double clean_sum = 0, glitch_sum = 0;
  for (int seed = 1; seed <= 3; ++seed) {
    std::string shot;
    const SolverInput in = Load(seed, &shot);
    ASSERT_TRUE(in.has_imu);
    const std::string dir = fs::path(shot).parent_path().string();
    const Outcome& clean = Clean(seed, shot, in);
    const Outcome glitch = SolveAndScore(shot, Glitched(in, 2.0, 15.0), dir + "/glitch");
    std::cerr << "seed " << seed << ": clean " << clean.solved << "/" << clean.frames << " frames, "
              << clean.pos_mm << " mm, " << clean.rot_deg << " deg; glitch " << glitch.solved << "/"
              << glitch.frames << " frames, " << glitch.pos_mm << " mm, " << glitch.rot_deg
              << " deg\n";
    EXPECT_EQ(clean.solved, clean.frames);
    EXPECT_EQ(glitch.solved, glitch.frames) << "seed " << seed;
    EXPECT_TRUE(glitch.good) << "seed " << seed;
    EXPECT_TRUE(glitch.named) << "seed " << seed << ": no warning names window 1021-1022";
    clean_sum += clean.pos_mm;
    glitch_sum += glitch.pos_mm;
  }
  std::cerr << "position RMSE summed over seeds 1-3: clean " << clean_sum << " mm, glitch "
            << glitch_sum << " mm (" << glitch_sum / clean_sum << "x)\n";
  EXPECT_LE(glitch_sum, 1.5 * clean_sum);
}

// The gyro alone: the init bridges the step, the solve leaves the window out.
// The accelerometer alone (seeds 1-3): before the first solve's Cauchy loss on
// the windows (SolveOptions::first_solve_imu_cauchy_chi2) seed 1 ended at
// 4.8 mm and 0.99 deg, degraded, against 0.17 mm clean: the init's inertial
// alignment fits every window almost exactly (its per-frame positions and
// velocities are nearly free; the misfit goes into the ties to the vision
// positions), so the window does not stand out there, and the first bundle
// adjustment explained the 0.31 m/s velocity step by a 1 deg tilt spread
// over every window (15.8x the median chi-square, a median 24x the clean
// one's); a Huber cost over 5x the median did not change it.
TEST(ImuGlitch, OneSensorAtATime) {
  double clean_sum = 0, accel_sum = 0;
  for (int seed = 1; seed <= 3; ++seed) {
    std::string shot;
    const SolverInput in = Load(seed, &shot);
    ASSERT_TRUE(in.has_imu);
    const std::string dir = fs::path(shot).parent_path().string();
    const Outcome& clean = Clean(seed, shot, in);
    if (seed == 1) {
      const Outcome g = SolveAndScore(shot, Glitched(in, 2.0, 0.0), dir + "/gyro");
      std::cerr << "gyro glitch: " << g.solved << "/" << g.frames << " frames, " << g.pos_mm
                << " mm, " << g.rot_deg << " deg (clean " << clean.pos_mm << " mm)\n";
      EXPECT_EQ(g.solved, g.frames);
      EXPECT_TRUE(g.good);
      EXPECT_TRUE(g.named);
      EXPECT_LE(g.pos_mm, 1.5 * clean.pos_mm);
    }
    const Outcome a = SolveAndScore(shot, Glitched(in, 0.0, 15.0), dir + "/accel");
    std::cerr << "seed " << seed << ": accel glitch: " << a.solved << "/" << a.frames
              << " frames, " << a.pos_mm << " mm, " << a.rot_deg << " deg (clean " << clean.pos_mm
              << " mm, " << clean.rot_deg << " deg), " << (a.good ? "good" : "not good") << "\n";
    EXPECT_EQ(a.solved, a.frames) << "seed " << seed;
    EXPECT_TRUE(a.good) << "seed " << seed;
    EXPECT_TRUE(a.named) << "seed " << seed << ": no warning names window 1021-1022";
    clean_sum += clean.pos_mm;
    accel_sum += a.pos_mm;
  }
  std::cerr << "accelerometer glitch, position RMSE summed over seeds 1-3: clean " << clean_sum
            << " mm, glitch " << accel_sum << " mm (" << accel_sum / clean_sum << "x)\n";
  EXPECT_LE(accel_sum, 1.5 * clean_sum);
}

}  // namespace
}  // namespace pt
