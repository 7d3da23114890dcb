// Writing a built synthetic shot as a shot folder (FORMATS.md). Files only:
// every value comes from the SynthShot (synth.cc builds it).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/binary_io.h"
#include "core/frames.h"
#include "datasets_synth/synth.h"

namespace pt::synth {

namespace {
constexpr char kKdiMagic[] = "KDILOG1\n";  // 8 bytes in the file, no terminator

void Report(const ProgressFn& p, const std::string& stage, double f) {
  if (p) p(stage, f);
}
}  // namespace

std::vector<uint8_t> EncodeKdiBin(const ImuSimulation& imu) {
  std::vector<uint8_t> b(kKdiMagic, kKdiMagic + 8);
  for (const SimPoll& p : imu.polls) {
    if (p.dropped) continue;
    const size_t n_bursts = p.bursts.size();
    if (n_bursts > 255) throw std::logic_error("EncodeKdiBin: more than 255 bursts in one poll");
    AppendU32(b, p.frame);
    AppendU16(b, uint16_t(10 + 51 * n_bursts));
    AppendU8(b, p.seq);
    AppendU16(b, p.ticks);
    for (int i = 0; i < 3; ++i) AppendI16(b, p.mag_raw[size_t(i)]);
    AppendU8(b, uint8_t(n_bursts));
    for (size_t bi : p.bursts) {
      const SimBurst& burst = imu.bursts[bi];
      AppendU8(b, uint8_t(burst.sensor));
      AppendU16(b, burst.ticks);
      const std::vector<SimSample>& s = imu.samples[size_t(burst.sensor)];
      for (int i = 0; i < kSamplesPerBurst; ++i)
        for (int a = 0; a < 3; ++a) AppendI16(b, s[burst.first + size_t(i)].raw[size_t(a)]);
    }
  }
  return b;
}

namespace {

std::string Fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

// A quaternion with qw >= 0 as "qw,qx,qy,qz".
std::string QuatCsv(const SO3d& R) {
  Eigen::Quaterniond q = R.unit_quaternion();
  if (q.w() < 0) q.coeffs() *= -1.0;
  return Fmt("%.12f", q.w()) + "," + Fmt("%.12f", q.x()) + "," + Fmt("%.12f", q.y()) + "," +
         Fmt("%.12f", q.z());
}

std::string Vec3Csv(const Eigen::Vector3d& v, const char* format) {
  return Fmt(format, v.x()) + "," + Fmt(format, v.y()) + "," + Fmt(format, v.z());
}

Status WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  if (!out) return Status::Fail(path + ": cannot open for writing");
  out << text;
  out.close();
  if (!out) return Status::Fail(path + ": write failed");
  return Status::Ok();
}

nlohmann::json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

template <int Cols>
nlohmann::json Rows(const Eigen::Matrix<double, 3, Cols>& M) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < Cols; ++c) row.push_back(M(r, c));
    j.push_back(row);
  }
  return j;
}

// ~150 lines on purpose: truth/params.json as one flat listing of every value
// the generator chose, in the file's own order (docs/datasets_synth.md).
nlohmann::json ParamsJson(const SynthShot& shot) {
  const SynthOptions& o = shot.options;
  nlohmann::json j;
  j["generator"] = "pupiltrack datasets_synth";
  j["scenario"] = o.scenario;
  j["description"] = shot.scenario_description;
  j["scenario_details"] = nlohmann::json::parse(shot.scenario_json);
  j["seed"] = o.seed;
  j["n_frames"] = o.frames;
  j["first_frame"] = o.first_frame;
  j["fps"] = o.fps;
  j["gravity_W"] = Vec(GravityW());
  j["T_FP_B"] = {{"R", Rows<3>(R_FP_B())}, {"p_m", Vec(t_FP_B())}};
  j["lens_clock_drift_ppm"] = o.clock_drift_ppm;
  j["poll_interval_s"] = shot.schedule.interval_s;
  j["time_offset_td_s"] = o.td_s;
  j["time_offset_note"] =
      "exposure(frame k) = poll(frame k) + td on the lens clock; time_s = 0 at the first poll";
  j["tick0"] = shot.schedule.tick0;
  j["seq0"] = shot.schedule.seq0;
  j["tick_note"] = "timestamp = (round(t_s * 150000) + tick0) mod 65536";
  j["dropped_polls"] = o.drop_polls;
  j["dropped_polls_bursts"] =
      o.dropped_bursts_carry_over ? "delivered by the next kept poll" : "lost";
  if (!shot.take_json.empty()) j["take"] = nlohmann::json::parse(shot.take_json);
  if (!shot.imu.wander[0].empty() || !shot.imu.wander[1].empty()) {
    nlohmann::json w;
    const char* wn[2] = {"accel", "gyro"};
    for (int s = 0; s < 2; ++s) {
      for (const auto& k : shot.imu.wander[size_t(s)]) {
        w[wn[s]].push_back({{"amplitude", k[0]}, {"period_s", k[1]}, {"phase_rad", k[2]}});
      }
    }
    w["model"] = "bias += amplitude sin(2 pi t / period + phase) per axis (temperature-like)";
    j["imu_bias_wander"] = w;
  }
  j["shutter"] =
      "global: time_s is the centre of the exposure; images/ (if rendered) integrate the "
      "interval recorded under images";

  nlohmann::json imu;
  const char* names[2] = {"accel", "gyro"};
  const char* units[2] = {"m/s^2", "rad/s"};
  const double density[2] = {o.imu.accel_noise_density, o.imu.gyro_noise_density};
  const double rw[2] = {o.imu.accel_bias_rw, o.imu.gyro_bias_rw};
  const double b0[2] = {o.imu.accel_bias0_sigma, o.imu.gyro_bias0_sigma};
  for (int s = 0; s < 2; ++s) {
    const SensorSimStats& st = shot.imu.stats[size_t(s)];
    const DriftingClock& clock = shot.imu.clocks[size_t(s)];
    nlohmann::json c;
    c["unit"] = units[s];
    c["noise_density"] = density[s];
    c["sigma_per_sample"] = density[s] * std::sqrt(o.imu.rate_nominal_hz);
    c["bias_rw"] = rw[s];
    c["bias0_sigma"] = b0[s];
    c["bias_initial"] = Vec(st.bias_initial);
    c["bias_final"] = Vec(st.bias_final);
    if (shot.measured_imu) {
      // A recording: its own noise and biases; nothing simulated.
      c["noise_density"] = nullptr;
      c["sigma_per_sample"] = nullptr;
      c["bias_rw"] = nullptr;
      c["bias0_sigma"] = nullptr;
      c["bias_note"] =
          "recorded IMU: bias_initial / bias_final are the recording's ground-truth biases at "
          "the first / last frame's exposure; no noise or bias was added";
    }
    c["rate_nominal_hz"] = clock.nominal_hz();
    c["rate_variation"] = o.imu.rate_variation;
    for (const DriftingClock::Term& t : clock.terms()) {
      c["rate_terms"].push_back(
          {{"amplitude", t.amplitude}, {"freq_hz", t.freq_hz}, {"phase_rad", t.phase_rad}});
    }
    c["clock_phase0"] = clock.phase0();
    c["n_samples_generated"] = shot.imu.samples[size_t(s)].size();
    c["n_samples_delivered"] = st.n_delivered;
    c["n_clipped"] = st.n_clipped;
    c["newest_burst_age_max_s"] = st.newest_age_max_s;
    c["polls_without_burst"] = st.polls_without_burst;
    imu[names[s]] = c;
  }
  imu["mag"] = {{"unit", "T"},
                {"field_world_T", Vec(shot.imu.mag_field_W)},
                {"sigma", o.imu.mag_noise_sigma},
                {"n_clipped", shot.imu.mag_clipped}};
  // Only replays say so (simulated shots' params.json stay as they were).
  if (shot.measured_imu) imu["source"] = "recording (scenario_details: files, resampling)";
  j["imu"] = imu;
  j["k61"] = {{"acc", Rows<4>(shot.k61.acc)},
              {"gyro", Rows<7>(shot.k61.gyro)},
              {"mag", Rows<4>(shot.k61.mag)}};
  nlohmann::json lens;
  lens["name"] = shot.lens.name;
  lens["S_min"] = shot.lens.S_min_mm;
  lens["a_nom"] = shot.lens.a_nom_mm;
  for (int p = 0; p < kLensParamCount; ++p) {
    const auto& c = shot.lens.poly[size_t(p)];
    lens["poly"][LensParamName(p)] = {c[0], c[1], c[2], c[3]};
  }
  const auto& e = shot.lens.entrance_pupil_poly_dn;
  lens["entrance_pupil_poly_dn"] = {e[0], e[1], e[2]};
  lens["shading"] = shot.lens.shading;
  j["lens"] = lens;
  j["image"] = {{"width", o.width}, {"height", o.height}, {"pixel_pitch_mm", o.pixel_pitch_mm}};
  const SynthTracks& tr = shot.tracks;
  if (shot.scene.points().empty()) {
    j["tracks"] = {{"n_tracks", 0}, {"note", "no scene: no tracks for this scenario"}};
  } else {
    const TrackOptions& to = o.tracks;
    int vis_min = tr.visible_per_frame.empty() ? 0 : tr.visible_per_frame[0], vis_max = 0;
    double vis_sum = 0;
    for (int v : tr.visible_per_frame) {
      vis_min = std::min(vis_min, v);
      vis_max = std::max(vis_max, v);
      vis_sum += v;
    }
    j["tracks"] = {
        {"n_tracks", tr.n_tracks},
        {"n_observations", tr.observations.size()},
        {"n_outliers", tr.n_outliers},
        {"sigma_px", to.noise_px},
        {"outlier_fraction_target", to.outlier_fraction},
        {"outlier_px", {to.outlier_min_px, to.outlier_max_px}},
        {"dropout_per_frame", to.dropout_per_frame},
        {"reacquire_gap_frames", to.reacquire_gap_frames},
        {"margin_px", to.margin_px},
        {"ended",
         {{"left_image", tr.ended_left_image},
          {"occluded", tr.ended_occluded},
          {"dropout", tr.ended_dropout}}},
        {"visible_per_frame",
         {{"min", vis_min},
          {"max", vis_max},
          {"mean",
           tr.visible_per_frame.empty() ? 0.0 : vis_sum / double(tr.visible_per_frame.size())}}},
        {"note",
         "track id = point id; tracks_clean.csv: exact non-central projection, "
         "outlier = 1 for gross outliers (measured = clean + 5-50 px)"}};
    nlohmann::json scene;
    for (const SceneSurface& s : shot.scene.surfaces()) {
      scene["surfaces"].push_back({{"id", s.id},
                                   {"name", s.name},
                                   {"texture_id", s.texture_id},
                                   {"origin_W", Vec(s.origin_W)},
                                   {"axis_u_W", Vec(s.axis_u_W)},
                                   {"axis_v_W", Vec(s.axis_v_W)},
                                   {"size_m", {s.size_u_m, s.size_v_m}}});
    }
    scene["n_scene_points"] = shot.scene.points().size();
    j["scene"] = scene;
  }
  return j;
}

}  // namespace

Status WriteSynthShot(const std::string& dir, const SynthShot& shot, const ProgressFn& progress) {
  std::error_code ec;
  std::filesystem::create_directories(ShotPath(dir, "truth"), ec);
  if (ec) return Status::Fail(ShotPath(dir, "truth") + ": cannot create (" + ec.message() + ")");
  Report(progress, "write", 0.0);

  if (Status s = WriteShotManifest(dir, shot.manifest); !s) return s;
  if (Status s = WriteFloat32File(ShotPath(dir, "lens_k61.bin"), shot.k61.ToFloats()); !s) return s;
  if (Status s =
          WriteFloat32File(ShotPath(dir, "lens_distortion.bin"), shot.lens.DistortionFloats());
      !s)
    return s;
  if (Status s = WriteFloat32File(ShotPath(dir, "lens_shading.bin"), shot.lens.ShadingFloats()); !s)
    return s;
  if (Status s = WriteFileBytes(ShotPath(dir, "kdi.bin"), EncodeKdiBin(shot.imu)); !s) return s;

  std::string frames = "frame,focus_mm,tstop,entrance_pupil_mm\n";
  std::string body = "frame,time_s,tx,ty,tz,qw,qx,qy,qz,vx,vy,vz\n";
  std::string camera = "frame,time_s,tx,ty,tz,qw,qx,qy,qz\n";
  for (const FrameTruth& f : shot.frames) {
    const std::string fr = std::to_string(f.frame);
    const std::string t = Fmt("%.9f", f.time_s);
    frames += fr + "," + (std::isinf(f.focus_mm) ? std::string("inf") : Fmt("%.3f", f.focus_mm)) +
              "," + Fmt("%.2f", f.tstop) + "," + Fmt("%.6f", f.entrance_pupil_mm) + "\n";
    body += fr + "," + t + "," + Vec3Csv(f.body.p_W_B, "%.10f") + "," + QuatCsv(f.body.R_W_B) +
            "," + Vec3Csv(f.body.v_W, "%.10f") + "\n";
    camera += fr + "," + t + "," + Vec3Csv(f.T_W_C.translation(), "%.10f") + "," +
              QuatCsv(f.T_W_C.so3()) + "\n";
  }
  if (Status s = WriteText(ShotPath(dir, "frames.csv"), frames); !s) return s;
  if (Status s = WriteText(ShotPath(dir, "truth/body.csv"), body); !s) return s;
  if (Status s = WriteText(ShotPath(dir, "truth/camera.csv"), camera); !s) return s;
  {
    std::string points = "point,x,y,z\n";
    for (const TrackPoint& p : shot.tracks.points) {
      points += std::to_string(p.id) + "," + Vec3Csv(p.p_W, "%.10f") + "\n";
    }
    if (Status s = WriteText(ShotPath(dir, "truth/points.csv"), points); !s) return s;
  }
  if (!shot.scene.points().empty()) {
    std::string tracks = "frame,track,u,v\n";
    std::string clean = "frame,track,u,v,outlier\n";
    tracks.reserve(shot.tracks.observations.size() * 32);
    clean.reserve(shot.tracks.observations.size() * 40);
    char buf[128];
    for (const TrackObservation& o : shot.tracks.observations) {
      std::snprintf(buf, sizeof(buf), "%u,%d,%.4f,%.4f\n", o.frame, o.track, o.measured.x(),
                    o.measured.y());
      tracks += buf;
      std::snprintf(buf, sizeof(buf), "%u,%d,%.9f,%.9f,%d\n", o.frame, o.track, o.clean.x(),
                    o.clean.y(), o.outlier ? 1 : 0);
      clean += buf;
    }
    if (Status s = WriteText(ShotPath(dir, "tracks.csv"), tracks); !s) return s;
    if (Status s = WriteText(ShotPath(dir, "truth/tracks_clean.csv"), clean); !s) return s;
  }
  Report(progress, "write", 0.3);

  std::string imu =
      "sensor,t_s,poll,ideal_x,ideal_y,ideal_z,meas_x,meas_y,meas_z,raw_x,raw_y,raw_z\n";
  const char* names[2] = {"accel", "gyro"};
  for (int s = 0; s < 2; ++s) {
    for (const SimSample& x : shot.imu.samples[size_t(s)]) {
      imu += std::string(names[s]) + "," + Fmt("%.12f", x.t) + "," + std::to_string(x.poll) + "," +
             Vec3Csv(x.ideal, "%.12e") + "," + Vec3Csv(x.meas, "%.12e") + "," +
             std::to_string(x.raw[0]) + "," + std::to_string(x.raw[1]) + "," +
             std::to_string(x.raw[2]) + "\n";
    }
  }
  for (const SimPoll& p : shot.imu.polls) {
    imu += "mag," + Fmt("%.12f", p.t) + "," + std::to_string(p.dropped ? -1 : p.index) + "," +
           Vec3Csv(p.mag_ideal, "%.12e") + "," + Vec3Csv(p.mag_meas, "%.12e") + "," +
           std::to_string(p.mag_raw[0]) + "," + std::to_string(p.mag_raw[1]) + "," +
           std::to_string(p.mag_raw[2]) + "\n";
  }
  if (Status s = WriteText(ShotPath(dir, "truth/imu_truth.csv"), imu); !s) return s;
  Report(progress, "write", 0.8);
  if (Status s = WriteText(ShotPath(dir, "truth/params.json"), ParamsJson(shot).dump(1) + "\n"); !s)
    return s;
  Report(progress, "write", 1.0);
  return Status::Ok();
}

}  // namespace pt::synth
