// The two-clock kernel is compiled twice (baseline ISA and AVX2 + FMA, chosen
// at run time; imu/preintegration.cc). Both builds do the same operations in
// the same order except for the fused multiply-adds of the AVX2 one, so every
// output must agree to rounding: a reordered or missing term, a lane mix-up
// or a branch taken differently in either build is O(1e-3) relative or
// more. (Agreement with the dense reference of the scheme is
// preintegration_reference_test.cc, on whichever build the CPU selects.)
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "imu/preintegration.h"
#include "tests/imu/preintegration_test_util.h"

namespace pt {
namespace {

using Eigen::Vector3d;

// Relative agreement |a - b| <= 1e-13 |b|: one FMA changes a result by at
// most half an ulp (1.1e-16 relative); a window's outputs are sums of a few
// hundred such terms of like sign and scale (no cancellation beyond the
// covariance mapping's), so 1e-13 is ~1000 ulps of margin.
template <typename M>
void ExpectClose(const M& a, const M& b, const char* what) {
  EXPECT_LE((a - b).norm(), 1e-13 * b.norm()) << what << "\navx2\n" << a << "\nportable\n" << b;
}

void ExpectSame(const PreintegratedImu& x, const PreintegratedImu& y) {
  EXPECT_EQ(x.num_steps, y.num_steps);
  ExpectClose(x.dR.matrix(), y.dR.matrix(), "dR");
  ExpectClose(x.dv, y.dv, "dv");
  ExpectClose(x.dp, y.dp, "dp");
  ExpectClose(x.dR_dbg, y.dR_dbg, "dR_dbg");
  ExpectClose(x.dv_dba, y.dv_dba, "dv_dba");
  ExpectClose(x.dv_dbg, y.dv_dbg, "dv_dbg");
  ExpectClose(x.dp_dba, y.dp_dba, "dp_dba");
  ExpectClose(x.dp_dbg, y.dp_dbg, "dp_dbg");
  // Per 3x3 block: the blocks differ in scale by up to ~1e6 (rad vs m).
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const Eigen::Matrix3d a = x.cov.block<3, 3>(3 * i, 3 * j);
      const Eigen::Matrix3d b = y.cov.block<3, 3>(3 * i, 3 * j);
      const double scale = std::sqrt(y.cov.block<3, 3>(3 * i, 3 * i).norm() *
                                     y.cov.block<3, 3>(3 * j, 3 * j).norm());
      EXPECT_LE((a - b).norm(), 1e-13 * scale) << "cov block " << i << j;
    }
  }
  // The td derivatives are differences of nearly equal terms (e.g.
  // dp_dtd = dv - a0 dt - w0 x dp is O(dt^2) while its terms are O(dt)):
  // relative to the size of the terms.
  const double s_theta = y.gyro1.norm() + y.gyro0.norm();
  const double s_v = y.accel1.norm() + y.accel0.norm() + y.gyro0.norm() * y.dv.norm();
  const double s_p = y.dv.norm() + y.accel0.norm() * y.dt_s + y.gyro0.norm() * y.dp.norm();
  EXPECT_LE((x.dtheta_dtd - y.dtheta_dtd).norm(), 1e-13 * s_theta) << "dtheta_dtd";
  EXPECT_LE((x.dv_dtd - y.dv_dtd).norm(), 1e-13 * s_v) << "dv_dtd";
  EXPECT_LE((x.dp_dtd - y.dp_dtd).norm(), 1e-13 * s_p) << "dp_dtd";
}

// Random-walk readings on two jittered clocks; gyro_scale sets |w dt| so that
// every branch of the flow coefficients is reached.
test::TwoClockStreams RandomStreams(double hz, double gyro_scale, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01;
  std::uniform_real_distribution<double> jitter(0.8, 1.2);
  test::TwoClockStreams s;
  auto fill = [&](std::vector<ImuSample>* out, double offset_s, double scale, const Vector3d& mean) {
    Vector3d x = mean;
    for (double t = offset_s; t < 2.0; t += jitter(rng) / hz) {
      x += scale * 0.1 * Vector3d(n01(rng), n01(rng), n01(rng));
      out->push_back({static_cast<int64_t>(std::llround(t * 1e9)), x});
    }
  };
  fill(&s.accel, 0.0, 1.0, Vector3d(0.3, -0.2, 9.8));
  fill(&s.gyro, 0.37 / hz, gyro_scale, Vector3d(0.2, 0.1, -0.3) * gyro_scale);
  return s;
}

TEST(PreintegrationKernel, Avx2AndPortableBuildsAgreeToRounding) {
  if (!internal::PreintegrationAvx2KernelAvailable()) {
    GTEST_SKIP() << "no AVX2 + FMA on this CPU: only the portable kernel runs";
  }
  ImuNoiseParams noise;
  noise.accel_noise_density = Vector3d(2e-3, 3e-3, 1.5e-3);
  noise.gyro_noise_density = Vector3d(2e-4, 1e-4, 3e-4);
  noise.integration_variance = 1e-8;
  ImuBias b;
  b.accel = Vector3d(0.05, -0.02, 0.03);
  b.gyro = Vector3d(0.002, 0.001, -0.003);
  // 238 Hz at ~0.5 rad/s (small-angle series), at ~30 rad/s (7-term series)
  // and 10 Hz at ~30 rad/s (closed forms).
  struct Case {
    double hz, gyro_scale;
  };
  int windows = 0;
  for (const Case& c : {Case{238.0, 1.0}, Case{238.0, 60.0}, Case{10.0, 60.0}}) {
    const auto s = RandomStreams(c.hz, c.gyro_scale, 7);
    for (const auto& [t0, t1] : std::vector<std::pair<int64_t, int64_t>>{
             {301'234'567, 342'901'234},
             {s.accel[3].t_ns, s.gyro[12].t_ns},
             {301'234'567, 1'302'345'678},
             {s.gyro[5].t_ns + 1000, s.gyro[5].t_ns + 2000},
             {500'000'000, 500'000'000}}) {
      for (bool cov : {true, false}) {
        SCOPED_TRACE(testing::Message() << c.hz << " Hz, scale " << c.gyro_scale << ", window "
                                        << t0 << " " << t1 << (cov ? " cov" : " no cov"));
        internal::ForcePortablePreintegrationKernel(false);
        const PreintegratedImu x = PreintegrateTwoClock(s.accel, s.gyro, t0, t1, b, noise, cov);
        internal::ForcePortablePreintegrationKernel(true);
        const PreintegratedImu y = PreintegrateTwoClock(s.accel, s.gyro, t0, t1, b, noise, cov);
        internal::ForcePortablePreintegrationKernel(false);
        ExpectSame(x, y);
        windows += x.num_steps > 0 ? 1 : 0;
      }
    }
  }
  EXPECT_EQ(windows, 3 * 4 * 2);  // all but the empty windows integrate
}

}  // namespace
}  // namespace pt
