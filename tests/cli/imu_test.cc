// `pupiltrack imu`: runs the built executable on a sample shot and on damaged
// copies of it; checks the exit code, the summary and the error message.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

const std::string kExe = std::string(PT_BINARY_DIR) + "/pupiltrack";
const std::string kShot = std::string(PT_SHARED_DIR) + "/reference/sample_shots/cooke_example";

std::string Scratch(const std::string& name) {
  const fs::path p = fs::path(PT_BINARY_DIR) / "test_scratch" / ("cli_imu_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

std::string Slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

struct RunResult {
  int code;
  std::string out, err;
};

RunResult RunImu(const std::string& args, const std::string& dir) {
  const std::string out = dir + "/stdout.txt", err = dir + "/stderr.txt";
  const int status = std::system((kExe + " imu " + args + " > " + out + " 2> " + err).c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp(out), Slurp(err)};
}

// A copy of the sample shot's decoding inputs, for damaging.
std::string CopyShot(const std::string& name) {
  const std::string dir = Scratch(name) + "/shot";
  fs::create_directories(dir);
  for (const char* f : {"shot.json", "kdi.bin", "lens_k61.bin"})
    fs::copy_file(kShot + "/" + f, dir + "/" + f);
  return dir;
}

TEST(CliImu, DecodesSampleShotAndWritesCsv) {
  const std::string dir = Scratch("ok");
  const RunResult r = RunImu(kShot + " -o " + dir + "/imu.csv", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* s : {"polls:          300 (frames 1001 .. 1300)", "dropped polls:  0",
                        "accel:          3000 samples", "gyro:           2952 samples",
                        "age-check failures: 0", "burst gaps:     0", "rate mean"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  const std::string csv = Slurp(dir + "/imu.csv");
  EXPECT_EQ(csv.rfind("sensor,t_s,x,y,z\n", 0), 0u);
  size_t lines = 0;
  for (char c : csv) lines += c == '\n';
  EXPECT_EQ(lines, 1u + 3000 + 2952 + 300);
}

TEST(CliImu, HelpExitsZero) {
  const std::string dir = Scratch("help");
  const RunResult r = RunImu("--help", dir);
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("-o,--output"), std::string::npos) << r.out;
}

TEST(CliImu, MissingShotFails) {
  const std::string dir = Scratch("missing");
  const RunResult r = RunImu(dir + "/no_such_shot", dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("no_such_shot/shot.json"), std::string::npos) << r.err;
}

// An unknown sensor type in the first burst of the first record (byte 8 + 6 +
// 10 = 24): error naming kdi.bin and byte 24, exit code 1.
TEST(CliImu, DamagedKdiNamesFileAndByte) {
  const std::string shot = CopyShot("damaged");
  {
    std::fstream f(shot + "/kdi.bin", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(24);
    f.put(char(7));
  }
  const RunResult r = RunImu(shot, fs::path(shot).parent_path().string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("kdi.bin: byte 24:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("unknown sensor type 7"), std::string::npos) << r.err;
}

TEST(CliImu, ShortK61Fails) {
  const std::string shot = CopyShot("k61");
  fs::resize_file(shot + "/lens_k61.bin", 100);
  const RunResult r = RunImu(shot, fs::path(shot).parent_path().string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("lens_k61.bin: 100 bytes"), std::string::npos) << r.err;
}

// A truncated last record is not an error: reported in the summary.
TEST(CliImu, TruncatedTailIsReported) {
  const std::string shot = CopyShot("trunc");
  fs::resize_file(shot + "/kdi.bin", fs::file_size(shot + "/kdi.bin") - 5);
  const RunResult r = RunImu(shot, fs::path(shot).parent_path().string());
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("polls:          299"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("truncated last record at byte"), std::string::npos) << r.out;
}

}  // namespace
