// IMU simulation self-checks: clocks, noise and bias statistics against the
// options, burst delivery and timestamps, and kdi.bin bytes read back by the
// decoder's reader (imu/kdi.h, an independent implementation of FORMATS.md).
#include "datasets_synth/imu_sim.h"

#include <gtest/gtest.h>

#include <cmath>

#include "datasets_synth/synth.h"
#include "imu/kdi.h"

namespace pt::synth {
namespace {

SynthShot BuildDefault(uint64_t seed, std::vector<int> drop = {}) {
  SynthOptions o;
  o.seed = seed;
  o.drop_polls = std::move(drop);
  auto shot = BuildSynthShot(o);
  if (!shot.ok()) throw std::runtime_error(shot.error());
  return std::move(shot).value();
}

TEST(DriftingClock, PhaseRateAndInverse) {
  Rng rng(5);
  const DriftingClock c = DriftingClock::Random(238.0, 0.03, 2, 0.02, 0.15, rng);
  double amp = 0;
  for (const auto& t : c.terms()) amp += std::abs(t.amplitude);
  EXPECT_NEAR(amp, 0.03, 1e-15);
  for (double t = -1.0; t < 60.0; t += 0.37) {
    const double h = 1e-4;
    EXPECT_NEAR((c.Phase(t + h) - c.Phase(t - h)) / (2 * h), c.Rate(t), 1e-6);
    EXPECT_GE(c.Rate(t), 238.0 * 0.97 - 1e-9);
    EXPECT_LE(c.Rate(t), 238.0 * 1.03 + 1e-9);
    const double p = c.Phase(t);
    EXPECT_NEAR(c.TimeOfPhase(p), t, 1e-12);
  }
}

TEST(SimulateImu, WhiteNoiseAndBiasWalkMatchTheOptions) {
  const SynthShot shot = BuildDefault(21);
  const ImuSimOptions& o = shot.options.imu;
  const double sigma[2] = {o.AccelSigma(), o.GyroSigma()};
  const double rw[2] = {o.accel_bias_rw, o.gyro_bias_rw};
  for (int s = 0; s < 2; ++s) {
    const auto& x = shot.imu.samples[size_t(s)];
    ASSERT_GT(x.size(), 2000u);
    // White noise: meas - ideal - bias ~ N(0, sigma^2). With N values the
    // sample variance has relative sd sqrt(2 / N) and the mean sd sigma /
    // sqrt(N): 5 sd bounds.
    double sum = 0, sum2 = 0;
    size_t n = 0;
    for (const SimSample& v : x) {
      const Eigen::Vector3d e = v.meas - v.ideal - v.bias;
      sum += e.sum();
      sum2 += e.squaredNorm();
      n += 3;
    }
    EXPECT_LT(std::abs(sum / n), 5 * sigma[s] / std::sqrt(double(n))) << "sensor " << s;
    EXPECT_NEAR(sum2 / n / (sigma[s] * sigma[s]), 1.0, 5 * std::sqrt(2.0 / n)) << "sensor " << s;
    // Bias random walk: increments / (rw sqrt(dt)) ~ N(0, 1).
    double z2 = 0;
    size_t m = 0;
    for (size_t i = 1; i < x.size(); ++i) {
      const double dt = x[i].t - x[i - 1].t;
      ASSERT_GT(dt, 0);
      z2 += ((x[i].bias - x[i - 1].bias) / (rw[s] * std::sqrt(dt))).squaredNorm();
      m += 3;
    }
    EXPECT_NEAR(z2 / m, 1.0, 5 * std::sqrt(2.0 / m)) << "sensor " << s;
    // Sample intervals follow the clock: 238 Hz +- 3%.
    for (size_t i = 1; i < x.size(); ++i) {
      const double dt = x[i].t - x[i - 1].t;
      EXPECT_GT(dt, 1.0 / (238.0 * 1.03) - 1e-9);
      EXPECT_LT(dt, 1.0 / (238.0 * 0.97) + 1e-9);
    }
  }
}

TEST(SimulateImu, RawValuesInvertTheWrittenCalibration) {
  const SynthShot shot = BuildDefault(22);
  const SynthK61& k = shot.k61;
  const double half_lsb_a = 0.5 * k.acc.leftCols<3>().cwiseAbs().rowwise().sum().maxCoeff();
  const double half_lsb_g = 0.5 * 1.01 * k.gyro.leftCols<3>().cwiseAbs().rowwise().sum().maxCoeff();
  for (const SimSample& v : shot.imu.samples[kAccelSensor]) {
    const Eigen::Vector3d r(v.raw[0], v.raw[1], v.raw[2]);
    EXPECT_LE((K61Linear<double>(k.acc, r) - v.meas).lpNorm<Eigen::Infinity>(), half_lsb_a);
  }
  for (const SimSample& v : shot.imu.samples[kGyroSensor]) {
    const Eigen::Vector3d r(v.raw[0], v.raw[1], v.raw[2]);
    EXPECT_LE((K61Gyro<double>(k.gyro, r) - v.meas).lpNorm<Eigen::Infinity>(), half_lsb_g);
  }
  EXPECT_EQ(shot.imu.stats[0].n_clipped + shot.imu.stats[1].n_clipped, 0);
}

TEST(SimulateImu, BurstsAreDeliveredByTheNextPollWithTheirTicks) {
  const SynthShot shot = BuildDefault(23, {7, 100, 101});
  const double T = shot.schedule.interval_s;
  // The lens clock runs -11 ppm against 1 / fps.
  EXPECT_NEAR(T, (1.0 / 24.0) * (1.0 - 11e-6), 1e-15);
  const uint16_t tick0 = shot.schedule.tick0;
  auto ticks = [&](double t) {
    long long v = std::llround(t * 150000.0) + tick0;
    return uint16_t(((v % 65536) + 65536) % 65536);
  };
  int lost = 0;
  for (const SimBurst& b : shot.imu.bursts) {
    const auto& x = shot.imu.samples[size_t(b.sensor)];
    EXPECT_EQ(b.t_last, x[b.first + 7].t);
    EXPECT_EQ(b.ticks, ticks(b.t_last));
    // Poll k delivers what completed in (t_{k-1}, t_k].
    const int k = int(std::ceil(b.t_last / T - 1e-12));
    if (k == 7 || k == 100 || k == 101) {
      EXPECT_EQ(b.poll, -1);
      ++lost;
    } else {
      EXPECT_EQ(b.poll, k);
      EXPECT_GT(b.t_last, (k - 1) * T);
      EXPECT_LE(b.t_last, k * T);
    }
    for (int i = 0; i < 8; ++i) EXPECT_EQ(x[b.first + size_t(i)].poll, b.poll);
  }
  EXPECT_GE(lost, 3);
  // The first poll carries bursts from before time zero.
  EXPECT_LT(shot.imu.samples[0].front().t, 0.0);
  EXPECT_LT(shot.imu.samples[1].front().t, 0.0);
  for (const SimPoll& p : shot.imu.polls) {
    EXPECT_EQ(p.frame, 1001u + uint32_t(p.index));
    EXPECT_EQ(p.seq, uint8_t((shot.schedule.seq0 + p.index) % 256));
    EXPECT_EQ(p.ticks, ticks(p.index * T));
    for (size_t i = 1; i < p.bursts.size(); ++i) {
      EXPECT_LE(shot.imu.bursts[p.bursts[i - 1]].t_last, shot.imu.bursts[p.bursts[i]].t_last);
    }
  }
  // Newest burst age: at most one burst at the slowest rate (ERRATA).
  for (int s = 0; s < 2; ++s) {
    EXPECT_LE(shot.imu.stats[size_t(s)].newest_age_max_s, 8.0 / (238.0 * 0.97));
    EXPECT_EQ(shot.imu.stats[size_t(s)].polls_without_burst, 0);
  }
}

TEST(SimulateImu, DroppedPollBurstsCarryOverToTheNextKeptPoll) {
  SynthOptions o;
  o.seed = 25;
  o.drop_polls = {7, 8};
  o.dropped_bursts_carry_over = true;
  auto shot = BuildSynthShot(o);
  ASSERT_TRUE(shot.ok());
  const double T = shot->schedule.interval_s;
  for (const SimBurst& b : shot->imu.bursts) {
    const int k = int(std::ceil(b.t_last / T - 1e-12));
    EXPECT_EQ(b.poll, (k == 7 || k == 8) ? 9 : k);
  }
  EXPECT_TRUE(shot->imu.polls[7].bursts.empty());
  EXPECT_GE(shot->imu.polls[9].bursts.size(), 6u);  // three polls' worth
}

TEST(EncodeKdiBin, DecoderReaderSeesEveryField) {
  const SynthShot shot = BuildDefault(24, {5, 6});
  const std::vector<uint8_t> bytes = EncodeKdiBin(shot.imu);
  ASSERT_GE(bytes.size(), 8u);
  EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + 8), std::string("KDILOG1\n"));
  auto log = ParseKdiLog(bytes, "kdi.bin");
  ASSERT_TRUE(log.ok()) << log.error();
  EXPECT_FALSE(log->truncated_tail);
  ASSERT_EQ(log->records.size(), shot.imu.polls.size() - 2);
  size_t r = 0;
  size_t expected_size = 8;
  for (const SimPoll& p : shot.imu.polls) {
    if (p.dropped) continue;
    const KdiRecord& rec = log->records[r++];
    EXPECT_EQ(rec.frame, p.frame);
    EXPECT_EQ(rec.seq, p.seq);
    EXPECT_EQ(rec.poll_ticks, p.ticks);
    EXPECT_EQ(rec.mag_raw, p.mag_raw);
    ASSERT_EQ(rec.bursts.size(), p.bursts.size());
    expected_size += 6 + 10 + 51 * p.bursts.size();
    for (size_t i = 0; i < p.bursts.size(); ++i) {
      const SimBurst& b = shot.imu.bursts[p.bursts[i]];
      EXPECT_EQ(rec.bursts[i].sensor, b.sensor);
      EXPECT_EQ(rec.bursts[i].ticks, b.ticks);
      for (int j = 0; j < 8; ++j) {
        EXPECT_EQ(rec.bursts[i].raw[size_t(j)],
                  shot.imu.samples[size_t(b.sensor)][b.first + j].raw);
      }
    }
  }
  EXPECT_EQ(bytes.size(), expected_size);
}

}  // namespace
}  // namespace pt::synth
