// pupiltrack synth --scenario NAME -o DIR: write a synthetic shot with known truth.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli/command.h"
#include "cli/progress.h"
#include "core/csv.h"
#include "datasets_synth/render.h"
#include "datasets_synth/synth.h"

namespace {

struct SynthArgs {
  std::string scenario;
  std::string output;
  uint64_t seed = 1;
  int frames = 0;
  double fps = 24.0;
  double drift_ppm = -11.0;
  double td_ms = 2.8;
  std::vector<int> drop_polls;
  bool carry_over = false;
  bool quiet = false;
  bool images = false;
  int threads = pt::cli::kDefaultThreads;
  int motion_blur = 1;
  double shutter_deg = 180.0;
  double exposure_tstop = 0.0;
  double noise_px = 0.3;
  double outliers = 0.02;
  // Real-take preset (SynthOptions::UseRealTake) unless ideal_take; the
  // flags below override it one by one (-1 / false: the preset's value).
  bool ideal_take = false;
  double imu_noise_scale = -1;
  bool consumer_bias = false, datasheet_bias = false;
  double rest_s = -1;
  bool bump = false, no_bump = false;
  bool track_vibration = false, no_track_vibration = false;
  bool bias_wander = false, no_bias_wander = false;
  double gyro_range = 0;
  // Replay scenarios.
  std::string replay_dir, imu_replay, trajectory_replay, replay_cut;
  double replay_start = -1, replay_duration = -1;
};

// Simulated scenarios under "Scenarios:" (scripts/scenario_table.py reads
// that list), replays of real recordings under a heading of their own.
std::string ScenarioList() {
  std::string s = "Scenarios:\n", r;
  for (const auto& sc : pt::synth::Scenarios()) {
    (sc.replay ? r : s) += "  " + sc.name + ": " + sc.summary + "\n";
  }
  if (!r.empty()) {
    s += "Replays of real recordings (--replay-*):\n" + r + "Replay cuts:\n";
    for (const auto& c : pt::synth::ReplayCuts()) {
      s += "  " + c.name + ": start " + pt::FormatDouble(c.start_s) + " s, " +
           (c.duration_s > 0 ? pt::FormatDouble(c.duration_s) + " s" : std::string("all")) +
           ": " + c.summary + "\n";
    }
  }
  return s;
}

// ~290 lines on purpose: the command's help text and one add_option /
// add_flag per option, each with its text and check, then the callback
// that maps them onto the library's options; split up, the option list
// would only be scattered over functions that each run once.
void Setup(CLI::App& app) {
  auto args = std::make_shared<SynthArgs>();
  CLI::App* cmd = pt::cli::AddCommand(
      app, "synth", "Write a synthetic shot folder with known truth",
      "Write a synthetic shot folder (FORMATS.md) from a known body motion: kdi.bin (raw\n"
      "accelerometer/gyro bursts on two drifting ~238 Hz clocks, with white noise, bias\n"
      "random walk and turn-on biases, one Kdi poll per frame, 150 kHz ticks),\n"
      "lens_k61.bin (a synthetic K61 calibration the raw values invert), lens_distortion.bin,\n"
      "lens_shading.bin, frames.csv, shot.json, and truth/ (body.csv, camera.csv,\n"
      "points.csv, imu_truth.csv, params.json with every value chosen). The same seed gives\n"
      "the same bytes. Models and defaults: docs/datasets_synth.md.\n"
      "By default a shot is a real take (issue 13; --ideal-take drops all of it): handheld,\n"
      "dolly, crane_long and crane_repeat rest 2 s before \"action\" and after \"cut\" with a\n"
      "bump in the first rest (the dolly's rails vibrate), and every simulated scenario but\n"
      "cooke_example has a real IMU's errors: 5x the datasheet noise, consumer-MEMS\n"
      "turn-on biases, wandering biases. Each flag below overrides its part.\n" +
          ScenarioList());
  std::vector<std::string> names;
  for (const auto& sc : pt::synth::Scenarios()) names.push_back(sc.name);
  cmd->add_option("--scenario", args->scenario, "scenario to generate (see the list above)")
      ->required()
      ->check(CLI::IsMember(names));
  cmd->add_option("-o,--output", args->output,
                  "output shot folder (created; existing files in it are overwritten)")
      ->required();
  cmd->add_option("--seed", args->seed, "random seed (default 1)");
  cmd->add_option("--frames", args->frames,
                  "number of video frames (default: the scenario's; cooke_example scales its "
                  "timeline to frames / fps)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--fps", args->fps, "video frame rate (default 24)")
      ->check(CLI::Range(1.0, 1000.0));
  cmd->add_option("--drift-ppm", args->drift_ppm,
                  "lens clock against the frame clock, ppm (default -11)");
  cmd->add_option("--td-ms", args->td_ms,
                  "camera-to-lens-clock offset: exposure = poll + td, ms (default 2.8)");
  cmd->add_option("--drop-polls", args->drop_polls,
                  "0-based poll indices whose kdi.bin record is left out (dropped polls, for "
                  "decoder tests; poll 0 cannot be dropped)")
      ->delimiter(',');
  cmd->add_flag("--drop-keeps-bursts", args->carry_over,
                "a dropped poll's bursts are delivered by the next poll (default: lost with it)");
  cmd->add_option("--noise-px", args->noise_px,
                  "Gaussian noise of tracks.csv per axis, pixels (default 0.3)")
      ->check(CLI::Range(0.0, 99.0));
  cmd->add_option("--outliers", args->outliers,
                  "share of gross outliers in tracks.csv (5-50 px offsets; default 0.02)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_flag("--ideal-take", args->ideal_take,
                "the ideal take of the earlier generator: no rests, no bump, no rail vibration, "
                "the IMU at its datasheet white noise with small turn-on biases (0.02 m/s^2, "
                "0.002 rad/s) and no wander; the flags below still apply on top");
  cmd->add_option("--imu-noise-scale", args->imu_noise_scale,
                  "multiplies the accelerometer and gyro white-noise densities and bias random "
                  "walks of the datasheet MEMS class (docs/datasets_synth.md); default 5 (a real "
                  "MEMS part's error, issue 13), 1 with --ideal-take and for cooke_example")
      ->check(CLI::Range(0.01, 100.0));
  auto* consumer = cmd->add_flag(
      "--consumer-turn-on-bias", args->consumer_bias,
      "draw the accelerometer and gyro turn-on biases at consumer-MEMS level, N(0, 0.1^2) m/s^2 "
      "and N(0, 0.05^2) rad/s per axis (up to ~0.2 m/s^2 and ~0.1 rad/s; the real EuRoC "
      "recording has 0.10 m/s^2 and 0.076 rad/s); the default except with --ideal-take and for "
      "cooke_example (docs/datasets_synth.md)");
  cmd->add_flag("--datasheet-turn-on-bias", args->datasheet_bias,
                "the small turn-on biases of the earlier generator, N(0, 0.02^2) m/s^2 and "
                "N(0, 0.002^2) rad/s per axis")
      ->excludes(consumer);
  cmd->add_option("--rest", args->rest_s,
                  "camera-motion scenarios: the camera rests S seconds before and after the "
                  "motion (a take before \"action\" and after \"cut\"), which starts and stops "
                  "over 0.5 s with minimum-jerk ramps of its rate; adds 2 S + 0.5 s of frames "
                  "(with --frames: the whole shot); default 2 for handheld, dolly, "
                  "crane_long and crane_repeat, 0 (no rest) with --ideal-take and for the others")
      ->check(CLI::Range(0.0, 600.0));
  auto* bump = cmd->add_flag(
      "--bump", args->bump,
      "camera-motion scenarios: a knock on the rig (2 mm, 0.3 deg of pitch, 6 Hz in a 0.08 s "
      "Gaussian window) in the first rest, or at 0.3 s without a rest; the default for "
      "handheld, dolly, crane_long and crane_repeat");
  cmd->add_flag("--no-bump", args->no_bump, "no knock on the rig")->excludes(bump);
  auto* vib = cmd->add_flag(
      "--track-vibration", args->track_vibration,
      "dolly: rail vibration while the dolly moves (height 0.15 + 0.08 mm at 11-29 Hz, pitch "
      "0.015 + 0.010 deg at 12-24 Hz); the dolly's default");
  cmd->add_flag("--no-track-vibration", args->no_track_vibration, "dolly: smooth rails")
      ->excludes(vib);
  auto* wander = cmd->add_flag(
      "--imu-bias-wander", args->bias_wander,
      "slowly wandering, temperature-like biases on top of the random walk: per axis 0.02 "
      "m/s^2 / 0.002 rad/s sinusoids of 60-240 s period (docs/datasets_synth.md); the default "
      "except with --ideal-take and for cooke_example");
  cmd->add_flag("--no-imu-bias-wander", args->no_bias_wander, "biases without the wander")
      ->excludes(wander);
  cmd->add_option("--gyro-range", args->gyro_range,
                  "gyro full scale, rad/s: the synthetic K61's gyro LSB = RANGE / 32767, so "
                  "faster rates saturate in int16 (counted in params.json n_clipped); default "
                  "10.2 (3.1e-4 rad/s per LSB)")
      ->check(CLI::Range(0.1, 100.0));
  cmd->add_flag("--images", args->images,
                "also render the plate to images/frame_%06d.png through the exact lens");
  cmd->add_option("--motion-blur", args->motion_blur,
                  "with --images: motion blur over the shutter interval, N = 1..64 nodes per "
                  "frame, each a render at the exact trajectory pose of its instant (the frame "
                  "is their mean; 1: no blur, the default; 8-16 give a smooth smear for fast "
                  "pans, each node costs one sharp render)")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--shutter", args->shutter_deg,
                  "with --images: shutter angle, degrees: a global shutter open for angle / 360 "
                  "/ fps s centred on the frame's time_s (default 180: 1/48 s at 24 fps)")
      ->check(CLI::Range(0.0, 360.0));
  cmd->add_option("--exposure-tstop", args->exposure_tstop,
                  "with --images: brightness follows the iris physically, signal x (T / tstop)^2 "
                  "with the frame's tstop (frames.csv), so T is the T-stop at which reflectance "
                  "1 on axis reads 80% of full scale (brighter stops clip); 0 (default): "
                  "exposure compensated for the iris, only vignetting follows the T-stop")
      ->check(CLI::Range(0.0, 1000.0));
  pt::cli::AddThreadsOption(cmd, &args->threads, "with --images: for the render");
  cmd->add_option("--replay-dir", args->replay_dir,
                  "replay scenarios: an EuRoC-format folder (mav0/) holding imu0/data.csv and "
                  "gt0/data.csv (or state_groundtruth_estimate0/data.csv); default: "
                  "the shared EuRoC V1_02 recording (" + pt::synth::DefaultReplayDir() + ")");
  cmd->add_option("--imu-replay", args->imu_replay,
                  "replay scenarios: the recorded IMU, EuRoC imu0/data.csv format (t [ns], gyro "
                  "xyz rad/s, accel xyz m/s^2, 200 Hz in EuRoC); overrides --replay-dir's");
  cmd->add_option("--trajectory-replay", args->trajectory_replay,
                  "replay scenarios: the ground truth, EuRoC state_groundtruth_estimate0 format "
                  "(t [ns], p xyz, q wxyz world<-IMU, v xyz, b_w xyz, b_a xyz); the body frame "
                  "B is the recording's IMU frame; overrides --replay-dir's");
  cmd->add_option("--replay-cut", args->replay_cut,
                  "replay scenarios: which part of the recording (list above; default full)");
  cmd->add_option("--replay-start", args->replay_start,
                  "replay scenarios: start of the shot, seconds after the first instant where "
                  "IMU and ground truth both exist plus a 0.15 s lead-in (default: the cut's)")
      ->check(CLI::Range(0.0, 1e6));
  cmd->add_option("--replay-duration", args->replay_duration,
                  "replay scenarios: length of the shot, seconds (default: the cut's; --frames "
                  "overrides it)")
      ->check(CLI::Range(1e-3, 1e6));
  cmd->add_flag("-q,--quiet", args->quiet, "no progress or summary output");
  cmd->callback([args]() {
    pt::synth::SynthOptions options;
    options.scenario = args->scenario;
    options.seed = args->seed;
    options.frames = args->frames;
    options.fps = args->fps;
    options.clock_drift_ppm = args->drift_ppm;
    options.td_s = args->td_ms * 1e-3;
    options.drop_polls = args->drop_polls;
    options.dropped_bursts_carry_over = args->carry_over;
    options.tracks.noise_px = args->noise_px;
    options.tracks.outlier_fraction = args->outliers;
    if (!args->ideal_take) options.UseRealTake();
    // Explicit flags override the preset, part by part.
    const pt::synth::ImuSimOptions datasheet;
    if (args->imu_noise_scale > 0) {
      options.imu.accel_noise_density = datasheet.accel_noise_density;
      options.imu.gyro_noise_density = datasheet.gyro_noise_density;
      options.imu.accel_bias_rw = datasheet.accel_bias_rw;
      options.imu.gyro_bias_rw = datasheet.gyro_bias_rw;
      options.imu.ScaleNoise(args->imu_noise_scale);
    }
    if (args->consumer_bias) options.imu.UseConsumerTurnOnBiases();
    if (args->datasheet_bias) {
      options.imu.accel_bias0_sigma = datasheet.accel_bias0_sigma;
      options.imu.gyro_bias0_sigma = datasheet.gyro_bias0_sigma;
    }
    if (args->bias_wander) options.imu.UseBiasWander();
    if (args->no_bias_wander) {
      options.imu.accel_bias_wander = 0;
      options.imu.gyro_bias_wander = 0;
    }
    if (args->rest_s >= 0) options.rest_s = args->rest_s;
    if (args->bump) options.bump = true;
    if (args->no_bump) options.bump = false;
    if (args->track_vibration) options.track_vibration = true;
    if (args->no_track_vibration) options.track_vibration = false;
    if (args->gyro_range > 0) options.k61.gyro_scale = args->gyro_range / 32767.0;
    const bool replay = pt::synth::FindScenario(args->scenario)->replay;
    const bool replay_flags = !args->replay_dir.empty() || !args->imu_replay.empty() ||
                              !args->trajectory_replay.empty() || !args->replay_cut.empty() ||
                              args->replay_start >= 0 || args->replay_duration > 0;
    if (replay_flags && !replay) {
      pt::cli::Fail("synth", "--replay-* / --imu-replay / --trajectory-replay need a replay "
                    "scenario (euroc_replay), not '" + args->scenario + "'", 1);
    }
    if (replay && (args->imu_noise_scale > 0 || args->consumer_bias || args->bias_wander)) {
      pt::cli::Fail("synth", "--imu-noise-scale, --consumer-turn-on-bias and --imu-bias-wander "
                    "do not apply to a replay: its IMU is the recording's", 1);
    }
    if (replay) {
      pt::synth::ReplayOptions& r = options.replay;
      if (!args->replay_dir.empty()) {
        const std::string gt = args->replay_dir + "/gt0/data.csv";
        const std::string est = args->replay_dir + "/state_groundtruth_estimate0/data.csv";
        r.imu_csv = args->replay_dir + "/imu0/data.csv";
        r.gt_csv = std::filesystem::exists(gt) || !std::filesystem::exists(est) ? gt : est;
      }
      if (!args->imu_replay.empty()) r.imu_csv = args->imu_replay;
      if (!args->trajectory_replay.empty()) r.gt_csv = args->trajectory_replay;
      if (!args->replay_cut.empty()) r.cut = args->replay_cut;
      r.start_s = args->replay_start;
      r.duration_s = args->replay_duration;
    }
    std::string why;
    if (!options.Check(&why)) pt::cli::Fail("synth", why, 1);

    const auto start = std::chrono::steady_clock::now();
    // Progress on stderr, one line per stage (cli/progress.h: in place on a
    // terminal, the stage's end in a log); the render counts its frames
    // ("synth: images: k/N frames", k rendered, N/N once every image is written).
    std::string last_stage;
    std::unique_ptr<pt::cli::StageProgress> stage_progress;
    int image_frames = 0;  // frames of the render, set before it starts
    const auto image_progress = pt::cli::FrameProgress("synth: images");
    pt::synth::ProgressFn progress;
    if (!args->quiet) {
      progress = [&](const std::string& stage, double fraction) {
        if (stage == "images" && image_frames > 0) {
          // RenderShotImages reports k / N before rendering frame k, 1 at the end.
          const int done = int(std::llround(fraction * image_frames));
          if (done > 0) image_progress(done, image_frames);
          return;
        }
        if (stage != last_stage || !stage_progress) {
          stage_progress = std::make_unique<pt::cli::StageProgress>(
              "synth: " + stage, "", pt::cli::StderrIsTty());
          last_stage = stage;
        }
        constexpr int kSteps = 1000;
        stage_progress->Update(int(std::clamp(fraction, 0.0, 1.0) * kSteps), kSteps);
      };
    }
    auto shot = pt::synth::BuildSynthShot(options, progress);
    if (!shot.ok()) pt::cli::Fail("synth", shot.error(), 1);
    auto st = pt::synth::WriteSynthShot(args->output, shot.value(), progress);
    if (!st.ok()) pt::cli::Fail("synth", st.error(), 1);
    if (args->images) {
      if (shot->scene.surfaces().empty()) {
        pt::cli::Fail("synth",
                      "--images: scenario '" + options.scenario + "' has no scene to render", 1);
      }
      pt::synth::RenderOptions render;
      render.seed = options.seed;
      render.threads = args->threads;
      render.motion_blur_samples = args->motion_blur;
      render.shutter_angle_deg = args->shutter_deg;
      render.exposure_reference_tstop = args->exposure_tstop;
      pt::synth::TextureSpec plain;  // texture 0: a plain surface (scene.h)
      plain.kind = pt::synth::TextureKind::kFlat;
      render.textures[pt::synth::kPlainTexture] = plain;
      std::string why;
      if (!render.Check(&why)) pt::cli::Fail("synth", "--images: " + why, 1);
      image_frames = int(shot->frames.size());
      auto rs =
          pt::synth::RenderShotImages(shot.value(), shot->scene, render, args->output, progress);
      if (!rs.ok()) pt::cli::Fail("synth", rs.error(), 1);
    }
    if (!args->quiet) {
      const auto& s = shot.value();
      size_t polls = 0;
      for (const auto& p : s.imu.polls) polls += p.dropped ? 0 : 1;
      const double secs =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::cout << "wrote " << args->output << ": scenario " << s.options.scenario << ", seed "
                << s.options.seed << ", " << s.frames.size() << " frames, " << polls << " polls, "
                << s.imu.stats[0].n_delivered << " accel / " << s.imu.stats[1].n_delivered
                << " gyro samples delivered (" << secs << " s)\n";
      const auto& o = s.options;
      const pt::synth::ImuSimOptions datasheet;
      std::ostringstream take;
      if (o.rest_s > 0) take << "rests of " << o.rest_s << " s, ";
      if (o.bump) take << "a bump, ";
      if (o.track_vibration) take << "rail vibration, ";
      if (!replay) {
        take << "IMU noise " << o.imu.accel_noise_density / datasheet.accel_noise_density
             << "x the datasheet, turn-on bias sigmas " << o.imu.accel_bias0_sigma << " m/s^2 / "
             << o.imu.gyro_bias0_sigma << " rad/s"
             << (o.imu.accel_bias_wander > 0 || o.imu.gyro_bias_wander > 0 ? ", wandering biases"
                                                                           : "");
      } else {
        take << "the recording's IMU";
      }
      std::cout << "take: " << take.str()
                << (args->ideal_take ? " (--ideal-take)"
                    : pt::synth::SynthOptions::RealTakeSensor(o.scenario)
                        ? " (a real take; --ideal-take drops its parts)"
                        : "")
                << "\n";
    }
  });
}

}  // namespace

PT_REGISTER_COMMAND(90, Setup);
