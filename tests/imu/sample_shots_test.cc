// Decoding the two sample shots written by an independent implementation of
// the spec (../shared/reference/sample_shots/) and comparing with their
// truth/imu_truth.csv and truth/params.json.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "imu/decode.h"
#include "imu/imu_csv.h"
#include "imu_test_util.h"

namespace pt {
namespace {

using testing::ReadImuTruth;
using testing::SampleShot;
using testing::TruthRow;

nlohmann::json ReadParams(const std::string& shot) {
  std::ifstream f(SampleShot(shot) + "/truth/params.json");
  EXPECT_TRUE(f.good());
  return nlohmann::json::parse(f);
}

// Largest change between consecutive true sample intervals of one sensor
// (delivered samples), ticks: the Lipschitz constant c of the sample
// intervals that bounds the interpolation error.
double MaxIntervalChangeTicks(const std::vector<const TruthRow*>& rows) {
  double c = 0;
  for (size_t i = 2; i < rows.size(); ++i) {
    const double h1 = (rows[i - 1]->t_s - rows[i - 2]->t_s) * 150000.0;
    const double h2 = (rows[i]->t_s - rows[i - 1]->t_s) * 150000.0;
    c = std::max(c, std::abs(h2 - h1));
  }
  return c;
}

class SampleShotTest : public ::testing::TestWithParam<std::string> {};

// Every delivered sample (poll >= 0) is decoded, in the same number, with its
// time within the bound below and its value within ADC rounding of `meas`;
// no undelivered sample (poll = -1) appears.
//
// Time bound (150 kHz ticks). The writer stores round(t * 150000) (+ tick0),
// so every burst end and poll time we recover is within 0.5 tick of the truth
// (poll 0 is exactly zero). A sample interpolated between burst ends t_{k-1}
// and t_k (seed 5.3) is a convex combination of them (rounding <= 0.5 tick)
// and differs from the true sample time by at most i (8 - i) c / 2 <= 8 c,
// c the largest change between consecutive true sample intervals (the rate is
// not constant). The first burst is extrapolated with the next interval:
// 0.5 (t_0) + 7/8 (both ends of the next interval) + 52.5 c (the sum over the
// 7 extrapolated intervals of their distance to the next burst's intervals).
// Plus 0.001 tick for our rounding to ns (0.5 ns) and the truth's printing.
//
// Value bound per axis: raw = round(r), |raw - r| <= 0.5 LSB, pushed through
// the calibration: 0.5 sum_j |L_ij| for the linear part, and for the gyro
// sum_j |Q_ij| |raw_j^2 - r_j^2| <= sum_j |Q_ij| 0.5 (2 |raw_j| + 0.5), plus
// a relative 1e-9 for the float32 matrices printed in double and the truth's
// 13 printed digits.
TEST_P(SampleShotTest, MatchesIndependentTruth) {
  const std::string shot = GetParam();
  auto decoded = DecodeShotImu(SampleShot(shot));
  ASSERT_TRUE(decoded.ok()) << decoded.error();
  auto k61 = ReadK61(SampleShot(shot) + "/lens_k61.bin");
  ASSERT_TRUE(k61.ok()) << k61.error();
  const auto truth = ReadImuTruth(SampleShot(shot) + "/truth/imu_truth.csv");
  ASSERT_FALSE(truth.empty());
  const DecodeReport& rep = decoded->report;
  EXPECT_EQ(rep.dropped_polls, 0);
  EXPECT_EQ(rep.age_check_failures, 0);
  EXPECT_TRUE(rep.rejected.empty());
  EXPECT_TRUE(rep.burst_gaps.empty());
  EXPECT_FALSE(rep.truncated_tail);

  for (const std::string sensor : {"accel", "gyro", "mag"}) {
    SCOPED_TRACE(shot + " " + sensor);
    std::vector<const TruthRow*> delivered, undelivered;
    for (const TruthRow& r : truth) {
      if (r.sensor != sensor) continue;
      (r.poll >= 0 ? delivered : undelivered).push_back(&r);
    }
    std::stable_sort(delivered.begin(), delivered.end(),
                     [](const TruthRow* a, const TruthRow* b) { return a->t_s < b->t_s; });
    const std::vector<ImuSample>& ours = sensor == "accel"  ? decoded->accel
                                         : sensor == "gyro" ? decoded->gyro
                                                            : decoded->mag;
    ASSERT_EQ(ours.size(), delivered.size());
    ASSERT_FALSE(ours.empty());
    const double c = sensor == "mag" ? 0.0 : MaxIntervalChangeTicks(delivered);
    const double interior_bound = 0.5 + 8.0 * c + 1e-3;
    const double first_bound = 0.5 + 7.0 / 8.0 + 52.5 * c + 1e-3;
    double worst_dt = 0;
    for (size_t i = 0; i < ours.size(); ++i) {
      const TruthRow& t = *delivered[i];
      const double dt_ticks = (NsToSeconds(ours[i].t_ns) - t.t_s) * 150000.0;
      const double bound = (sensor != "mag" && i < 8) ? first_bound : interior_bound;
      worst_dt = std::max(worst_dt, std::abs(dt_ticks));
      ASSERT_LE(std::abs(dt_ticks), bound) << "sample " << i << " t_s " << t.t_s;
      for (int a = 0; a < 3; ++a) {
        double lsb = 0;
        if (sensor == "accel") {
          lsb = 0.5 * k61->acc.row(a).head<3>().cwiseAbs().sum();
        } else if (sensor == "mag") {
          lsb = 0.5 * k61->mag.row(a).head<3>().cwiseAbs().sum();
        } else {
          lsb = 0.5 * k61->gyro.row(a).head<3>().cwiseAbs().sum();
          for (int j = 0; j < 3; ++j)
            lsb += std::abs(k61->gyro(a, 3 + j)) * 0.5 * (2.0 * std::abs(t.raw[j]) + 0.5);
        }
        const double bound_v = lsb + 1e-9 * std::abs(t.meas[a]) + 1e-15;
        ASSERT_NEAR(ours[i].value[a], t.meas[a], bound_v)
            << "sample " << i << " axis " << a << " t_s " << t.t_s;
      }
    }
    RecordProperty(sensor + "_worst_dt_ticks", std::to_string(worst_dt));
    // Samples never delivered must not appear: none of ours within half a
    // sample interval (1/238/2 s = 315 ticks) of an undelivered one.
    for (const TruthRow* u : undelivered) {
      const int64_t t_ns = std::llround(u->t_s * 1e9);
      auto it = std::lower_bound(ours.begin(), ours.end(), t_ns,
                                 [](const ImuSample& s, int64_t t) { return s.t_ns < t; });
      const int64_t half = 2100000;  // ns, about half a sample interval
      if (it != ours.end()) {
        EXPECT_GT(it->t_ns - t_ns, half) << "undelivered sample at " << u->t_s << " present";
      }
      if (it != ours.begin()) {
        EXPECT_GT(t_ns - (it - 1)->t_ns, half) << "undelivered sample at " << u->t_s << " present";
      }
    }
  }
}

// The raw integers the reader extracts equal the truth's raw column, burst
// by burst in file order (a test of the byte layout: sample-major x, y, z).
TEST_P(SampleShotTest, RawValuesMatchTruth) {
  const std::string shot = GetParam();
  auto log = ReadKdiLog(SampleShot(shot) + "/kdi.bin");
  ASSERT_TRUE(log.ok()) << log.error();
  const auto truth = ReadImuTruth(SampleShot(shot) + "/truth/imu_truth.csv");
  for (int s = 0; s < 2; ++s) {
    std::vector<const TruthRow*> rows;
    for (const TruthRow& r : truth)
      if (r.poll >= 0 && r.sensor == (s == 0 ? "accel" : "gyro")) rows.push_back(&r);
    std::stable_sort(rows.begin(), rows.end(),
                     [](const TruthRow* a, const TruthRow* b) { return a->t_s < b->t_s; });
    size_t i = 0;
    for (size_t k = 0; k < log->records.size(); ++k) {
      for (const KdiBurst& b : log->records[k].bursts) {
        if (b.sensor != s) continue;
        for (int j = 0; j < 8; ++j, ++i) {
          ASSERT_LT(i, rows.size());
          EXPECT_EQ(rows[i]->poll, int(k));
          for (int a = 0; a < 3; ++a) ASSERT_EQ(b.raw[size_t(j)][a], rows[i]->raw[a]);
        }
      }
    }
    EXPECT_EQ(i, rows.size());
  }
  // Magnetometer: one per poll.
  size_t k = 0;
  for (const TruthRow& r : truth) {
    if (r.sensor != "mag") continue;
    ASSERT_LT(k, log->records.size());
    for (int a = 0; a < 3; ++a) EXPECT_EQ(log->records[k].mag_raw[a], r.raw[a]);
    ++k;
  }
  EXPECT_EQ(k, log->records.size());
}

// truth/params.json: the writer's tick0 and seq0 are the first record's raw
// values, the measured clock drift agrees with the writer's (within the
// rounding of the last poll time: 0.5 tick over the shot), and the newest
// burst ages it states stay inside our age bound (so the bound accepts them).
TEST_P(SampleShotTest, AgreesWithParams) {
  const std::string shot = GetParam();
  const nlohmann::json p = ReadParams(shot);
  auto log = ReadKdiLog(SampleShot(shot) + "/kdi.bin");
  ASSERT_TRUE(log.ok()) << log.error();
  EXPECT_EQ(log->records.front().poll_ticks, p["tick0"].get<int>());
  EXPECT_EQ(log->records.front().seq, p["seq0"].get<int>());
  EXPECT_EQ(log->records.front().frame, p["first_frame"].get<uint32_t>());
  EXPECT_EQ(log->records.size(), p["n_frames"].get<size_t>());
  auto decoded = DecodeShotImu(SampleShot(shot));
  ASSERT_TRUE(decoded.ok()) << decoded.error();
  const double span_ticks = double(decoded->polls.back().ticks);
  const double drift_tol_ppm = 0.5 / span_ticks * 1e6;
  EXPECT_NEAR(decoded->report.clock_drift_ppm, p["lens_clock_drift_ppm"].get<double>(),
              drift_tol_ppm);
  // Poll times: frame k at k * poll_interval_s, to the 0.5 tick rounding.
  const double interval = p["poll_interval_s"].get<double>();
  for (size_t k = 0; k < decoded->polls.size(); ++k) {
    EXPECT_NEAR(NsToSeconds(decoded->polls[k].t_ns), double(k) * interval, 0.5 / 150000 + 1e-9);
  }
  const DecodeOptions defaults;
  for (const char* s : {"accel", "gyro"}) {
    const double max_age = p["imu"][s]["newest_burst_age_max_s"].get<double>();
    EXPECT_LT(max_age, defaults.max_newest_age_s) << s;
    EXPECT_EQ(p["imu"][s]["n_samples_delivered"].get<size_t>(),
              std::string(s) == "accel" ? decoded->accel.size() : decoded->gyro.size());
  }
}

// K61: our column-major reading reproduces the writer's matrices exactly
// (params.json "k61", written from the same float32 values).
TEST_P(SampleShotTest, K61ColumnMajorMatchesParams) {
  const std::string shot = GetParam();
  const nlohmann::json p = ReadParams(shot);
  auto k61 = ReadK61(SampleShot(shot) + "/lens_k61.bin");
  ASSERT_TRUE(k61.ok()) << k61.error();
  auto check = [&](const char* name, const auto& M) {
    const auto& rows = p["k61"][name];
    ASSERT_EQ(rows.size(), size_t(M.rows())) << name;
    for (int r = 0; r < M.rows(); ++r) {
      ASSERT_EQ(rows[size_t(r)].size(), size_t(M.cols())) << name;
      for (int c = 0; c < M.cols(); ++c) {
        const double v = rows[size_t(r)][size_t(c)].get<double>();
        EXPECT_EQ(M(r, c), double(float(v))) << name << "(" << r << "," << c << ")";
      }
    }
  };
  check("acc", k61->acc);
  check("gyro", k61->gyro);
  check("mag", k61->mag);
}

// imu.csv round trip: what the writer prints reads back to the same times
// (1 ns) and values (10 significant digits).
TEST_P(SampleShotTest, ImuCsvRoundTrip) {
  const std::string shot = GetParam();
  auto decoded = DecodeShotImu(SampleShot(shot));
  ASSERT_TRUE(decoded.ok()) << decoded.error();
  const std::string path = testing::ScratchDir("imudec_csv_" + shot) + "/imu.csv";
  ASSERT_TRUE(WriteImuCsv(path, decoded->accel, decoded->gyro, decoded->mag).ok());
  auto back = ReadImuCsv(path);
  ASSERT_TRUE(back.ok()) << back.error();
  const std::vector<ImuSample>* a[3] = {&decoded->accel, &decoded->gyro, &decoded->mag};
  const std::vector<ImuSample>* b[3] = {&back->accel, &back->gyro, &back->mag};
  for (int s = 0; s < 3; ++s) {
    ASSERT_EQ(a[s]->size(), b[s]->size());
    for (size_t i = 0; i < a[s]->size(); ++i) {
      EXPECT_EQ((*a[s])[i].t_ns, (*b[s])[i].t_ns);
      for (int k = 0; k < 3; ++k) {
        const double v = (*a[s])[i].value[k];
        EXPECT_NEAR((*b[s])[i].value[k], v, 5e-10 * std::abs(v) + 1e-300);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Shots, SampleShotTest, ::testing::Values("cooke_example", "handheld_48"));

}  // namespace
}  // namespace pt
