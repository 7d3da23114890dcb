// `pupiltrack synth`: the end-of-session check (handheld, 24 frames, the
// independent checker), options, and errors.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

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
      RunCommand(kExe + " synth --scenario handheld -o " + dir.string() + " --frames 24");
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
  const CmdRun r = RunCommand(kExe + " synth --scenario dolly -q -o " + dir.string() +
                              " --frames 12 --noise-px 0.5 --outliers 0 --seed 4");
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(dir / "truth" / "params.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["tracks"]["sigma_px"], 0.5);
  EXPECT_EQ(j["tracks"]["n_outliers"], 0);
  EXPECT_EQ(j["seed"], 4);
  EXPECT_EQ(j["scenario"], "dolly");
}

TEST(CliSynth, BadOptionsExit2) {
  const std::string dir = (fs::path(PT_BINARY_DIR) / "test_scratch" / "cli_synth_bad").string();
  EXPECT_NE(RunCommand(kExe + " synth --scenario nope -o " + dir).code, 0);
  EXPECT_NE(RunCommand(kExe + " synth --scenario dolly -o " + dir + " --outliers 2").code, 0);
  const CmdRun r =
      RunCommand(kExe + " synth --scenario cooke_example -q -o " + dir + " --frames 5 --images");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("no scene"), std::string::npos) << r.output;
}

}  // namespace
