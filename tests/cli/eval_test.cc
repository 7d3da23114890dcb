// `pupiltrack eval`: truth against itself moved by a known yaw and
// translation is reported as exact, with JSON output; errors exit 1.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/csv.h"
#include "tests/cli/cli_test_util.h"

namespace {

namespace fs = std::filesystem;

using CmdRun = pt::cli_test::RunResult;
using pt::cli_test::RunCommand;

const std::string kExe = std::string(PT_BINARY_DIR) + "/pupiltrack";

TEST(CliEval, ReportsAKnownYawAndTranslation) {
  const fs::path base = fs::path(PT_BINARY_DIR) / "test_scratch" / "cli_eval";
  fs::remove_all(base);
  const fs::path shot = base / "shot", solve = base / "solve";
  ASSERT_EQ(
      RunCommand(kExe + " synth --ideal-take --scenario dolly -q -o " + shot.string() + " --frames 24").code, 0);
  fs::create_directories(solve);
  // camera.csv = Rz(-psi) (truth - t): yaw psi = 30 deg, t = (1, 2, 0).
  auto truth = pt::CsvTable::Read((shot / "truth" / "camera.csv").string(),
                                  {"frame", "time_s", "tx", "ty", "tz", "qw", "qx", "qy", "qz"});
  ASSERT_TRUE(truth.ok());
  const double psi = 30.0 * M_PI / 180.0;
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()).matrix();
  const Eigen::Vector3d t(1, 2, 0);
  std::ostringstream csv;
  csv.precision(15);
  csv << "frame,time_s,tx,ty,tz,qw,qx,qy,qz\n";
  for (size_t r = 0; r < truth->rows(); ++r) {
    const Eigen::Vector3d p(*truth->GetDouble(r, "tx"), *truth->GetDouble(r, "ty"),
                            *truth->GetDouble(r, "tz"));
    const Eigen::Quaterniond q(*truth->GetDouble(r, "qw"), *truth->GetDouble(r, "qx"),
                               *truth->GetDouble(r, "qy"), *truth->GetDouble(r, "qz"));
    const Eigen::Vector3d a = Rz.transpose() * (p - t);
    const Eigen::Quaterniond qa(Rz.transpose() * q.toRotationMatrix());
    csv << *truth->GetInt(r, "frame") << "," << *truth->GetDouble(r, "time_s") << "," << a.x()
        << "," << a.y() << "," << a.z() << "," << qa.w() << "," << qa.x() << "," << qa.y() << ","
        << qa.z() << "\n";
  }
  std::ofstream(solve / "camera.csv") << csv.str();
  const fs::path json = base / "eval.json";
  const CmdRun r =
      RunCommand(kExe + " eval " + shot.string() + " " + solve.string() + " --tracks " +
                 (shot / "tracks.csv").string() + " -o " + json.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("position RMSE"), std::string::npos) << r.output;
  std::ifstream in(json);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_NEAR(j["alignment"]["yaw_deg"].get<double>(), 30.0, 1e-6);
  EXPECT_LT(j["position_max_m"].get<double>(), 1e-8);
  EXPECT_LT(j["rotation_rmse_deg"].get<double>(), 1e-6);
  EXPECT_EQ(j["per_frame"].size(), 24u);
  EXPECT_GT(j["tracks"]["n_observations"].get<int>(), 1000);
  // Errors: no camera.csv.
  const CmdRun bad = RunCommand(kExe + " eval " + shot.string() + " " + base.string());
  EXPECT_EQ(bad.code, 1) << bad.output;
  EXPECT_NE(bad.output.find("camera.csv"), std::string::npos) << bad.output;
}

// A nodal pan's truth under a known similarity (170 deg, scale 1e-3, a
// shift), scored --vision-only: the positions span nothing, so the
// similarity is degenerate; eval must say so and take the rotation from the
// rotations (rotation errors ~0, not the position-noise rotation).
TEST(CliEval, NodalPanVisionOnlyIsADegenerateSimilaritySaidAndScoredExactly) {
  const fs::path base = fs::path(PT_BINARY_DIR) / "test_scratch" / "cli_eval_nodal";
  fs::remove_all(base);
  const fs::path shot = base / "shot", solve = base / "solve";
  ASSERT_EQ(
      RunCommand(kExe + " synth --ideal-take --scenario nodal_pan -q -o " + shot.string() + " --frames 24")
          .code,
      0);
  fs::create_directories(solve);
  auto truth = pt::CsvTable::Read((shot / "truth" / "camera.csv").string(),
                                  {"frame", "time_s", "tx", "ty", "tz", "qw", "qx", "qy", "qz"});
  ASSERT_TRUE(truth.ok());
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(170 * M_PI / 180, Eigen::Vector3d(0.4, -0.3, 1).normalized()).matrix();
  const Eigen::Vector3d t(0.5, -1, 2);
  const double s = 1e-3;
  std::ostringstream csv;
  csv.precision(17);
  csv << "frame,time_s,tx,ty,tz,qw,qx,qy,qz\n";
  for (size_t r = 0; r < truth->rows(); ++r) {
    const Eigen::Vector3d p(*truth->GetDouble(r, "tx"), *truth->GetDouble(r, "ty"),
                            *truth->GetDouble(r, "tz"));
    const Eigen::Quaterniond q(*truth->GetDouble(r, "qw"), *truth->GetDouble(r, "qx"),
                               *truth->GetDouble(r, "qy"), *truth->GetDouble(r, "qz"));
    const Eigen::Vector3d a = R.transpose() * (p - t) / s;
    const Eigen::Quaterniond qa(R.transpose() * q.toRotationMatrix());
    csv << *truth->GetInt(r, "frame") << "," << *truth->GetDouble(r, "time_s") << "," << a.x()
        << "," << a.y() << "," << a.z() << "," << qa.w() << "," << qa.x() << "," << qa.y() << ","
        << qa.z() << "\n";
  }
  std::ofstream(solve / "camera.csv") << csv.str();
  const fs::path json = base / "eval.json";
  const CmdRun r = RunCommand(kExe + " eval --vision-only " + shot.string() + " " +
                              solve.string() + " -o " + json.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("similarity degenerate"), std::string::npos) << r.output;
  std::ifstream in(json);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["alignment"]["rotation_from_rotations"], true);
  EXPECT_LT(j["alignment"]["position_spreads_m"][1].get<double>(), 0.05);
  // camera.csv carries 17 digits: rotation errors at the quaternion rounding.
  EXPECT_LT(j["rotation_max_deg"].get<double>(), 1e-6);
  EXPECT_LT(j["position_max_m"].get<double>(), 1e-8);
  EXPECT_TRUE(j["scale_error"].is_null());  // nodal: no scale to measure
}

}  // namespace
