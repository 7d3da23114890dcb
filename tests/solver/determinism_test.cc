// The solve is deterministic (issue 12): the nodal pan of the scenario tests
// (seed 1, 96 frames), solved three times at --threads 2 and once at 1,
// gives byte-identical camera.csv and points.csv and the same report.json
// apart from its timings and the thread count it records. Before issue 12
// the accelerometer bias sigmas of this shot moved by 3x between identical
// runs (Ceres' multithreaded sums, and an information matrix with negative
// eigenvalues from the landmark elimination; solver/covariance.h).
//
// Also asserted on the same solve: the marginal information was positive
// definite (no pseudo-inverse, no undetermined direction) and report.json
// carries the determination of every reported scalar.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "datasets_synth/synth.h"
#include "solver/outputs.h"
#include "solver/solve.h"

namespace pt {
namespace {

std::string ReadFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// report.json without what legitimately differs between runs.
std::string ReportWithoutTimings(const std::string& path) {
  nlohmann::json j = nlohmann::json::parse(ReadFile(path));
  j.erase("timings");
  j["options"].erase("threads");
  return j.dump(1);
}

TEST(Determinism, NodalPanSameBitsEveryRunAndThreadCount) {
  const std::string dir = std::string(PT_BINARY_DIR) + "/test_scratch/solver_determinism";
  std::filesystem::remove_all(dir);
  synth::SynthOptions so;
  so.scenario = "nodal_pan";
  so.seed = 1;
  const Status gs = synth::GenerateSynthShot(so, dir + "/shot");
  ASSERT_TRUE(gs.ok()) << gs.error();

  const std::vector<int> threads = {2, 2, 2, 1};
  std::vector<std::string> outs;
  std::vector<double> sigma_ba_z;
  for (size_t run = 0; run < threads.size(); ++run) {
    SolveOptions opt;
    opt.num_threads = threads[run];
    SolverInput input;
    auto r = SolveShot(dir + "/shot", opt, &input);
    ASSERT_TRUE(r.ok()) << r.error();
    const std::string out = dir + "/out" + std::to_string(run);
    const Status ws = WriteSolveOutputs(out, input, r.value(), opt);
    ASSERT_TRUE(ws.ok()) << ws.error();
    outs.push_back(out);
    sigma_ba_z.push_back(r->uncertainty.bias_sigma[2]);
    std::cerr << "run " << run << " (threads " << threads[run] << "): b_a[2] "
              << r->state.bias[0][2] << " sigma " << r->uncertainty.bias_sigma[2] << ", td sigma "
              << r->uncertainty.td_sigma_s * 1e3 << " ms\n";
    if (run == 0) {
      EXPECT_TRUE(r->uncertainty.covariance_ok);
      EXPECT_EQ(r->uncertainty.determination.size(), 10u);  // td, 6 biases, 2 tilt, scale
      for (const auto& w : r->warnings) {
        EXPECT_EQ(w.find("do not determine"), std::string::npos) << w;
      }
    }
  }
  for (size_t run = 1; run < outs.size(); ++run) {
    SCOPED_TRACE(outs[run]);
    EXPECT_EQ(sigma_ba_z[run], sigma_ba_z[0]);
    EXPECT_EQ(ReadFile(outs[run] + "/camera.csv"), ReadFile(outs[0] + "/camera.csv"));
    EXPECT_EQ(ReadFile(outs[run] + "/points.csv"), ReadFile(outs[0] + "/points.csv"));
    EXPECT_EQ(ReportWithoutTimings(outs[run] + "/report.json"),
              ReportWithoutTimings(outs[0] + "/report.json"));
  }
  const nlohmann::json rep = nlohmann::json::parse(ReadFile(outs[0] + "/report.json"));
  ASSERT_TRUE(rep.contains("determination"));
  bool found = false;
  for (const auto& p : rep["determination"]["parameters"]) {
    if (p["name"] == "accel_bias_z") {
      found = true;
      EXPECT_TRUE(p["sigma"].is_number());
      EXPECT_TRUE(p.contains("status"));
      EXPECT_TRUE(p.contains("data_information_ratio"));
    }
  }
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace pt
