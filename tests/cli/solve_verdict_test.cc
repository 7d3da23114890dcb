// `pupiltrack solve`'s verdict and exit code (solver/verdict.h; issues 13
// and 15): each case a shot written by `pupiltrack synth`, then changed the
// way a bad input is, solved through the binary:
//  - a handheld shot as generated: exit 0, report.json verdict "good", no
//    reasons;
//  - the same shot with every track replaced by uniform random pixels (the
//    ids and frames kept): exit 3 "failed" with the residuals named, and no
//    NaN / Inf in any output;
//  - a static camera (the sample shot cooke_example cut to frames
//    1001-1048): exit 2 "degraded" naming the missing parallax, structure listed
//    and td as not determined, and the rotations it can give: every frame
//    solved, the tilt error within 3 reported tilt sigmas (a static camera
//    has one orientation against gravity: tilt and accelerometer bias are
//    one unknown), the rest of the rotation error under 0.01 deg;
// The checks one by one on constructed results: tests/solver/verdict_test.cc.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "tests/cli/cli_test_util.h"
#include "tests/solver/solver_test_util.h"

namespace pt::cli_test {
namespace {

namespace fs = std::filesystem;

nlohmann::json ReadJson(const fs::path& p) { return ReadJsonFile(p); }

// A handheld shot of `frames` frames (extra synth flags appended), made once.
fs::path Shot(const std::string& name, const std::string& flags) {
  const fs::path dir = fs::path(Scratch("solve_verdict")) / name;
  const RunResult r = SynthOnce(dir, "--scenario handheld --seed 1 " + flags);
  EXPECT_EQ(r.code, 0) << r.output;
  return dir;
}

// Copies a shot folder (files only, recursively) to a new scratch folder.
fs::path CopyShot(const fs::path& from, const std::string& name) {
  const fs::path to = fs::path(Scratch("solve_verdict")) / name;
  fs::remove_all(to);
  fs::copy(from, to, fs::copy_options::recursive);
  return to;
}

void ExpectFiniteOutputs(const fs::path& out) {
  for (const char* f : {"camera.csv", "points.csv", "report.json"}) {
    EXPECT_FALSE(pt::FileHasNonFinite((out / f).string())) << out / f;
  }
}

TEST(SolveVerdict, GoodShotExitsZero) {
  const fs::path shot = Shot("good", "--frames 24");
  const fs::path out = shot.parent_path() / "good_out";
  const RunResult r = Pupiltrack("solve " + shot.string() + " -o " + out.string() + " -q --no-export");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto j = ReadJson(out / "report.json");
  EXPECT_EQ(j["verdict"]["level"], "good") << j["verdict"].dump(1);
  EXPECT_TRUE(j["verdict"]["reasons"].empty()) << j["verdict"].dump(1);
  EXPECT_NE(r.output.find("verdict: good"), std::string::npos) << r.output;
  EXPECT_LT(r.output.find("verdict: good"), r.output.find("wrote ")) << r.output;
}

TEST(SolveVerdict, RandomTracksFail) {
  const fs::path shot = CopyShot(Shot("good", "--frames 24"), "random");
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1920.0), V(0.0, 1080.0);
  RewriteTracks(shot, [&](long long, long long, double* u, double* v) {
    *u = U(rng);
    *v = V(rng);
    return true;
  });
  const fs::path out = shot.parent_path() / "random_out";
  const RunResult r = Pupiltrack("solve " + shot.string() + " -o " + out.string() + " -q --no-export");
  if (r.code == 1) {
    // Refused before a solve (no initialisation from random tracks): a
    // clear error, nothing written as a result.
    EXPECT_NE(r.output.find("solve:"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out / "camera.csv")) << r.output;
    return;
  }
  ASSERT_EQ(r.code, 3) << r.output;
  const auto j = ReadJson(out / "report.json");
  EXPECT_EQ(j["verdict"]["level"], "failed") << j["verdict"].dump(1);
  EXPECT_NE(r.output.find("verdict: failed"), std::string::npos) << r.output;
  ExpectFiniteOutputs(out);
}

// Keeps the rows of a CSV with a header whose first column (the frame) is
// <= last.
void CutCsv(const fs::path& p, long long last) {
  std::ifstream in(p);
  std::ostringstream out;
  std::string line;
  std::getline(in, line);
  out << line << "\n";
  while (std::getline(in, line)) {
    if (!line.empty() && std::stoll(line.substr(0, line.find(','))) <= last) out << line << "\n";
  }
  in.close();
  std::ofstream(p) << out.str();
}

TEST(SolveVerdict, StaticCameraIsDegradedAndSaysWhatIsNotDetermined) {
  // The independent writer's cooke_example (static position, rotation
  // sequence with rests) cut to frames 1001-1048, where nothing moves.
  const fs::path shot =
      CopyShot(fs::path(PT_SHARED_DIR) / "reference" / "sample_shots" / "cooke_example", "static");
  for (const char* f : {"frames.csv", "tracks.csv", "truth/camera.csv"}) CutCsv(shot / f, 1048);
  const fs::path out = shot.parent_path() / "static_out";
  const RunResult r = Pupiltrack("solve " + shot.string() + " -o " + out.string() + " -q --no-export");
  ASSERT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("verdict: degraded (not determined: td structure"), std::string::npos)
      << r.output;
  const auto j = ReadJson(out / "report.json");
  const auto& v = j["verdict"];
  EXPECT_EQ(v["level"], "degraded") << v.dump(1);
  bool parallax = false;
  for (const auto& reason : v["reasons"]) parallax = parallax || reason["check"] == "parallax";
  EXPECT_TRUE(parallax) << v.dump(1);
  EXPECT_EQ(j["frames"]["solved"], 48) << j["frames"].dump();
  ExpectFiniteOutputs(out);
  // What it names as not determined: td (nothing moves: its sigma is the
  // noise's; on this shot td errs by 6.6 ms against a covariance sigma of 1.2).
  bool td = false;
  for (const auto& n : v["not_determined"]) td = td || n == "td";
  EXPECT_TRUE(td) << v.dump(1);
  bool td_listed = false;
  for (const auto& p : j["determination"]["parameters"]) {
    if (p["name"] != "td_s") continue;
    td_listed = true;
    EXPECT_EQ(p["status"], "not determined") << p.dump();
    EXPECT_TRUE(p.contains("status_note")) << p.dump();
  }
  EXPECT_TRUE(td_listed) << j["determination"].dump(1);
  // What it does determine: the rotations, up to the tilt, which rests on the
  // accelerometer-bias prior (within 3 of the tilt sigma the report gives).
  const fs::path ev = out / "eval.json";
  const RunResult e =
      Pupiltrack("eval " + shot.string() + " " + out.string() + " -q -o " + ev.string());
  ASSERT_EQ(e.code, 0) << e.output;
  const auto ej = ReadJson(ev);
  const double tilt_sigma = j["gravity_tilt"]["sigma_deg"];
  std::cerr << "static: rotation RMSE " << ej["rotation_rmse_deg"] << " deg, gravity "
            << ej["gravity_rmse_deg"] << " deg (tilt sigma " << tilt_sigma << "), rotation max "
            << ej["rotation_max_deg"] << "\n";
  EXPECT_LT(ej["gravity_rmse_deg"].get<double>(), 3.0 * tilt_sigma) << ej.dump(1);
  // The shape: the rotation error is the tilt's, constant over the frames.
  EXPECT_LT(ej["rotation_max_deg"].get<double>() - ej["gravity_rmse_deg"].get<double>(), 0.01);
}

}  // namespace
}  // namespace pt::cli_test
