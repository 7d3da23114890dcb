// IMU error options beyond the default white noise (imu_sim.h), all off by
// default: consumer-MEMS turn-on biases.
#include <gtest/gtest.h>

#include <cmath>

#include "datasets_synth/synth.h"

namespace pt::synth {
namespace {

// Sample variance of the turn-on biases (every axis) over `seeds` shots, per sensor.
std::array<double, 2> TurnOnBiasVariance(bool consumer, int seeds, int* n_values) {
  std::array<double, 2> v{0, 0};
  *n_values = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    SynthOptions o;
    o.seed = uint64_t(seed);
    o.frames = 2;
    if (consumer) o.imu.UseConsumerTurnOnBiases();
    auto shot = BuildSynthShot(o);
    if (!shot.ok()) throw std::runtime_error(shot.error());
    for (int s = 0; s < 2; ++s) v[size_t(s)] += shot->imu.stats[size_t(s)].bias_initial.squaredNorm();
    *n_values += 3;
  }
  for (double& x : v) x /= *n_values;
  return v;
}

// The drawn turn-on biases have the sigma of the option: with N zero-mean
// Gaussian values the mean square has relative sd sqrt(2 / N); 5 sd bounds.
// The default stays at 0.02 m/s^2 and 0.002 rad/s (other tests rely on it).
TEST(ImuErrors, ConsumerTurnOnBiasesHaveTheirSigmaAndTheDefaultIsUnchanged) {
  int n = 0;
  const std::array<double, 2> c = TurnOnBiasVariance(true, 200, &n);
  const double tol = 5 * std::sqrt(2.0 / n);
  std::printf("consumer turn-on bias rms over %d values: accel %.4f m/s^2, gyro %.4f rad/s\n", n,
              std::sqrt(c[0]), std::sqrt(c[1]));
  EXPECT_NEAR(c[0] / std::pow(ImuSimOptions::kConsumerAccelBias0Sigma, 2), 1.0, tol);
  EXPECT_NEAR(c[1] / std::pow(ImuSimOptions::kConsumerGyroBias0Sigma, 2), 1.0, tol);
  const std::array<double, 2> d = TurnOnBiasVariance(false, 200, &n);
  const ImuSimOptions def;
  EXPECT_EQ(def.accel_bias0_sigma, 0.02);
  EXPECT_EQ(def.gyro_bias0_sigma, 0.002);
  EXPECT_NEAR(d[0] / std::pow(0.02, 2), 1.0, tol);
  EXPECT_NEAR(d[1] / std::pow(0.002, 2), 1.0, tol);
}

}  // namespace
}  // namespace pt::synth
