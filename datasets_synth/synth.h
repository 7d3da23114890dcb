// The synthetic-shot generator: builds a shot with known truth from a
// scenario (scenarios.h) and writes it as a shot folder (FORMATS.md).
//
//   SynthOptions --BuildSynthShot--> SynthShot (physics: trajectory, IMU,
//   lens, per-frame truth) --WriteSynthShot--> shot folder (files only)
//
// Files written (docs/datasets_synth.md describes each): shot.json,
// lens_k61.bin, lens_distortion.bin, lens_shading.bin, kdi.bin, frames.csv,
// truth/{body,camera,points,imu_truth}.csv, truth/params.json, and when the
// scenario has a scene: tracks.csv, truth/tracks_clean.csv.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/result.h"
#include "core/shot.h"
#include "datasets_synth/camera_synth.h"
#include "datasets_synth/imu_sim.h"
#include "datasets_synth/k61_synth.h"
#include "datasets_synth/lens_synth.h"
#include "datasets_synth/replay.h"
#include "datasets_synth/scenarios.h"
#include "datasets_synth/tracks.h"

namespace pt::synth {

struct SynthOptions {
  std::string scenario = "cooke_example";
  uint64_t seed = 1;
  int frames = 0;  // 0: the scenario's default
  double fps = 24.0;
  uint32_t first_frame = 1001;
  int width = 1920, height = 1080;
  double pixel_pitch_mm = 0.0165;
  std::string lens_serial = "SYN-0001";
  SynthLens lens = DefaultSynthLens32mm();
  // Lens clock against the camera's frame clock: poll interval on the lens
  // clock = (1 / fps) (1 + clock_drift_ppm 1e-6).
  double clock_drift_ppm = -11.0;
  // Camera-to-lens-clock offset: exposure of frame k = poll k + td_s.
  double td_s = 0.0028;
  ImuSimOptions imu;
  K61SynthOptions k61;
  TrackOptions tracks;  // used when the scenario has scene points
  // 0-based poll indices whose kdi.bin record is not written (a dropped
  // poll: the sequence number still advances; its bursts are lost unless
  // dropped_bursts_carry_over).
  std::vector<int> drop_polls;
  // true: the lens keeps a dropped poll's bursts for the next poll.
  bool dropped_bursts_carry_over = false;
  // Replay scenarios (euroc_replay): the recording and the cut (replay.h).
  // `frames` (if > 0) overrides the cut's duration.
  ReplayOptions replay;
  // Real-take additions (issue 13), off in the member defaults (UseRealTake
  // below turns them on), for the camera-motion scenarios (not cooke_example,
  // not replays); docs/datasets_synth.md "Takes".
  // rest_s > 0: the camera rests rest_s before and after the motion, which
  // starts and stops over rest_ramp_s (RestWarpTrajectory); `frames` (if > 0)
  // is then the whole shot, rests included.
  double rest_s = 0.0;
  double rest_ramp_s = 0.5;
  // A knock on the rig (GaussianBurst on position and rotation) in the first
  // rest (at rest_s / 2), or at 0.3 s without a rest.
  bool bump = false;
  // Dolly track vibration (dolly only): small 11-29 Hz oscillations in height
  // and pitch while the dolly moves.
  bool track_vibration = false;

  // The real-take preset (issue 13), what `pupiltrack synth` applies unless
  // --ideal-take; the member defaults above are the ideal take (the building
  // blocks, which the library's own tests choose explicitly). For the
  // scenario already set in `scenario`:
  //  - handheld, dolly, crane_long, crane_repeat (RealTakeMotion): a rest of kRealTakeRestS
  //    before "action" and after "cut", a bump in the first rest, and on the
  //    dolly rail vibration;
  //  - every simulated camera-motion scenario (not cooke_example, which
  //    follows the specification's example, nor replays, whose IMU is
  //    recorded): the IMU at kRealTakeImuNoiseScale x its datasheet white
  //    noise and random walks, consumer-MEMS turn-on biases, wandering biases.
  // Levels and sources: docs/datasets_synth.md "Takes".
  static constexpr double kRealTakeRestS = 2.0;          // issue 13: 2-5 s
  static constexpr double kRealTakeImuNoiseScale = 5.0;  // issue 13: 5-10x
  static bool RealTakeMotion(const std::string& scenario);
  static bool RealTakeSensor(const std::string& scenario);
  void UseRealTake();

  // True if every value is usable; *why (if given) names the first problem.
  bool Check(std::string* why = nullptr) const;
};

struct FrameTruth {
  uint32_t frame = 0;
  double time_s = 0;                                      // exposure time on the lens clock
  double focus_mm = 0, tstop = 0, entrance_pupil_mm = 0;  // as in frames.csv
  double cx_mm = 0, cy_mm = 0;  // lens centre at this focus (float32 lens data)
  BodyState body;
  SE3d T_W_C;
  // The exact camera of this frame (float32 lens data at focus_mm):
  // SynthCamera(camera).PixelRay / Project, with T_W_C (camera_synth.h).
  SynthCameraParams camera;
};

struct SynthShot {
  SynthOptions options;  // with frames resolved
  std::string scenario_description, scenario_json;
  ShotManifest manifest;
  SynthK61 k61;    // as written (float32)
  SynthLens lens;  // as written (float32)
  PollSchedule schedule;
  ImuSimulation imu;
  std::vector<FrameTruth> frames;
  // The scenario's exact body trajectory T_W_B(t) (lens-clock seconds):
  // the renderer samples it within each exposure for motion blur. Shared
  // and immutable, so copies of a shot are cheap and see the same motion.
  std::shared_ptr<const BodyTrajectory> trajectory;
  Scene scene;         // the scenario's surfaces and points (scene.h)
  SynthTracks tracks;  // empty when the scene has no points
  // Replay: the recorded IMU written to kdi.bin (null: simulated). Its biases
  // at the first and last frame are imu.stats[s].bias_initial / bias_final.
  std::shared_ptr<const ImuMeasurementSource> measured_imu;
  // The real-take additions chosen (a JSON object; empty when none).
  std::string take_json;
};

// stage ("imu", "truth", "write") and fraction done in [0, 1].
using ProgressFn = std::function<void(const std::string& stage, double fraction)>;

// Builds the shot in memory. Fails on invalid options or an unknown scenario.
Result<SynthShot> BuildSynthShot(const SynthOptions& options, const ProgressFn& progress = {});

// The kdi.bin image of a simulation (FORMATS.md): magic, then one record per
// kept poll (u32 frame, u16 L, response).
std::vector<uint8_t> EncodeKdiBin(const ImuSimulation& imu);

// Writes the shot folder (creates `dir` and dir/truth). Errors name the file.
Status WriteSynthShot(const std::string& dir, const SynthShot& shot,
                      const ProgressFn& progress = {});

// BuildSynthShot + WriteSynthShot.
Status GenerateSynthShot(const SynthOptions& options, const std::string& dir,
                         const ProgressFn& progress = {});

}  // namespace pt::synth
