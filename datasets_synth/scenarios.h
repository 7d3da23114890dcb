// Scenarios of the synthetic-shot generator: each one defines a body motion
// and the per-frame lens settings; the rest of a shot (IMU, lens files,
// truth) is common (synth.h). A scenario registers itself in Scenarios().
//
// cooke_example (seed section 6): start with the FP x axis up; rotate -90
// deg about the lens's own FP z axis (then FP y is up), -90 deg about FP x
// (FP z up), -90 deg about FP y (FP x up). Rests of 2 s before, between and
// after, rotations of 1.5 s with a minimum-jerk profile (continuous rate and
// angular acceleration), B origin fixed at (0, 0, 1.2) m. At the start the
// lens looks along W +y with FP y along W -x (the orientation the
// independent sample shot uses). Default 12.5 s (300 frames at 24 fps); for
// another frame count the whole timeline is scaled to (frames / fps) s.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "datasets_synth/lens_synth.h"
#include "datasets_synth/random.h"
#include "datasets_synth/scene.h"
#include "datasets_synth/trajectory.h"

namespace pt::synth {

struct ReplayWindow;          // replay.h
class ImuMeasurementSource;  // imu_sim.h

// What a scenario needs to know about the shot.
struct ScenarioContext {
  int n_frames = 0;
  double fps = 24.0;
  double poll_interval_s = 1.0 / 24.0;  // lens clock
  double td_s = 0.0;                    // exposure = poll + td
  SynthLens lens;
  // Replay scenarios (ScenarioInfo::replay): the recording and its cut.
  const ReplayWindow* replay = nullptr;
};

struct ScenarioSetup {
  std::unique_ptr<BodyTrajectory> trajectory;
  std::vector<double> focus_mm;  // per frame (n_frames values; +inf allowed)
  std::vector<double> tstop;     // per frame
  Scene scene;                   // surfaces and feature points (empty: no tracks)
  // A lens of the scenario's own (focus_pull: a wide lens); default: the
  // shot's (SynthOptions::lens).
  std::optional<SynthLens> lens;
  std::string description;   // one line, for params.json
  std::string details_json;  // a JSON object: the scenario's own choices
  // Replay: the recorded IMU to write instead of a simulated one (imu_sim.h).
  std::shared_ptr<const ImuMeasurementSource> measured_imu;
};

struct ScenarioInfo {
  std::string name;
  std::string summary;            // one line for --help
  double default_duration_s = 0;  // default frames = round(duration fps)
  ScenarioSetup (*build)(const ScenarioContext& context, Rng& rng) = nullptr;
  // A replay of a real recording (replay.h): the frame count comes from the
  // cut, the context carries the recording, the IMU is the recording's.
  bool replay = false;
};

// Every scenario, in --help order (replay scenarios last).
const std::vector<ScenarioInfo>& Scenarios();
// nullptr if unknown.
const ScenarioInfo* FindScenario(const std::string& name);

// cooke_example's timeline, seconds: rests [t0, t1] and rotations, scaled to
// a shot of `duration_s` (12.5 s unscaled).
struct CookeExampleTimeline {
  std::vector<std::array<double, 2>> rests;      // 4 rests
  std::vector<std::array<double, 2>> rotations;  // 3 rotations
};
CookeExampleTimeline MakeCookeExampleTimeline(double duration_s);

}  // namespace pt::synth
