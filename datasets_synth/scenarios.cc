#include "datasets_synth/scenarios.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/frames.h"

namespace pt::synth {

CookeExampleTimeline MakeCookeExampleTimeline(double duration_s) {
  const double rest = 2.0, rot = 1.5;
  const double s = duration_s / (4 * rest + 3 * rot);
  CookeExampleTimeline tl;
  double t = 0;
  for (int i = 0; i < 4; ++i) {
    tl.rests.push_back({t * s, (t + rest) * s});
    t += rest;
    if (i < 3) {
      tl.rotations.push_back({t * s, (t + rot) * s});
      t += rot;
    }
  }
  return tl;
}

namespace {

ScenarioSetup BuildCookeExample(const ScenarioContext& c, Rng& /*rng*/) {
  const CookeExampleTimeline tl = MakeCookeExampleTimeline(c.n_frames / c.fps);
  // Start: FP x = W z (up), FP y = W -x, FP z = W -y (the lens looks along +y).
  Eigen::Matrix3d R_W_FP0;
  R_W_FP0 << 0, -1, 0,  //
      0, 0, -1,         //
      1, 0, 0;
  // Body-fixed FP axes of the three rotations (seed 6), each -90 deg.
  const Eigen::Vector3d axes_FP[3] = {Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(),
                                      Eigen::Vector3d::UnitY()};
  // R_W_B = R_W_FP R_FP_B and R_W_FP = R_W_FP0 prod Exp(u_FP th): conjugating,
  // R_W_B = (R_W_FP0 R_FP_B) prod Exp((R_FP_B^T u_FP) th).
  const Eigen::Matrix3d R_FP_B_m = R_FP_B();
  std::vector<AxisRotation> chain;
  for (int i = 0; i < 3; ++i) {
    AxisRotation link;
    link.axis_B = R_FP_B_m.transpose() * axes_FP[i];
    link.angle.AddStep(tl.rotations[size_t(i)][0], tl.rotations[size_t(i)][1], -M_PI / 2);
    chain.push_back(link);
  }
  const Eigen::Vector3d p_W_B(0.0, 0.0, 1.2);
  ScenarioSetup out;
  out.trajectory = std::make_unique<ParametricTrajectory>(
      SO3d(Eigen::Matrix3d(R_W_FP0 * R_FP_B_m)), std::move(chain),
      std::array<ScalarProfile, 3>{ScalarProfile(p_W_B.x()), ScalarProfile(p_W_B.y()),
                                   ScalarProfile(p_W_B.z())});
  out.focus_mm.assign(size_t(c.n_frames), 3000.0);
  out.tstop.assign(size_t(c.n_frames), 2.8);
  out.description =
      "seed section 6: FP x up; -90 deg about FP z; -90 about FP x; -90 about FP y; rests";
  nlohmann::json j;
  const int fp_up[4][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 0}};
  for (size_t i = 0; i < tl.rests.size(); ++i) {
    j["rests"].push_back({{"t0", tl.rests[i][0]},
                          {"t1", tl.rests[i][1]},
                          {"fp_up", {fp_up[i][0], fp_up[i][1], fp_up[i][2]}}});
  }
  const char* axis_names[3] = {"FP z", "FP x", "FP y"};
  for (size_t i = 0; i < tl.rotations.size(); ++i) {
    j["rotations"].push_back({{"t0", tl.rotations[i][0]},
                              {"t1", tl.rotations[i][1]},
                              {"axis", axis_names[i]},
                              {"angle_deg", -90.0},
                              {"profile", "minimum-jerk quintic"}});
  }
  j["R_W_FP_start"] = {{0, -1, 0}, {0, 0, -1}, {1, 0, 0}};
  j["p_W_B_m"] = {p_W_B.x(), p_W_B.y(), p_W_B.z()};
  j["focus_mm"] = 3000.0;
  j["tstop"] = 2.8;
  out.details_json = j.dump();
  return out;
}

}  // namespace

const std::vector<ScenarioInfo>& Scenarios() {
  static const std::vector<ScenarioInfo> kScenarios = {
      {"cooke_example",
       "seed section 6: FP x up, then -90 deg about FP z, x, y with 2 s rests; static "
       "position; 12.5 s (300 frames at 24 fps)",
       12.5, &BuildCookeExample},
  };
  return kScenarios;
}

const ScenarioInfo* FindScenario(const std::string& name) {
  for (const ScenarioInfo& s : Scenarios())
    if (s.name == name) return &s;
  return nullptr;
}

}  // namespace pt::synth
