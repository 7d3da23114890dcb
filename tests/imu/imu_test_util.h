// Helpers shared by the imu decoding tests (not a test itself).
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/csv.h"
#include "imu/kdi.h"

namespace pt::testing {

inline std::string SharedPath(const std::string& rel) {
  return std::string(PT_SHARED_DIR) + "/" + rel;
}
inline std::string SampleShot(const std::string& name) {
  return SharedPath("reference/sample_shots/" + name);
}
// A scratch folder under the build tree (created, emptied).
inline std::string ScratchDir(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(PT_BINARY_DIR) / "test_scratch" / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

// One row of a sample shot's truth/imu_truth.csv (written by the independent
// generator): sensor,t_s,poll,ideal_x..z,meas_x..z,raw_x..z.
struct TruthRow {
  std::string sensor;
  double t_s = 0;
  int poll = -1;
  std::array<double, 3> meas{};
  std::array<int, 3> raw{};
};

inline std::vector<TruthRow> ReadImuTruth(const std::string& path) {
  std::vector<TruthRow> rows;
  auto t = CsvTable::Read(
      path, {"sensor", "t_s", "poll", "meas_x", "meas_y", "meas_z", "raw_x", "raw_y", "raw_z"});
  EXPECT_TRUE(t.ok()) << t.error();
  if (!t.ok()) return rows;
  const char* axes[3] = {"x", "y", "z"};
  for (size_t r = 0; r < t->rows(); ++r) {
    TruthRow row;
    row.sensor = t->field(r, "sensor");
    row.t_s = t->GetDouble(r, "t_s").value();
    row.poll = int(t->GetInt(r, "poll").value());
    for (int a = 0; a < 3; ++a) {
      row.meas[a] = t->GetDouble(r, std::string("meas_") + axes[a]).value();
      row.raw[a] = int(t->GetInt(r, std::string("raw_") + axes[a]).value());
    }
    rows.push_back(row);
  }
  return rows;
}

// A synthetic Kdi log built here, independently of the decoder: polls once
// per frame on a lens clock that drifts against the frame clock, accel and
// gyro bursts of 8 samples at constant rates, each burst delivered by the
// first poll at or after its end. Sample values encode (sensor, burst,
// sample) so a test can find them: raw = {burst % 30000, sample, sensor}.
struct SynthSpec {
  double fps = 24.0;
  int frames = 120;
  uint32_t first_frame = 1001;
  double drift_ppm = -40.0;  // lens clock against frame clock
  double rate_hz[2] = {238.0, 236.5};
  double first_end_s[2] = {-0.061, -0.0497};  // end of each sensor's first burst
  uint16_t tick0 = 52000;                     // poll 0's raw timestamp
  uint8_t seq0 = 250;
};

struct SynthLog {
  std::vector<KdiRecord> records;
  std::vector<int64_t> poll_ticks;          // true unwrapped, from poll 0
  std::vector<int64_t> burst_end_ticks[2];  // true, unwrapped, per sensor
};

inline int64_t RoundTicks(double t_s) { return std::llround(t_s * 150000.0); }

inline SynthLog MakeSynthLog(const SynthSpec& spec) {
  SynthLog out;
  const double lens_per_frame = (1.0 + spec.drift_ppm * 1e-6) / spec.fps;
  size_t next[2] = {0, 0};
  for (int k = 0; k < spec.frames; ++k) {
    const double tp = k * lens_per_frame;
    const int64_t tp_ticks = RoundTicks(tp);
    out.poll_ticks.push_back(tp_ticks);
    KdiRecord rec;
    rec.frame = spec.first_frame + uint32_t(k);
    rec.seq = uint8_t(spec.seq0 + k);
    rec.poll_ticks = uint16_t((tp_ticks + spec.tick0) & 0xffff);
    rec.mag_raw = {int16_t(k), int16_t(-k), int16_t(7)};
    // Bursts of both sensors ending in (previous poll, this poll], time order.
    while (true) {
      int best = -1;
      double best_t = 0;
      for (int s = 0; s < 2; ++s) {
        const double te = spec.first_end_s[s] + double(next[s]) * 8.0 / spec.rate_hz[s];
        if (te <= tp && (best < 0 || te < best_t)) {
          best = s;
          best_t = te;
        }
      }
      if (best < 0) break;
      const int64_t te_ticks = RoundTicks(best_t);
      KdiBurst b;
      b.sensor = uint8_t(best);
      b.ticks = uint16_t((te_ticks + spec.tick0) & 0xffff);
      for (int i = 0; i < 8; ++i) {
        b.raw[size_t(i)] = {int16_t(next[best] % 30000), int16_t(i), int16_t(best)};
      }
      out.burst_end_ticks[best].push_back(te_ticks);
      rec.bursts.push_back(b);
      ++next[best];
    }
    out.records.push_back(rec);
  }
  return out;
}

}  // namespace pt::testing
