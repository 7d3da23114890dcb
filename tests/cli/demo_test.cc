// `pupiltrack demo`: the README's first command runs the main job end to end
// and prints every stage's table, with the physics the generator put in: every
// rotation recovered as -90 degrees within what gyro noise and bias allow.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

TEST(CliDemo, RunsAndRecoversTheRotations) {
  const fs::path dir = fs::path(PT_BINARY_DIR) / "test_scratch" / "cli_demo";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string out = (dir / "stdout.txt").string();
  const std::string cmd = std::string(PT_BINARY_DIR) + "/pupiltrack demo -o " +
                          (dir / "run").string() + " > " + out + " 2>&1";
  const int status = std::system(cmd.c_str());
  std::ifstream f(out);
  std::stringstream s;
  s << f.rdbuf();
  const std::string text = s.str();
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << text;
  for (const char* needle : {"[1/3] generating", "[2/3] decoding", "[3/3] scoring",
                             "dropped polls:  0", "sample times vs truth"}) {
    EXPECT_NE(text.find(needle), std::string::npos) << needle << "\n" << text;
  }
  EXPECT_TRUE(fs::exists(dir / "run" / "shot" / "kdi.bin"));
  // Each rotation line: "... about FP z (truth -90)  <angle>  <axis err>".
  // Gyro white noise 2e-4 rad/s/sqrt(Hz) over ~1.7 s integrates to ~0.015 deg;
  // the bias, removed from the preceding rest's mean, leaves a residual random
  // walk of ~2e-5 * sqrt(2 s) * 1.7 s ~ 3e-3 deg. 0.1 deg is > 5 sigma.
  const std::regex rot(R"(about FP ([xyz]) \(truth -90\)\s+(-?[0-9.]+)\s+([0-9.]+))");
  int n = 0;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), rot); it != std::sregex_iterator();
       ++it, ++n) {
    EXPECT_NEAR(std::stod((*it)[2]), -90.0, 0.1) << (*it)[0];
    EXPECT_LT(std::stod((*it)[3]), 0.1) << (*it)[0];
  }
  EXPECT_EQ(n, 3) << text;
}

}  // namespace
