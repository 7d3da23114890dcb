// pupiltrack demo: the main job on a built-in default.
//
// Today (the inertial pipeline and the lens model are in; the solve is being
// built): generate the seed's section 6 test sequence (scenario cooke_example)
// as a complete shot folder, decode it with the real decoder, and score what
// the decoder and the preintegration recover against the generator's truth:
//   - in every rest, the angle between the mean accelerometer vector and the
//     expected B-frame up vector (R_FP_B^T * FP up), and its magnitude vs g;
//   - for every -90 degree rotation, the gyro preintegrated over the move
//     (bias from the preceding rest) expressed about FP axes, vs the truth;
//   - decoded sample times vs the true sample times (150 kHz ticks).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "core/csv.h"
#include "core/frames.h"
#include "datasets_synth/synth.h"
#include "imu/decode.h"
#include "imu/preintegration.h"
#include "lie/so3.h"

namespace pt::cli {
namespace {

struct DemoOptions {
  std::string out = "pupiltrack_demo";
  uint64_t seed = 6;
};

constexpr double kRadToDeg = 180.0 / M_PI;
constexpr double kTicksPerSecond = 150000.0;

Eigen::Vector3d JsonVec3(const nlohmann::json& j) {
  return Eigen::Vector3d(j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>());
}

Eigen::Vector3d MeanOver(const std::vector<ImuSample>& s, double t0, double t1, int* n) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  *n = 0;
  for (const auto& x : s) {
    const double t = NsToSeconds(x.t_ns);
    if (t >= t0 && t <= t1) {
      sum += x.value;
      ++*n;
    }
  }
  return *n ? Eigen::Vector3d(sum / *n) : sum;
}

// Decoded vs true sample times of one sensor (rows of truth/imu_truth.csv with
// poll >= 0, in order). Returns false if the counts differ.
bool TimingErrors(const CsvTable& truth, const std::string& sensor,
                  const std::vector<ImuSample>& decoded, double* median_ticks, double* max_ticks) {
  std::vector<double> t_true;
  for (size_t i = 0; i < truth.rows(); ++i) {
    if (truth.field(i, "sensor") != sensor) continue;
    if (truth.GetInt(i, "poll").value() < 0) continue;
    t_true.push_back(truth.GetDouble(i, "t_s").value());
  }
  if (t_true.size() != decoded.size()) return false;
  std::vector<double> err(t_true.size());
  for (size_t i = 0; i < t_true.size(); ++i) {
    err[i] = std::abs(NsToSeconds(decoded[i].t_ns) - t_true[i]) * kTicksPerSecond;
  }
  std::sort(err.begin(), err.end());
  *median_ticks = err.empty() ? 0 : err[err.size() / 2];
  *max_ticks = err.empty() ? 0 : err.back();
  return true;
}

void RunDemo(const DemoOptions& o) {
  namespace fs = std::filesystem;
  const std::string shot_dir = (fs::path(o.out) / "shot").string();
  std::cout << "pupiltrack demo: seed section 6 test sequence (scenario cooke_example, seed "
            << o.seed << ")\n\n[1/3] generating " << shot_dir << "\n";
  synth::SynthOptions so;
  so.scenario = "cooke_example";
  so.seed = o.seed;
  std::error_code ec;
  fs::remove_all(shot_dir, ec);
  const Status gen = synth::GenerateSynthShot(so, shot_dir);
  if (!gen.ok()) Fail("demo", gen.error());

  std::cout << "[2/3] decoding kdi.bin with lens_k61.bin\n";
  auto imu = DecodeShotImu(shot_dir);
  if (!imu.ok()) Fail("demo", imu.error());
  std::cout << FormatDecodeReport(*imu) << "\n";

  std::cout << "[3/3] scoring against the generator's truth (truth/)\n";
  std::ifstream pj(shot_dir + "/truth/params.json");
  nlohmann::json params;
  try {
    params = nlohmann::json::parse(pj);
  } catch (const std::exception& e) {
    Fail("demo", shot_dir + "/truth/params.json: " + e.what());
  }
  const auto& details = params.at("scenario_details");
  const Eigen::Matrix3d R_FP_B_ = R_FP_B();

  std::printf("\n  %-40s %14s %14s\n", "rest (FP axis up)", "tilt err (deg)", "|a| - g (m/s2)");
  std::vector<Eigen::Vector3d> rest_gyro;
  for (const auto& rest : details.at("rests")) {
    const double t0 = rest.at("t0").get<double>() + 0.25, t1 = rest.at("t1").get<double>() - 0.25;
    const Eigen::Vector3d up_B = R_FP_B_.transpose() * JsonVec3(rest.at("fp_up"));
    int n = 0, m = 0;
    const Eigen::Vector3d a = MeanOver(imu->accel, t0, t1, &n);
    rest_gyro.push_back(MeanOver(imu->gyro, t0, t1, &m));
    const double tilt = std::acos(std::clamp(a.normalized().dot(up_B), -1.0, 1.0)) * kRadToDeg;
    char label[96];
    std::snprintf(label, sizeof label, "%.1f-%.1f s, FP (%g,%g,%g) up, %d samples", t0, t1,
                  rest.at("fp_up")[0].get<double>(), rest.at("fp_up")[1].get<double>(),
                  rest.at("fp_up")[2].get<double>(), n);
    std::printf("  %-40s %14.4f %14.4f\n", label, tilt, a.norm() - kGravity);
  }

  std::printf("\n  %-40s %14s %14s\n", "rotation", "angle (deg)", "axis err (deg)");
  size_t k = 0;
  for (const auto& rot : details.at("rotations")) {
    const double t0 = rot.at("t0").get<double>() - 0.1, t1 = rot.at("t1").get<double>() + 0.1;
    ImuBias bias;
    bias.gyro = rest_gyro.at(std::min(k, rest_gyro.size() - 1));  // from the preceding rest
    ++k;
    const auto pim = PreintegrateTwoClock(imu->accel, imu->gyro, int64_t(t0 * 1e9),
                                          int64_t(t1 * 1e9), bias, ImuNoiseParams(), false);
    // Body-fixed rotation: R_FP_B dR R_FP_B^T is the same rotation about FP axes.
    const Eigen::Vector3d w_FP = R_FP_B_ * pim.dR.log();
    const std::string axis = rot.at("axis").get<std::string>();
    Eigen::Vector3d axis_FP = Eigen::Vector3d::UnitX();
    if (axis == "FP y") axis_FP = Eigen::Vector3d::UnitY();
    if (axis == "FP z") axis_FP = Eigen::Vector3d::UnitZ();
    const double angle = w_FP.norm() * kRadToDeg * (w_FP.dot(axis_FP) < 0 ? -1.0 : 1.0);
    const double axis_err =
        std::acos(std::clamp(std::abs(w_FP.normalized().dot(axis_FP)), 0.0, 1.0)) * kRadToDeg;
    char label[96];
    std::snprintf(label, sizeof label, "%.1f-%.1f s about %s (truth %.0f)", t0, t1, axis.c_str(),
                  rot.at("angle_deg").get<double>());
    std::printf("  %-40s %14.4f %14.4f\n", label, angle, axis_err);
  }

  auto truth = CsvTable::Read(shot_dir + "/truth/imu_truth.csv", {"sensor", "t_s", "poll"});
  if (!truth.ok()) Fail("demo", truth.error());
  std::printf("\n  %-40s %14s %14s\n", "sample times vs truth", "median (ticks)", "max (ticks)");
  for (const auto& [name, samples] :
       {std::pair<std::string, const std::vector<ImuSample>*>{"accel", &imu->accel},
        {"gyro", &imu->gyro}}) {
    double med = 0, mx = 0;
    if (!TimingErrors(*truth, name, *samples, &med, &mx)) {
      Fail("demo", "decoded " + name + " sample count differs from truth/imu_truth.csv");
    }
    std::printf("  %-40s %14.3f %14.3f\n", name.c_str(), med, mx);
  }
  std::cout << "\nShot folder: " << shot_dir << " (try: pupiltrack imu " << shot_dir
            << ", pupiltrack lens " << shot_dir << ")\n";
}

void SetupDemo(CLI::App& app) {
  auto opts = std::make_shared<DemoOptions>();
  auto* sub = app.add_subcommand(
      "demo",
      "Run the main job on a built-in default: generate a synthetic shot (the lens maker's\n"
      "section 6 test sequence), decode its inertial stream and score it against truth.");
  sub->add_option("-o,--out", opts->out, "Folder for the generated shot (replaced)")
      ->capture_default_str();
  sub->add_option("--seed", opts->seed, "Random seed of the generator")->capture_default_str();
  sub->callback([opts] { RunDemo(*opts); });
}

}  // namespace

PT_REGISTER_COMMAND(5, SetupDemo);

}  // namespace pt::cli
