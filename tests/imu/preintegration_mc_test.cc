// Two-clock covariance against Monte Carlo, with the sample-noise model of
// imu/preintegration.h: sample n of each sensor carries independent noise
// N(0, diag(sigma^2) / h_n), h_n = (t_{n+1} - t_{n-1}) / 2.
//
// Statistic: with C = L L^T the propagated covariance and z = L^-1 e the
// whitened errors of N runs, S = (1/N) sum z z^T must be I up to sampling
// noise. For Gaussian z (n = 9):
//   |S - I|_F^2 ~ (2/N) chi^2_45 (45 = distinct entries), and
//   tr(S) ~ chi^2_{9N} / N, so tr(S)/9 - 1 has std sqrt(2/(9N)),
//   S_ii - 1 has std sqrt(2/N).
// Bounds at a false-alarm probability ~1e-5 each (chi^2 quantile by
// Wilson-Hilferty; 4.4 sigma for the normal ones).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>
#include <random>

#include "imu/preintegration.h"
#include "tests/imu/preintegration_test_util.h"

namespace pt {
namespace {

using Eigen::Vector3d;

double SpacingOf(const std::vector<ImuSample>& s, size_t n) {
  const size_t last = s.size() - 1;
  const int64_t lo = s[n == 0 ? 0 : n - 1].t_ns, hi = s[n == last ? last : n + 1].t_ns;
  const int count = (n == 0 ? 0 : 1) + (n == last ? 0 : 1);
  return NsToSeconds(hi - lo) / count;
}

void AddNoise(const Vector3d& density, std::mt19937_64* rng, std::vector<ImuSample>* s) {
  std::normal_distribution<double> n01;
  std::vector<double> h(s->size());
  for (size_t n = 0; n < s->size(); ++n) h[n] = SpacingOf(*s, n);
  for (size_t n = 0; n < s->size(); ++n) {
    for (int i = 0; i < 3; ++i) (*s)[n].value[i] += density[i] / std::sqrt(h[n]) * n01(*rng);
  }
}

// Samples within [t0 - margin, t1 + margin] (margin keeps the bracketing
// samples interior, so their spacing is two-sided as in a long stream).
std::vector<ImuSample> Cut(const std::vector<ImuSample>& s, int64_t t0, int64_t t1) {
  std::vector<ImuSample> out;
  for (const auto& x : s) {
    if (x.t_ns >= t0 - 20'000'000 && x.t_ns <= t1 + 20'000'000) out.push_back(x);
  }
  return out;
}

struct McResult {
  double frob, trace_dev, max_diag_dev, scaled_trace_dev;
  double frob_bound, trace_bound, diag_bound;
};

McResult RunMonteCarlo(int64_t t0, int64_t t1, int N, uint64_t seed) {
  const test::AnalyticTrajectory traj;
  const auto streams = test::MakeTwoClockStreams(traj, 0.0, 1.6);
  const auto accel = Cut(streams.accel, t0, t1), gyro = Cut(streams.gyro, t0, t1);
  const ImuNoiseParams noise;  // MEMS defaults
  const PreintegratedImu p0 = PreintegrateTwoClock(accel, gyro, t0, t1, ImuBias(), noise);
  const Eigen::LLT<Matrix9d> llt(p0.cov);
  EXPECT_EQ(llt.info(), Eigen::Success);
  const Matrix9d Linv = llt.matrixL().solve(Matrix9d::Identity());
  std::mt19937_64 rng(seed);
  Matrix9d S = Matrix9d::Zero();
  for (int m = 0; m < N; ++m) {
    auto a = accel, g = gyro;
    AddNoise(noise.accel_noise_density, &rng, &a);
    AddNoise(noise.gyro_noise_density, &rng, &g);
    const PreintegratedImu p = PreintegrateTwoClock(a, g, t0, t1, ImuBias(), noise, false);
    Eigen::Matrix<double, 9, 1> e;
    e << (p0.dR.inverse() * p.dR).log(), p.dv - p0.dv, p.dp - p0.dp;
    const Eigen::Matrix<double, 9, 1> z = Linv * e;
    S += z * z.transpose();
  }
  S /= N;
  McResult r;
  r.frob = (S - Matrix9d::Identity()).norm();
  r.trace_dev = std::abs(S.trace() / 9 - 1);
  r.max_diag_dev = (S.diagonal().array() - 1).abs().maxCoeff();
  // The same statistic had the model been 5% too large (S scaled by 1/1.05).
  r.scaled_trace_dev = std::abs(S.trace() / 1.05 / 9 - 1);
  // chi^2_45 quantile at 1 - 1e-5 (Wilson-Hilferty, z = 4.26).
  const double k = 45, zq = 4.26;
  const double q = k * std::pow(1 - 2 / (9 * k) + zq * std::sqrt(2 / (9 * k)), 3);
  r.frob_bound = std::sqrt(2 * q / N);
  r.trace_bound = 4.4 * std::sqrt(2.0 / (9 * N));
  r.diag_bound = 4.4 * std::sqrt(2.0 / N);
  std::printf(
      "window %.4f s, N %d: |S-I|_F %.4f (bound %.4f), |trS/9-1| %.4f (bound %.4f), "
      "max|S_ii-1| %.4f (bound %.4f); model x1.05 -> trace dev %.4f\n",
      NsToSeconds(t1 - t0), N, r.frob, r.frob_bound, r.trace_dev, r.trace_bound, r.max_diag_dev,
      r.diag_bound, r.scaled_trace_dev);
  return r;
}

void ExpectConsistent(const McResult& r) {
  EXPECT_LT(r.frob, r.frob_bound);
  EXPECT_LT(r.trace_dev, r.trace_bound);
  EXPECT_LT(r.max_diag_dev, r.diag_bound);
  // Power: a model 5% off (about what treating each step's noise as
  // independent, sigma^2 / dt, costs on a frame window of ~10 samples per
  // sensor) would be detected.
  EXPECT_GT(r.scaled_trace_dev, r.trace_bound);
}

TEST(TwoClockCovariance, FrameWindowMatchesMonteCarlo) {
  // One 24 fps frame interval, bounds between samples.
  const int64_t t0 = 600'000'000 + 777'777;
  ExpectConsistent(RunMonteCarlo(t0, t0 + 41'666'667, 20000, 7));
}

TEST(TwoClockCovariance, HalfSecondWindowMatchesMonteCarlo) {
  const int64_t t0 = 400'000'000 + 1'111'111;
  ExpectConsistent(RunMonteCarlo(t0, t0 + 500'000'000, 4000, 8));
}

}  // namespace
}  // namespace pt
