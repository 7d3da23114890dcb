// IMU preintegration speed. "per_sample" = time per input sample (accel and
// gyro samples both counted; the two-clock mode makes about one step per
// sample). Target: < 100 ns per sample with covariance (the two-clock mode;
// it runs the vector kernel of imu/preintegration.cc, AVX2 + FMA when the
// CPU has them). On the shared machine use the median of repetitions:
//
//   build-*/bench/bench_preintegration --benchmark_filter=TwoClock
//       --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "imu/preintegration.h"

namespace {

using Eigen::Vector3d;

// Two independent ~238 Hz clocks over `seconds`, smooth motion plus noise.
struct Streams {
  std::vector<pt::ImuSample> accel, gyro;
};
Streams MakeStreams(double seconds) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n01;
  Streams s;
  auto fill = [&](std::vector<pt::ImuSample>* out, double hz, double phase, bool accel) {
    for (double t = phase; t < seconds; t += (1.0 + 0.02 * std::sin(t)) / hz) {
      const Vector3d v = accel ? Vector3d(0.3 * std::sin(2 * t), 0.2 * std::cos(3 * t), 9.8)
                               : Vector3d(0.5 * std::sin(t), 0.3 * std::cos(2 * t), 0.2);
      out->push_back({static_cast<int64_t>(std::llround(t * 1e9)),
                      v + Vector3d(n01(rng), n01(rng), n01(rng)) * 1e-2});
    }
  };
  fill(&s.accel, 238.0, 0.0, true);
  fill(&s.gyro, 236.3, 0.0017, false);
  return s;
}

// Consecutive windows of `window_ns` over 10 s.
void TwoClockWindows(benchmark::State& state, int64_t window_ns, bool covariance) {
  const Streams s = MakeStreams(10.0);
  const int64_t t_begin = 10'000'000, t_end = 9'990'000'000;
  const pt::ImuNoiseParams noise;
  const pt::ImuBias bias;
  int64_t samples = 0;
  for (auto _ : state) {
    for (int64_t t0 = t_begin; t0 + window_ns <= t_end; t0 += window_ns) {
      pt::PreintegratedImu p =
          pt::PreintegrateTwoClock(s.accel, s.gyro, t0, t0 + window_ns, bias, noise, covariance);
      benchmark::DoNotOptimize(p);
    }
  }
  // Samples consumed per iteration: those inside [t_begin, t_end].
  for (const auto* v : {&s.accel, &s.gyro}) {
    for (const auto& x : *v) samples += (x.t_ns >= t_begin && x.t_ns < t_end) ? 1 : 0;
  }
  state.counters["per_sample"] = benchmark::Counter(
      double(samples), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_TwoClock_FrameWindows_Cov(benchmark::State& st) { TwoClockWindows(st, 41'666'667, true); }
void BM_TwoClock_FrameWindows_NoCov(benchmark::State& st) {
  TwoClockWindows(st, 41'666'667, false);
}
void BM_TwoClock_1sWindows_Cov(benchmark::State& st) { TwoClockWindows(st, 1'000'000'000, true); }
void BM_TwoClock_1sWindows_NoCov(benchmark::State& st) {
  TwoClockWindows(st, 1'000'000'000, false);
}
BENCHMARK(BM_TwoClock_FrameWindows_Cov)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TwoClock_FrameWindows_NoCov)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TwoClock_1sWindows_Cov)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TwoClock_1sWindows_NoCov)->Unit(benchmark::kMillisecond);

// Constant-sample mode, one step per (accel, gyro) pair, 1000 steps.
void ConstantSteps(benchmark::State& state, pt::StepScheme scheme) {
  const Vector3d a(0.1, 0.2, 9.7), w(0.3, -0.2, 0.5);
  for (auto _ : state) {
    pt::ImuPreintegrator pre(pt::ImuBias(), pt::ImuNoiseParams(), scheme);
    for (int k = 0; k < 1000; ++k) pre.IntegrateConstant(a, w, 0.004);
    pt::PreintegratedImu p = pre.Get();
    benchmark::DoNotOptimize(p);
  }
  state.counters["per_step"] = benchmark::Counter(
      1000.0, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
void BM_Constant_Exact(benchmark::State& st) { ConstantSteps(st, pt::StepScheme::kExact); }
void BM_Constant_Euler(benchmark::State& st) { ConstantSteps(st, pt::StepScheme::kEuler); }
BENCHMARK(BM_Constant_Exact)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Constant_Euler)->Unit(benchmark::kMicrosecond);

}  // namespace
