// `pupiltrack synth`: the end-of-session check (handheld, 24 frames, the
// independent checker), the real-take default and its flags, options, and
// errors.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "imageio/image_io.h"
#include "tests/cli/cli_test_util.h"

namespace {

namespace fs = std::filesystem;

using CmdRun = pt::cli_test::RunResult;
using pt::cli_test::RunCommand;

const std::string kExe = std::string(PT_BINARY_DIR) + "/pupiltrack";

TEST(CliSynth, HandheldPassesTheChecker) {
  const fs::path dir = fs::path(PT_BINARY_DIR) / "test_scratch" / "cli_synth_handheld";
  fs::remove_all(dir);
  const CmdRun r =
      RunCommand(kExe + " synth --ideal-take --scenario handheld -o " + dir.string() + " --frames 24");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("24 frames"), std::string::npos) << r.output;
  const CmdRun c =
      RunCommand("python3 " + std::string(PT_SHARED_DIR) + "/tools/check_shot.py " + dir.string());
  EXPECT_EQ(c.code, 0) << c.output;
  EXPECT_NE(c.output.find(" 0 problem(s)"), std::string::npos) << c.output;
  EXPECT_TRUE(fs::exists(dir / "tracks.csv"));
  EXPECT_TRUE(fs::exists(dir / "truth" / "tracks_clean.csv"));
}

TEST(CliSynth, NoiseAndOutlierOptionsReachParams) {
  const fs::path dir = fs::path(PT_BINARY_DIR) / "test_scratch" / "cli_synth_opts";
  fs::remove_all(dir);
  const CmdRun r = RunCommand(kExe + " synth --ideal-take --scenario dolly -q -o " + dir.string() +
                              " --frames 12 --noise-px 0.5 --outliers 0 --seed 4");
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(dir / "truth" / "params.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["tracks"]["sigma_px"], 0.5);
  EXPECT_EQ(j["tracks"]["n_outliers"], 0);
  EXPECT_EQ(j["seed"], 4);
  EXPECT_EQ(j["scenario"], "dolly");
}

// One 1920x1080 frame with motion blur from the exact trajectory, written
// as a 16-bit PNG, the render settings recorded in truth/params.json; with
// --exposure-tstop T the frame is the compensated one (same blur, same
// seed) times (T / tstop)^2, the frame's tstop from frames.csv: the image
// means differ by that factor within their noise and rounding (2 million
// pixels: ~1e-4 relative).
TEST(CliSynth, ImagesWithMotionBlurAndIrisExposure) {
  const fs::path dir = fs::path(PT_BINARY_DIR) / "test_scratch" / "cli_synth_blur";
  const fs::path dir0 = fs::path(PT_BINARY_DIR) / "test_scratch" / "cli_synth_blur0";
  fs::remove_all(dir);
  fs::remove_all(dir0);
  const std::string common =
      " synth --ideal-take --scenario handheld -q --frames 1 --images --motion-blur 2 "
      "--shutter 90 -o ";
  const CmdRun r = RunCommand(kExe + common + dir.string() + " --exposure-tstop 2.8");
  ASSERT_EQ(r.code, 0) << r.output;
  const CmdRun r0 = RunCommand(kExe + common + dir0.string());
  ASSERT_EQ(r0.code, 0) << r0.output;
  std::ifstream png(dir / "images" / "frame_001001.png", std::ios::binary);
  ASSERT_TRUE(png.good());
  unsigned char h[26];
  png.read(reinterpret_cast<char*>(h), 26);
  ASSERT_TRUE(png.good());
  EXPECT_EQ(h[1], 'P');
  EXPECT_EQ(h[2], 'N');
  EXPECT_EQ(h[3], 'G');
  EXPECT_EQ((h[16] << 24) | (h[17] << 16) | (h[18] << 8) | h[19], 1920);  // IHDR width
  EXPECT_EQ((h[20] << 24) | (h[21] << 16) | (h[22] << 8) | h[23], 1080);
  EXPECT_EQ(h[24], 16);  // bit depth

  std::ifstream in(dir / "truth" / "params.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_TRUE(j.contains("images"));
  EXPECT_EQ(j["images"]["motion_blur_samples"], 2);
  EXPECT_EQ(j["images"]["shutter_angle_deg"], 90.0);
  EXPECT_NEAR(j["images"]["exposure_s"].get<double>(), 0.25 / 24.0, 1e-12);
  EXPECT_EQ(j["images"]["exposure_reference_tstop"], 2.8);
  EXPECT_EQ(j["seed"], 1);  // the shot's own keys are kept

  // The frame's T-stop (frames.csv row 1).
  std::ifstream frames(dir / "frames.csv");
  std::string header, row;
  std::getline(frames, header);
  std::getline(frames, row);
  double tstop = 0;
  ASSERT_EQ(std::sscanf(row.c_str(), "%*d,%*f,%lf", &tstop), 1) << row;
  auto mean_of = [](const fs::path& path) {
    pt::Result<pt::Image> im = pt::ReadImage(path.string());
    EXPECT_TRUE(im.ok()) << im.error();
    double sum = 0;
    for (uint16_t v : im->u16) sum += v;
    return sum / double(im->u16.size());
  };
  const double m = mean_of(dir / "images" / "frame_001001.png");
  const double m0 = mean_of(dir0 / "images" / "frame_001001.png");
  EXPECT_NEAR(m / m0, (2.8 / tstop) * (2.8 / tstop), 1e-3) << "T" << tstop;

  EXPECT_NE(RunCommand(kExe + " synth --scenario handheld -q -o " + dir.string() +
                       " --frames 1 --images --motion-blur 0")
                .code,
            0);
  EXPECT_NE(RunCommand(kExe + " synth --scenario handheld -q -o " + dir.string() +
                       " --frames 1 --images --exposure-tstop -1")
                .code,
            0);
}

// Without flags a shot is a real take (issue 13): handheld rests 2 s before
// and after its 48 frames of motion (48 + 4.5 s x 24 = 156 frames), a bump in
// the first rest, the IMU at 5x the datasheet noise with consumer-MEMS
// turn-on biases and wander; the real take passes the independent checker;
// --ideal-take writes none of it, and each flag overrides its part.
TEST(CliSynth, RealTakeByDefault) {
  const fs::path root = fs::path(PT_BINARY_DIR) / "test_scratch" / "cli_synth_take";
  fs::remove_all(root);
  const CmdRun r = RunCommand(kExe + " synth --scenario handheld -o " + (root / "real").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("156 frames"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("take: rests of 2 s, a bump"), std::string::npos) << r.output;
  const CmdRun c = RunCommand("python3 " + std::string(PT_SHARED_DIR) + "/tools/check_shot.py " +
                              (root / "real").string());
  EXPECT_EQ(c.code, 0) << c.output;
  const nlohmann::json real = pt::cli_test::ReadJsonFile(root / "real" / "truth" / "params.json");
  ASSERT_TRUE(real.contains("take")) << real.dump();
  EXPECT_EQ(real["take"]["rest"]["rest_s"], 2.0);
  EXPECT_EQ(real["take"]["rest"]["motion_frames"], 48);
  EXPECT_TRUE(real["take"].contains("bump"));
  EXPECT_EQ(real["n_frames"], 156);

  ASSERT_EQ(RunCommand(kExe + " synth --ideal-take --scenario handheld -q -o " +
                       (root / "ideal").string())
                .code,
            0);
  const nlohmann::json ideal = pt::cli_test::ReadJsonFile(root / "ideal" / "truth" / "params.json");
  EXPECT_FALSE(ideal.contains("take"));
  EXPECT_EQ(ideal["n_frames"], 48);
  for (const char* s : {"accel", "gyro"}) {
    SCOPED_TRACE(s);
    EXPECT_NEAR(real["imu"][s]["noise_density"].get<double>(),
                5.0 * ideal["imu"][s]["noise_density"].get<double>(), 1e-15);
    EXPECT_NEAR(real["imu"][s]["bias_rw"].get<double>(),
                5.0 * ideal["imu"][s]["bias_rw"].get<double>(), 1e-15);
  }
  EXPECT_EQ(real["imu"]["accel"]["bias0_sigma"], 0.1);
  EXPECT_EQ(real["imu"]["gyro"]["bias0_sigma"], 0.05);
  EXPECT_EQ(ideal["imu"]["gyro"]["bias0_sigma"], 0.002);
  ASSERT_TRUE(real["imu_bias_wander"]["gyro"].is_array()) << real["imu_bias_wander"].dump();
  EXPECT_EQ(std::abs(real["imu_bias_wander"]["gyro"][0]["amplitude"].get<double>()), 0.002);

  // Flags override the preset part by part: no rest, no bump, datasheet noise
  // and biases, no wander = the ideal take, byte for byte.
  ASSERT_EQ(RunCommand(kExe + " synth --scenario handheld -q --rest 0 --no-bump "
                       "--imu-noise-scale 1 --datasheet-turn-on-bias --no-imu-bias-wander -o " +
                       (root / "flags").string())
                .code,
            0);
  for (const char* f : {"kdi.bin", "tracks.csv", "frames.csv", "truth/camera.csv"}) {
    std::ifstream a(root / "ideal" / f, std::ios::binary), b(root / "flags" / f, std::ios::binary);
    const std::string sa((std::istreambuf_iterator<char>(a)), {}), sb((std::istreambuf_iterator<char>(b)), {});
    EXPECT_FALSE(sa.empty()) << f;
    EXPECT_TRUE(sa == sb) << f;
  }
  // A --frames too short for the rests says what to do.
  const CmdRun s = RunCommand(kExe + " synth --scenario handheld -q --frames 24 -o " +
                              (root / "short").string());
  EXPECT_NE(s.code, 0);
  EXPECT_NE(s.output.find("--rest 0"), std::string::npos) << s.output;
  // Conflicting flags are refused.
  EXPECT_NE(RunCommand(kExe + " synth --scenario handheld -q --bump --no-bump -o " +
                       (root / "bad").string())
                .code,
            0);
}

TEST(CliSynth, BadOptionsExit1) {
  const std::string dir = (fs::path(PT_BINARY_DIR) / "test_scratch" / "cli_synth_bad").string();
  EXPECT_NE(RunCommand(kExe + " synth --scenario nope -o " + dir).code, 0);
  EXPECT_NE(RunCommand(kExe + " synth --scenario dolly -o " + dir + " --outliers 2").code, 0);
  const CmdRun r =
      RunCommand(kExe + " synth --scenario cooke_example -q -o " + dir + " --frames 5 --images");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("no scene"), std::string::npos) << r.output;
}

}  // namespace
