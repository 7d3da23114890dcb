#include "datasets_synth/synth.h"

#include "core/csv.h"
#include "core/frames.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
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
  const bool takes = rest_s > 0 || bump || track_vibration;
  // The takes' motion parts are for the simulated camera-motion scenarios,
  // the ones RealTakeSensor names (not cooke_example, nor replays).
  if (takes && !RealTakeSensor(scenario)) {
    return fail("rest, bump and track vibration are for the camera-motion scenarios, not '" +
                scenario + "'");
  }
  if (!(rest_s >= 0 && rest_s <= 600)) return fail("rest_s must be in [0, 600] s");
  if (!(rest_ramp_s >= 0.05 && rest_ramp_s <= 10)) {
    return fail("rest_ramp_s must be in [0.05, 10] s");
  }
  if (track_vibration && scenario != "dolly") {
    return fail("track vibration is for the dolly scenario");
  }
  for (int d : drop_polls) {
    if (d <= 0) return fail("drop_polls: poll 0 (time zero) cannot be dropped, nor negative ones");
  }
  return true;
}

bool SynthOptions::RealTakeMotion(const std::string& name) {
  return name == "handheld" || name == "dolly" || name == "crane_long" ||
         name == "crane_repeat";
}

bool SynthOptions::RealTakeSensor(const std::string& name) {
  const ScenarioInfo* info = FindScenario(name);
  return info != nullptr && !info->replay && name != "cooke_example";
}

void SynthOptions::UseRealTake() {
  if (RealTakeMotion(scenario)) {
    rest_s = kRealTakeRestS;
    bump = true;
    track_vibration = scenario == "dolly";
  }
  if (RealTakeSensor(scenario)) {
    imu.ScaleNoise(kRealTakeImuNoiseScale);
    imu.UseConsumerTurnOnBiases();
    imu.UseBiasWander();
  }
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

// The real-take additions of SynthOptions on a built scenario (see synth.h):
// rests (RestWarpTrajectory; per-frame focus and T-stop resampled at the
// motion time s(t_k): frame j of the motion is at s = j / fps, linear
// between), dolly track vibration, a bump (PerturbedTrajectory). Records the
// choices in shot->take_json.
void ApplyTakeOptions(const SynthOptions& o, int n_motion, int n, Rng& rng, ScenarioSetup* setup,
                      SynthShot* shot) {
  if (!(o.rest_s > 0 || o.bump || o.track_vibration)) return;
  nlohmann::json j;
  std::shared_ptr<const BodyTrajectory> traj = shot->trajectory;
  std::shared_ptr<const RestWarpTrajectory> warp;
  if (o.rest_s > 0) {
    const double T = n_motion / o.fps;
    warp = std::make_shared<RestWarpTrajectory>(traj, T, o.rest_s, o.rest_ramp_s);
    traj = warp;
    auto resample = [&](const std::vector<double>& v) {
      std::vector<double> out(static_cast<size_t>(n));
      for (int k = 0; k < n; ++k) {
        const double x = std::clamp(warp->MotionTime(k / o.fps)[0] * o.fps, 0.0, n_motion - 1.0);
        const size_t j0 = size_t(std::floor(x)), j1 = std::min(j0 + 1, size_t(n_motion - 1));
        const double f = x - double(j0);
        out[size_t(k)] =
            std::isinf(v[j0]) || std::isinf(v[j1]) ? v[j0] : (1 - f) * v[j0] + f * v[j1];
      }
      return out;
    };
    setup->focus_mm = resample(setup->focus_mm);
    setup->tstop = resample(setup->tstop);
    j["rest"] = {{"rest_s", o.rest_s},
                 {"ramp_s", o.rest_ramp_s},
                 {"motion_s", T},
                 {"motion_frames", n_motion},
                 {"rests_s", {{0.0, o.rest_s}, {o.rest_s + T + o.rest_ramp_s, warp->total_s()}}},
                 {"model", "motion time s(t): 0 in the rests, minimum-jerk ramps of its rate"}};
  }
  // Pitch axis: the camera's x axis in B.
  const Eigen::Vector3d pitch_B = R_FP_B().transpose() * R_FP_C() * Eigen::Vector3d::UnitX();
  if (o.track_vibration) {
    // Height and pitch: two sinusoids each (11-29 Hz, random phases), scaled
    // by the motion's rate r(t) = s'(t) (no vibration at rest). A choice made
    // here (a dolly on rails with joints), not a measurement.
    const std::array<double, 2> fz{Uniform(rng, 11, 15), Uniform(rng, 23, 29)};
    const std::array<double, 2> fr{Uniform(rng, 12, 16), Uniform(rng, 19, 24)};
    const std::array<double, 2> pz{Uniform(rng, 0, 6.3), Uniform(rng, 0, 6.3)};
    const std::array<double, 2> pr{Uniform(rng, 0, 6.3), Uniform(rng, 0, 6.3)};
    const std::array<double, 2> az{1.5e-4, 0.8e-4};                          // m
    const std::array<double, 2> ar{0.015 * M_PI / 180, 0.010 * M_PI / 180};  // rad
    // r = s', r' = s'', r'' = s''' of the rest warp (1, 0, 0 without rests).
    auto rate = [warp](double t) {
      if (!warp) return std::array<double, 3>{1.0, 0.0, 0.0};
      const std::array<double, 4> m = warp->MotionTime(t);
      return std::array<double, 3>{m[1], m[2], m[3]};
    };
    auto vib = [rate](std::array<double, 2> amp, std::array<double, 2> freq,
                      std::array<double, 2> phase) {
      return [=](double t) {
        ScalarJet s;
        for (int i = 0; i < 2; ++i) {
          const double w = 2 * M_PI * freq[size_t(i)], x = w * t + phase[size_t(i)];
          s.v += amp[size_t(i)] * std::sin(x);
          s.d1 += amp[size_t(i)] * w * std::cos(x);
          s.d2 -= amp[size_t(i)] * w * w * std::sin(x);
        }
        // (r s)' = r' s + r s', (r s)'' = r'' s + 2 r' s' + r s''.
        const std::array<double, 3> r = rate(t);
        ScalarJet out;
        out.v = r[0] * s.v;
        out.d1 = r[1] * s.v + r[0] * s.d1;
        out.d2 = r[2] * s.v + 2 * r[1] * s.d1 + r[0] * s.d2;
        return out;
      };
    };
    traj = std::make_shared<PerturbedTrajectory>(traj, pitch_B, vib(ar, fr, pr),
                                                 Eigen::Vector3d::UnitZ(), vib(az, fz, pz));
    j["track_vibration"] = {{"height_m", az},   {"height_hz", fz}, {"height_phase_rad", pz},
                            {"pitch_rad", ar},  {"pitch_hz", fr},  {"pitch_phase_rad", pr},
                            {"pitch_axis", "camera x"},
                            {"note", "scaled by the motion's rate (none at rest)"}};
  }
  if (o.bump) {
    // A knock: 6 Hz in a Gaussian window of 0.08 s; 2 mm along (1, 0, 1) / sqrt(2)
    // in W and 0.3 deg of pitch. A choice made here, not a measurement.
    const double t0 = o.rest_s > 0 ? 0.5 * o.rest_s : 0.3, w = 0.08, f = 6.0;
    const double a_p = 0.002, a_r = 0.3 * M_PI / 180;
    traj = std::make_shared<PerturbedTrajectory>(
        traj, pitch_B, [=](double t) { return GaussianBurst(t, a_r, t0, w, f); },
        Eigen::Vector3d(1, 0, 1), [=](double t) { return GaussianBurst(t, a_p, t0, w, f); });
    j["bump"] = {{"t0_s", t0},
                 {"width_s", w},
                 {"freq_hz", f},
                 {"position_m", a_p},
                 {"direction_W", {M_SQRT1_2, 0, M_SQRT1_2}},
                 {"pitch_rad", a_r},
                 {"model", "A exp(-((t - t0) / w)^2) sin(2 pi f (t - t0))"}};
  }
  shot->trajectory = traj;
  shot->take_json = j.dump();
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
    if (options.rest_s > 0) {
      shot.options.frames +=
          int(std::lround((2 * options.rest_s + options.rest_ramp_s) * options.fps));
    }
  }
  const int n = shot.options.frames;
  // With rests, the scenario builds the motion alone, on n_motion frames.
  int n_motion = n;
  if (options.rest_s > 0) {
    n_motion = n - int(std::lround((2 * options.rest_s + options.rest_ramp_s) * options.fps));
    if (n_motion < int(std::ceil(options.rest_ramp_s * options.fps)) + 1) {
      const int need = n - n_motion + int(std::ceil(options.rest_ramp_s * options.fps)) + 1;
      return R::Fail("synth: " + std::to_string(n) + " frames leave no motion between the rests (" +
                     FormatDouble(options.rest_s) + " s before and after, " +
                     std::to_string(n - n_motion) + " frames with the " +
                     FormatDouble(options.rest_ramp_s) + " s ramps): give at least " +
                     std::to_string(need) + " frames, or --rest 0 (or --ideal-take) for a "
                     "shot without rests");
    }
  }

  // Root generator and its children, in a fixed order.
  Rng root(options.seed);
  Rng clock_rng = ChildRng(root);
  Rng k61_rng = ChildRng(root);
  Rng scenario_rng = ChildRng(root);
  Rng imu_rng = ChildRng(root);
  Rng track_rng = ChildRng(root);
  Rng take_rng = ChildRng(root);  // last: the real-take additions (off by default)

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
  context.n_frames = n_motion;
  context.fps = options.fps;
  context.poll_interval_s = shot.schedule.interval_s;
  context.td_s = options.td_s;
  context.lens = shot.lens;
  context.replay = replay ? &*replay : nullptr;
  ScenarioSetup setup = scenario.build(context, scenario_rng);
  if (!setup.trajectory || setup.focus_mm.size() != size_t(n_motion) ||
      setup.tstop.size() != size_t(n_motion)) {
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
  ApplyTakeOptions(options, n_motion, n, take_rng, &setup, &shot);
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
