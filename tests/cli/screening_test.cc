// Issue 15, input screening seen from the command line: a shot whose files
// hold values outside the physical ranges (docs/shot_screening.md) makes
// `pupiltrack solve` and `pupiltrack imu` fail before any work, with an error
// naming the file and the value, and writes no solve output. Before, K1 = 1e30
// and a 2e9 x 2e9 image exited 0 with 0 of 24 frames solved (or surfaced as
// "internal error: std::bad_alloc"), a width of 3e9 overflowed into
// "must be > 0", a pitch of 1e300 read as "no track is seen in two frames" and
// an all-zero lens_k61.bin decoded to accelerations of 0 m/s^2.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "cli_test_util.h"
#include "core/binary_io.h"

namespace pt::cli_test {
namespace {

namespace fs = std::filesystem;

const std::string kSample = std::string(PT_SHARED_DIR) + "/reference/sample_shots/handheld_48";

std::string Slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// A writable copy of the sample shot's inputs (no truth/).
std::string CopyShot(const std::string& name) {
  const std::string dir = Scratch("screening/" + name) + "/shot";
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const char* f : {"shot.json", "kdi.bin", "lens_k61.bin", "lens_distortion.bin",
                        "lens_shading.bin", "frames.csv", "tracks.csv"})
    fs::copy_file(kSample + "/" + f, dir + "/" + f);
  return dir;
}

// Replaces the first match of `re` in SHOT/shot.json.
void EditManifest(const std::string& shot, const std::string& re, const std::string& with) {
  const std::string text = Slurp(shot + "/shot.json");
  const std::string edited = std::regex_replace(text, std::regex(re), with,
                                                std::regex_constants::format_first_only);
  ASSERT_NE(text, edited) << re;
  std::ofstream(shot + "/shot.json") << edited;
}

// Runs `pupiltrack solve SHOT -o OUT`; OUT is beside the shot.
RunResult Solve(const std::string& shot) {
  const std::string out = fs::path(shot).parent_path().string() + "/out";
  fs::remove_all(out);
  return Pupiltrack("solve " + shot + " -o " + out + " -q");
}

void ExpectRefused(const RunResult& r, const std::string& shot, const std::string& needle) {
  EXPECT_NE(r.code, 0) << r.output;
  EXPECT_NE(r.output.find(needle), std::string::npos) << "expected: " << needle << "\n" << r.output;
  EXPECT_EQ(r.output.find("bad_alloc"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
  const std::string out = fs::path(shot).parent_path().string() + "/out";
  EXPECT_FALSE(fs::exists(out + "/camera.csv")) << r.output;
  EXPECT_FALSE(fs::exists(out + "/report.json")) << r.output;
}

TEST(CliScreening, LensK1Of1e30IsRefused) {
  const std::string shot = CopyShot("k1");
  auto v = ReadFloat32File(shot + "/lens_distortion.bin", {42});
  ASSERT_TRUE(v.ok()) << v.error();
  (*v)[14] = 1e30f;  // K1 c0 (value 15)
  ASSERT_TRUE(WriteFloat32File(shot + "/lens_distortion.bin", *v).ok());
  ExpectRefused(Solve(shot), shot,
                shot + "/lens_distortion.bin: K1 (values 15-18) reaches 1e+30 at d_n = 0, outside "
                       "the plausible [-10, 10]");
}

TEST(CliScreening, HugeImageIsRefused) {
  const std::string shot = CopyShot("huge");
  EditManifest(shot, "\"height\": 1080", "\"height\": 2000000000");
  EditManifest(shot, "\"width\": 1920", "\"width\": 2000000000");
  ExpectRefused(Solve(shot), shot,
                shot + "/shot.json: key 'image.width' is 2000000000, must be an integer in "
                       "[1, 32768] pixels");
}

TEST(CliScreening, OverflowingWidthIsNamed) {
  const std::string shot = CopyShot("width");
  EditManifest(shot, "\"width\": 1920", "\"width\": 3000000000");
  ExpectRefused(Solve(shot), shot, shot + "/shot.json: key 'image.width' is 3000000000");
}

TEST(CliScreening, PixelPitchOf1e300IsRefused) {
  const std::string shot = CopyShot("pitch");
  EditManifest(shot, "\"pixel_pitch_mm\": 0.0165", "\"pixel_pitch_mm\": 1e300");
  ExpectRefused(Solve(shot), shot,
                shot + "/shot.json: key 'image.pixel_pitch_mm' is 1e+300, outside the plausible "
                       "[0.0001, 1]");
}

TEST(CliScreening, AllZeroK61IsRefused) {
  const std::string shot = CopyShot("k61");
  ASSERT_TRUE(WriteFileBytes(shot + "/lens_k61.bin", std::vector<uint8_t>(180, 0)).ok());
  const std::string needle =
      shot + "/lens_k61.bin: accelerometer matrix (values 1-9) is all zeros";
  ExpectRefused(Solve(shot), shot, needle);
  const RunResult imu = Pupiltrack("imu " + shot + " -o " + shot + "/../imu.csv");
  EXPECT_EQ(imu.code, 1) << imu.output;
  EXPECT_NE(imu.output.find(needle), std::string::npos) << imu.output;
}

// The unchanged copy loads: the refusals above come from the edits.
TEST(CliScreening, UnchangedCopyDecodes) {
  const std::string shot = CopyShot("control");
  const RunResult imu = Pupiltrack("imu " + shot + " -o " + shot + "/../imu.csv");
  EXPECT_EQ(imu.code, 0) << imu.output;
}

}  // namespace
}  // namespace pt::cli_test
