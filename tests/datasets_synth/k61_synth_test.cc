// The generator's K61 inverse: round trip through its own forward model and
// through the decoder's (imu/k61.h, an independent implementation of seed 4).
#include "datasets_synth/k61_synth.h"

#include <gtest/gtest.h>

#include <cmath>

#include "imu/k61.h"

namespace pt::synth {
namespace {

SynthK61 TestK61(uint64_t seed) {
  Rng rng(seed);
  return MakeSyntheticK61(K61SynthOptions(), rng).RoundedToFloat32();
}

TEST(SynthK61, DefaultsLookLikeAnS7iLens) {
  const SynthK61 k = TestK61(3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(k.acc(i, i), 1.2e-3, 1.2e-3 * 0.06);
    EXPECT_NEAR(k.gyro(i, i), 3.1e-4, 3.1e-4 * 0.06);
    EXPECT_NEAR(std::abs(k.mag(i, i)), 1.4e-8, 1.4e-8 * 0.06);
  }
  // About +-4 g in int16 (the nominal 1.2e-3 per LSB is +-4.01 g; the
  // per-axis scale spread is 1%, so 5 sigma is 0.95 of it).
  EXPECT_GT(k.acc.leftCols<3>().diagonal().minCoeff() * 32767, 0.95 * 4 * 9.80665);
}

TEST(SynthK61, FloatsAreColumnMajorInFileOrder) {
  const SynthK61 k = TestK61(4);
  const std::vector<float> v = k.ToFloats();
  ASSERT_EQ(v.size(), 45u);
  // Seed 3.2: the first three numbers form the first column.
  EXPECT_EQ(v[0], float(k.acc(0, 0)));
  EXPECT_EQ(v[1], float(k.acc(1, 0)));
  EXPECT_EQ(v[3], float(k.acc(0, 1)));
  EXPECT_EQ(v[9], float(k.acc(0, 3)));
  EXPECT_EQ(v[12], float(k.gyro(0, 0)));
  EXPECT_EQ(v[12 + 3 * 3 + 1], float(k.gyro(1, 3)));  // y row, gx^2 column
  EXPECT_EQ(v[12 + 3 * 6 + 2], float(k.gyro(2, 6)));
  EXPECT_EQ(v[33], float(k.mag(0, 0)));
  EXPECT_EQ(v[44], float(k.mag(2, 3)));
  // The decoder reads the same matrices.
  auto dec = K61Calibration::FromFloats(v, "test");
  ASSERT_TRUE(dec.ok()) << dec.error();
  EXPECT_EQ((dec->acc - k.acc).norm(), 0.0);
  EXPECT_EQ((dec->gyro - k.gyro).norm(), 0.0);
  EXPECT_EQ((dec->mag - k.mag).norm(), 0.0);
}

TEST(SynthK61, GyroInverseRoundTripIncludingSquaredTerms) {
  Rng rng(11);
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    SynthK61 k = TestK61(seed);
    // Make the squared terms large (1e-9 per LSB^2: 1 rad/s at full scale),
    // so that a linear inverse would be wrong by hundreds of LSB.
    k.gyro.middleCols<3>(3) *= 100.0;
    for (int trial = 0; trial < 200; ++trial) {
      // Up to 6 rad/s (about 20000 LSB: inside int16 with the squared terms).
      const Eigen::Vector3d omega(Uniform(rng, -6, 6), Uniform(rng, -6, 6), Uniform(rng, -6, 6));
      Eigen::Vector3d raw;
      int iterations = 0;
      ASSERT_TRUE(InvertGyro(k, omega, &raw, &iterations));
      EXPECT_LE(iterations, 10);
      // Real-valued raw maps back exactly (to double round-off).
      EXPECT_LT((K61Gyro<double>(k.gyro, raw) - omega).norm(), 1e-12);
      // After rounding: within half an LSB per axis through the Jacobian.
      const std::array<int16_t, 3> q = QuantizeRaw(raw);
      const Eigen::Vector3d rq(q[0], q[1], q[2]);
      EXPECT_LE((rq - raw).lpNorm<Eigen::Infinity>(), 0.5);
      const Eigen::Matrix3d J =
          k.gyro.leftCols<3>() + 2.0 * k.gyro.middleCols<3>(3) * raw.asDiagonal();
      const double bound = 0.5 * J.cwiseAbs().rowwise().sum().maxCoeff() * 1.01;
      EXPECT_LE((K61Gyro<double>(k.gyro, rq) - omega).lpNorm<Eigen::Infinity>(), bound);
    }
  }
}

TEST(SynthK61, LinearInverseAndDecoderAgree) {
  Rng rng(12);
  const SynthK61 k = TestK61(7);
  auto dec = K61Calibration::FromFloats(k.ToFloats(), "test");
  ASSERT_TRUE(dec.ok());
  for (int trial = 0; trial < 500; ++trial) {
    // Inside the full scales (+-38 m/s^2, +-10 rad/s, +-4.5e-4 T).
    auto U3 = [&](double r) {
      return Eigen::Vector3d(Uniform(rng, -r, r), Uniform(rng, -r, r), Uniform(rng, -r, r));
    };
    const Eigen::Vector3d a = U3(35.0), w = U3(6.0), b = U3(1e-4);
    int clipped = 0;
    const auto ra = QuantizeRaw(InvertAccel(k, a), &clipped);
    Eigen::Vector3d gr;
    ASSERT_TRUE(InvertGyro(k, w, &gr));
    const auto rg = QuantizeRaw(gr, &clipped);
    const auto rb = QuantizeRaw(InvertMag(k, b), &clipped);
    ASSERT_EQ(clipped, 0);
    // The decoder's calibration of our raw values: the value within half an
    // LSB (per axis, summed over the row of the matrix).
    const double lsb_a = 0.5 * k.acc.leftCols<3>().cwiseAbs().rowwise().sum().maxCoeff();
    const double lsb_g = 0.5 * k.gyro.leftCols<3>().cwiseAbs().rowwise().sum().maxCoeff() * 1.01;
    const double lsb_b = 0.5 * k.mag.leftCols<3>().cwiseAbs().rowwise().sum().maxCoeff();
    EXPECT_LE((dec->Accel(ra) - a).lpNorm<Eigen::Infinity>(), lsb_a);
    EXPECT_LE((dec->Gyro(rg) - w).lpNorm<Eigen::Infinity>(), lsb_g);
    EXPECT_LE((dec->Mag(rb) - b).lpNorm<Eigen::Infinity>(), lsb_b);
  }
}

TEST(SynthK61, QuantizeClipsAndCounts) {
  int clipped = 0;
  const auto r = QuantizeRaw(Eigen::Vector3d(40000.0, -40000.0, 12.4), &clipped);
  EXPECT_EQ(r[0], 32767);
  EXPECT_EQ(r[1], -32768);
  EXPECT_EQ(r[2], 12);
  EXPECT_EQ(clipped, 2);
  const auto e = QuantizeRaw(Eigen::Vector3d(32767.4, -32768.4, -0.6), &clipped);
  EXPECT_EQ(e[0], 32767);
  EXPECT_EQ(e[1], -32768);
  EXPECT_EQ(e[2], -1);
  EXPECT_EQ(clipped, 2);
}

}  // namespace
}  // namespace pt::synth
