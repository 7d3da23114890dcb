// The first synthetic regression: the seed's section 6 test sequence
// (datasets_synth scenario cooke_example) written by the generator, decoded by
// the real decoder (imu/decode.h), checked against what the seed says the
// signals must show: the accelerometer points along the expected B-frame up
// vector in every rest, the gyro integrates to -90 deg about the FP z, x and y
// axes, and the decoded sample times match the true ones within a few ticks
// of the 150 kHz clock.
//
// Tolerances come from the generator's noise model (datasets_synth/imu_sim.h
// defaults: white noise density, bias random walk, turn-on bias sigma) and the
// number of samples involved; "5 sigma" bounds throughout.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/frames.h"
#include "datasets_synth/synth.h"
#include "imu/decode.h"
#include "lie/so3.h"

namespace pt {
namespace {

namespace fs = std::filesystem;

// Seed section 6, as the scenario lays it out (datasets_synth/scenarios.h):
// rests of 2 s around rotations of 1.5 s, 12.5 s at 24 fps.
const double kRest[4][2] = {{0.0, 2.0}, {3.5, 5.5}, {7.0, 9.0}, {10.5, 12.5}};
const double kRotation[3][2] = {{2.0, 3.5}, {5.5, 7.0}, {9.0, 10.5}};
// FP axis pointing up in each rest, and the FP axis of each -90 deg rotation.
const Eigen::Vector3d kUpFP[4] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                  Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX()};
const Eigen::Vector3d kAxisFP[3] = {Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(),
                                    Eigen::Vector3d::UnitY()};

class CookeExample : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    options_ = new synth::SynthOptions();
    options_->scenario = "cooke_example";
    options_->seed = 6;
    dir_ = new std::string((fs::path(PT_BINARY_DIR) / "synth_test_tmp" / "imu_cooke").string());
    fs::remove_all(*dir_);
    auto shot = synth::BuildSynthShot(*options_);
    ASSERT_TRUE(shot.ok()) << shot.error();
    shot_ = new synth::SynthShot(std::move(shot).value());
    const Status st = synth::WriteSynthShot(*dir_, *shot_);
    ASSERT_TRUE(st.ok()) << st.error();
    auto imu = DecodeShotImu(*dir_);
    ASSERT_TRUE(imu.ok()) << imu.error();
    imu_ = new DecodedImu(std::move(imu).value());
  }
  static void TearDownTestSuite() {
    delete imu_;
    delete shot_;
    delete options_;
    delete dir_;
  }

  // True samples of a sensor that reach kdi.bin, in time order.
  static std::vector<const synth::SimSample*> Delivered(int sensor) {
    std::vector<const synth::SimSample*> out;
    for (const auto& s : shot_->imu.samples[size_t(sensor)])
      if (s.poll >= 0) out.push_back(&s);
    return out;
  }
  // Mean true bias of a sensor over [t0, t1].
  static Eigen::Vector3d MeanBias(int sensor, double t0, double t1) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int n = 0;
    for (const auto& s : shot_->imu.samples[size_t(sensor)]) {
      if (s.t >= t0 && s.t <= t1) {
        sum += s.bias;
        ++n;
      }
    }
    return sum / std::max(n, 1);
  }

  static synth::SynthOptions* options_;
  static std::string* dir_;
  static synth::SynthShot* shot_;
  static DecodedImu* imu_;
};
synth::SynthOptions* CookeExample::options_ = nullptr;
std::string* CookeExample::dir_ = nullptr;
synth::SynthShot* CookeExample::shot_ = nullptr;
DecodedImu* CookeExample::imu_ = nullptr;

TEST_F(CookeExample, DecodesCleanly) {
  const DecodeReport& r = imu_->report;
  EXPECT_EQ(r.polls, 300u);
  EXPECT_EQ(r.first_frame, 1001u);
  EXPECT_EQ(r.dropped_polls, 0);
  EXPECT_EQ(r.age_check_failures, 0);
  EXPECT_EQ(r.burst_gaps.size(), 0u);
  EXPECT_EQ(imu_->accel.size(), Delivered(0).size());
  EXPECT_EQ(imu_->gyro.size(), Delivered(1).size());
  // The lens clock drift the generator applied (-11 ppm), measured over
  // 12.5 s of 150 kHz ticks (one tick in 12.5 s is 0.5 ppm).
  EXPECT_NEAR(r.clock_drift_ppm, options_->clock_drift_ppm, 1.0);
}

TEST_F(CookeExample, AccelerometerPointsUpInEveryRest) {
  const double g = kGravity;
  const synth::ImuSimOptions& o = options_->imu;
  const double sigma = o.AccelSigma();
  const double half_lsb = 0.5 * shot_->k61.acc.leftCols<3>().cwiseAbs().rowwise().sum().maxCoeff();
  for (int i = 0; i < 4; ++i) {
    // Away from the rotations (their profile starts and ends smoothly).
    const double t0 = kRest[i][0] + 0.2, t1 = kRest[i][1] - 0.2;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int n = 0;
    for (const ImuSample& s : imu_->accel) {
      const double t = NsToSeconds(s.t_ns);
      if (t >= t0 && t <= t1) {
        sum += s.value;
        ++n;
      }
    }
    ASSERT_GT(n, 300) << "rest " << i;
    const Eigen::Vector3d mean = sum / n;
    const Eigen::Vector3d up_B = R_FP_B().transpose() * kUpFP[i];
    // (a) Without knowing the bias: the direction within the turn-on bias
    // (5 sigma per axis, as a vector sqrt(3) of it) and the noise.
    const double bias_bound = 5 * o.accel_bias0_sigma * std::sqrt(3.0);
    const double angle = std::acos(std::clamp(mean.normalized().dot(up_B), -1.0, 1.0));
    EXPECT_LT(angle, std::asin(bias_bound / g) + 5 * sigma / std::sqrt(n) / g) << "rest " << i;
    // (b) With the generator's true bias removed: what is left is white noise
    // (5 sigma / sqrt(n) per axis) and ADC rounding (< half an LSB).
    const Eigen::Vector3d err = mean - MeanBias(0, t0, t1) - g * up_B;
    EXPECT_LT(err.lpNorm<Eigen::Infinity>(), 5 * sigma / std::sqrt(n) + half_lsb)
        << "rest " << i << ": " << err.transpose();
    std::printf("rest %d: %d samples, angle %.2e rad, bias-free error %.2e m/s^2 (bound %.2e)\n", i,
                n, angle, err.lpNorm<Eigen::Infinity>(), 5 * sigma / std::sqrt(n) + half_lsb);
  }
}

// Integrates the decoded gyro over [t0, t1]: R = prod Exp(w_mid dt), the
// midpoint of consecutive samples (bias removed if given).
SO3d IntegrateGyro(const std::vector<ImuSample>& gyro, double t0, double t1,
                   const Eigen::Vector3d& bias) {
  SO3d R;
  for (size_t k = 1; k < gyro.size(); ++k) {
    const double ta = NsToSeconds(gyro[k - 1].t_ns), tb = NsToSeconds(gyro[k].t_ns);
    if (ta < t0 || tb > t1) continue;
    const Eigen::Vector3d w = 0.5 * (gyro[k - 1].value + gyro[k].value) - bias;
    R = R * SO3d::exp(w * (tb - ta));
  }
  return R;
}

TEST_F(CookeExample, GyroIntegratesToMinus90DegAboutEachFPAxis) {
  const synth::ImuSimOptions& o = options_->imu;
  for (int i = 0; i < 3; ++i) {
    // From mid-rest to mid-rest, so the whole rotation is inside.
    const double t0 = kRotation[i][0] - 0.5, t1 = kRotation[i][1] + 0.5;
    const double T = t1 - t0;
    const Eigen::Vector3d axis_B = R_FP_B().transpose() * kAxisFP[i];
    const SO3d expected = SO3d::exp(axis_B * (-M_PI / 2));
    // Angle random walk over T: density sqrt(T) per axis.
    const double noise = 5 * o.gyro_noise_density * std::sqrt(T) * std::sqrt(3.0);
    // (a) Without the bias: turn-on bias (5 sigma per axis) times T, plus noise.
    const SO3d raw = IntegrateGyro(imu_->gyro, t0, t1, Eigen::Vector3d::Zero());
    const double err_raw = (expected.inverse() * raw).log().norm();
    EXPECT_LT(err_raw, 5 * o.gyro_bias0_sigma * std::sqrt(3.0) * T + noise) << "rotation " << i;
    // (b) True bias removed: noise, bias drift over T (rw T^1.5), ADC
    // rounding (uniform, +-0.5 LSB per sample: 0.29 LSB sqrt(n) dt) and the
    // midpoint rule (~ dt^2 th''' T / 12, < 1e-5 rad here).
    const SO3d corrected = IntegrateGyro(imu_->gyro, t0, t1, MeanBias(1, t0, t1));
    const double lsb = shot_->k61.gyro.leftCols<3>().cwiseAbs().rowwise().sum().maxCoeff();
    const double n = T * 238.0;
    const double bound = noise + 5 * o.gyro_bias_rw * std::pow(T, 1.5) * std::sqrt(3.0) +
                         5 * 0.29 * lsb * std::sqrt(n) / 238.0 + 1e-5;
    const double err = (expected.inverse() * corrected).log().norm();
    EXPECT_LT(err, bound) << "rotation " << i;
    std::printf("rotation %d: error %.2e rad without bias (bound %.2e), %.2e with (bound %.2e)\n",
                i, err_raw, 5 * o.gyro_bias0_sigma * std::sqrt(3.0) * T + noise, err, bound);
    // And the sign and axis: -90 deg, not +90 (which would be pi away).
    EXPECT_NEAR((raw.log()).dot(axis_B), -M_PI / 2, 0.05) << "rotation " << i;
  }
}

TEST_F(CookeExample, DecodedSampleTimesMatchTheTrueTimes) {
  // Error budget (seed 5.3: linear interpolation between burst ends). The
  // clock's rate r(t) changes by at most |r'| <= r0 variation 2 pi f_max
  // (imu_sim.h), so the sample time t(p) as a function of the sample phase p
  // has |t''| = |r'| / r^3 <= c. A chord over one burst (8 samples) misses
  // t(p) by <= c 8^2 / 8; extrapolating the first burst back by up to 7
  // samples along its neighbour's chord misses by <= c 7 (7 + 8) / 2. Burst
  // timestamps are rounded to one tick (half a tick each end, amplified by
  // 1 + 7/8 when extrapolating), decoded times to 1 ns.
  const synth::ImuSimOptions& o = options_->imu;
  const double tick = 1.0 / 150000.0;
  const double r_min = o.rate_nominal_hz * (1 - o.rate_variation);
  const double dr_max = o.rate_nominal_hz * o.rate_variation * 2 * M_PI * o.rate_max_freq_hz;
  const double c = dr_max / std::pow(r_min, 3);
  const double interior_bound = c * 64 / 8 + 0.5 * tick + 1e-9;
  const double first_bound = c * 7 * 15 / 2 + (0.5 + 0.5 * 15.0 / 8) * tick + 1e-9;
  // "Within a few ticks of the 150 kHz clock."
  ASSERT_LT(interior_bound, 2 * tick);
  ASSERT_LT(first_bound, 6 * tick);
  for (int s = 0; s < 2; ++s) {
    const std::vector<const synth::SimSample*> truth = Delivered(s);
    const std::vector<ImuSample>& dec = s == 0 ? imu_->accel : imu_->gyro;
    ASSERT_EQ(dec.size(), truth.size());
    double worst_first = 0, worst = 0;
    for (size_t k = 0; k < dec.size(); ++k) {
      const double e = std::abs(NsToSeconds(dec[k].t_ns) - truth[k]->t);
      double& w = k < 8 ? worst_first : worst;
      w = std::max(w, e);
    }
    std::printf(
        "sensor %d: worst time error %.2f ticks (bound %.2f), first burst %.2f (bound %.2f)\n", s,
        worst / tick, interior_bound / tick, worst_first / tick, first_bound / tick);
    EXPECT_LT(worst, interior_bound) << "sensor " << s;
    EXPECT_LT(worst_first, first_bound) << "sensor " << s;
    // First samples were taken before the first poll (time zero).
    EXPECT_LT(dec.front().t_ns, 0);
  }
  // Poll times: exact ticks.
  ASSERT_EQ(imu_->polls.size(), shot_->imu.polls.size());
  for (size_t k = 0; k < imu_->polls.size(); ++k) {
    EXPECT_LT(std::abs(NsToSeconds(imu_->polls[k].t_ns) - shot_->imu.polls[k].t),
              0.5 * tick + 1e-9);
  }
}

TEST_F(CookeExample, DecodedValuesEqualMeasurementsWithinAdcRounding) {
  const auto half = [](const auto& M) {
    return 0.5 * 1.01 * M.template leftCols<3>().cwiseAbs().rowwise().sum().maxCoeff();
  };
  for (int s = 0; s < 2; ++s) {
    const std::vector<const synth::SimSample*> truth = Delivered(s);
    const std::vector<ImuSample>& dec = s == 0 ? imu_->accel : imu_->gyro;
    ASSERT_EQ(dec.size(), truth.size());
    const double bound = s == 0 ? half(shot_->k61.acc) : half(shot_->k61.gyro);
    for (size_t k = 0; k < dec.size(); ++k) {
      EXPECT_LE((dec[k].value - truth[k]->meas).lpNorm<Eigen::Infinity>(), bound);
    }
  }
  ASSERT_EQ(imu_->mag.size(), shot_->imu.polls.size());
  for (size_t k = 0; k < imu_->mag.size(); ++k) {
    EXPECT_LE((imu_->mag[k].value - shot_->imu.polls[k].mag_meas).lpNorm<Eigen::Infinity>(),
              half(shot_->k61.mag));
  }
}

}  // namespace
}  // namespace pt
