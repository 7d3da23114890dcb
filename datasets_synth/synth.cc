#include "datasets_synth/synth.h"

#include <algorithm>
#include <cmath>
#include <optional>

namespace pt::synth {

bool SynthOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!FindScenario(scenario)) return fail("unknown scenario '" + scenario + "'");
  if (frames < 0 || frames > 1000000) return fail("frames must be in [0, 1000000] (0: default)");
  // At least 1 fps: a Kdi response holds at most 255 bursts (u8 N).
  if (!(fps >= 1 && fps <= 1000)) return fail("fps must be in [1, 1000]");
  if (width <= 0 || height <= 0) return fail("image size must be positive");
  if (!(pixel_pitch_mm > 0 && std::isfinite(pixel_pitch_mm))) {
    return fail("pixel_pitch_mm must be positive");
  }
  if (!(std::abs(clock_drift_ppm) < 1000)) return fail("clock_drift_ppm must be within +-1000");
  if (!(std::abs(td_s) < 1.0)) return fail("td_s must be within +-1 s");
  if (!imu.Check()) return fail("IMU options out of range (ImuSimOptions::Check)");
  if (!k61.Check()) return fail("K61 options out of range (K61SynthOptions::Check)");
  if (std::string w; !tracks.Check(&w)) return fail(w);
  if (std::string w; FindScenario(scenario)->replay && !replay.Check(&w)) return fail(w);
  if (!(lens.S_min_mm > 0 && lens.a_nom_mm > 0)) return fail("lens S_min and a_nom must be > 0");
  for (int d : drop_polls) {
    if (d <= 0) return fail("drop_polls: poll 0 (time zero) cannot be dropped, nor negative ones");
  }
  return true;
}

namespace {

double RoundTo(double x, int decimals) {
  if (!std::isfinite(x)) return x;
  const double s = std::pow(10.0, decimals);
  return std::nearbyint(x * s) / s;
}

void Report(const ProgressFn& p, const std::string& stage, double f) {
  if (p) p(stage, f);
}

}  // namespace

Result<SynthShot> BuildSynthShot(const SynthOptions& options, const ProgressFn& progress) {
  using R = Result<SynthShot>;
  std::string why;
  if (!options.Check(&why)) return R::Fail("synth: invalid options: " + why);
  const ScenarioInfo& scenario = *FindScenario(options.scenario);

  SynthShot shot;
  shot.options = options;
  const double poll_interval_s = (1.0 / options.fps) * (1.0 + options.clock_drift_ppm * 1e-6);
  std::optional<ReplayWindow> replay;
  if (scenario.replay) {
    // The recording decides the frame count (its cut), unless --frames.
    Result<ReplayWindow> w =
        LoadReplayWindow(options.replay, options.fps, poll_interval_s, options.td_s, options.frames);
    if (!w) return R::Fail("synth: " + w.error());
    replay = std::move(w).value();
    shot.options.frames = replay->n_frames;
  } else if (shot.options.frames == 0) {
    shot.options.frames = std::max(1, int(std::lround(scenario.default_duration_s * options.fps)));
  }
  const int n = shot.options.frames;

  // Root generator and its children, in a fixed order.
  Rng root(options.seed);
  Rng clock_rng = ChildRng(root);
  Rng k61_rng = ChildRng(root);
  Rng scenario_rng = ChildRng(root);
  Rng imu_rng = ChildRng(root);
  Rng track_rng = ChildRng(root);

  shot.manifest.fps = options.fps;
  shot.manifest.width = options.width;
  shot.manifest.height = options.height;
  shot.manifest.pixel_pitch_mm = options.pixel_pitch_mm;
  shot.manifest.lens_type = "spherical";
  shot.manifest.lens_name = options.lens.name;
  shot.manifest.lens_serial = options.lens_serial;

  shot.schedule.n_polls = n;
  shot.schedule.interval_s = poll_interval_s;
  shot.schedule.first_frame = options.first_frame;
  shot.schedule.tick0 = uint16_t(UniformInt(clock_rng, 65536));
  shot.schedule.seq0 = uint8_t(UniformInt(clock_rng, 256));
  shot.schedule.dropped = options.drop_polls;
  shot.schedule.dropped_bursts_carry_over = options.dropped_bursts_carry_over;

  shot.k61 = MakeSyntheticK61(options.k61, k61_rng).RoundedToFloat32();
  shot.lens = options.lens.RoundedToFloat32();

  ScenarioContext context;
  context.n_frames = n;
  context.fps = options.fps;
  context.poll_interval_s = shot.schedule.interval_s;
  context.td_s = options.td_s;
  context.lens = shot.lens;
  context.replay = replay ? &*replay : nullptr;
  ScenarioSetup setup = scenario.build(context, scenario_rng);
  if (!setup.trajectory || setup.focus_mm.size() != size_t(n) || setup.tstop.size() != size_t(n)) {
    throw std::logic_error("synth: scenario '" + scenario.name + "' built an incomplete setup");
  }
  if (setup.lens) {
    shot.lens = setup.lens->RoundedToFloat32();
    shot.manifest.lens_name = shot.lens.name;
  }
  shot.scenario_description = setup.description;
  shot.scenario_json = setup.details_json;
  shot.scene = std::move(setup.scene);
  shot.trajectory = std::shared_ptr<const BodyTrajectory>(std::move(setup.trajectory));
  shot.measured_imu = setup.measured_imu;

  Report(progress, "imu", 0.0);
  shot.imu = SimulateImu(*shot.trajectory, shot.schedule, options.imu, shot.k61, imu_rng,
                         [&](double f) { Report(progress, "imu", f); }, shot.measured_imu.get());
  Report(progress, "imu", 1.0);

  shot.frames.resize(size_t(n));
  for (int k = 0; k < n; ++k) {
    FrameTruth& f = shot.frames[size_t(k)];
    f.frame = options.first_frame + uint32_t(k);
    f.time_s = shot.imu.polls[size_t(k)].t + options.td_s;
    // The values as frames.csv writes them (3, 2 and 6 decimals), so that a
    // reader sees exactly the lens the truth was computed with.
    f.focus_mm = RoundTo(setup.focus_mm[size_t(k)], 3);
    f.tstop = RoundTo(setup.tstop[size_t(k)], 2);
    f.entrance_pupil_mm = RoundTo(shot.lens.EntrancePupilMm(f.focus_mm), 6);
    f.cx_mm = shot.lens.Param(kCx, f.focus_mm);
    f.cy_mm = shot.lens.Param(kCy, f.focus_mm);
    f.camera = SynthCameraAtFocus(shot.lens, f.focus_mm, options.width, options.height,
                                  options.pixel_pitch_mm);
    f.body = shot.trajectory->At(f.time_s);
    f.T_W_C = f.body.T_W_B() * SynthT_B_C(f.cx_mm, f.cy_mm, f.entrance_pupil_mm);
    if (k % 256 == 0) Report(progress, "truth", double(k) / n);
  }
  Report(progress, "truth", 1.0);
  if (shot.measured_imu) {
    // A recording's biases: at the first and last frame's exposure.
    for (int s = 0; s < 2; ++s) {
      shot.imu.stats[size_t(s)].bias_initial = shot.measured_imu->Bias(s, shot.frames.front().time_s);
      shot.imu.stats[size_t(s)].bias_final = shot.measured_imu->Bias(s, shot.frames.back().time_s);
    }
  }
  if (!shot.scene.points().empty()) {
    Report(progress, "tracks", 0.0);
    shot.tracks = GenerateTracks(shot.scene, shot.frames, options.tracks, track_rng,
                                 [&](double f) { Report(progress, "tracks", f); });
    Report(progress, "tracks", 1.0);
  }
  return shot;
}

Status GenerateSynthShot(const SynthOptions& options, const std::string& dir,
                         const ProgressFn& progress) {
  Result<SynthShot> shot = BuildSynthShot(options, progress);
  if (!shot) return Status::Fail(shot.error());
  return WriteSynthShot(dir, *shot, progress);
}

}  // namespace pt::synth
