// Timings of the lie/ primitives used in hot loops (preintegration, residuals).
// Run: ./build/bench/bench_lie
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "ceres/jet.h"
#include "lie/manifold.h"
#include "lie/se3.h"
#include "lie/so3.h"

namespace {

std::vector<Eigen::Vector3d> RandomVectors(int n, double scale) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-scale, scale);
  std::vector<Eigen::Vector3d> v(n);
  for (auto& x : v) x = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return v;
}

void BM_SO3Exp(benchmark::State& state) {
  const auto ws = RandomVectors(1024, 1.5);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(pt::SO3d::exp(ws[i++ & 1023]));
  }
}
BENCHMARK(BM_SO3Exp);

void BM_SO3Log(benchmark::State& state) {
  std::vector<pt::SO3d> Rs;
  for (const auto& w : RandomVectors(1024, 1.5)) Rs.push_back(pt::SO3d::exp(w));
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(Rs[i++ & 1023].log());
  }
}
BENCHMARK(BM_SO3Log);

void BM_SO3Compose(benchmark::State& state) {
  const pt::SO3d A = pt::SO3d::exp(Eigen::Vector3d(0.1, 0.2, 0.3));
  pt::SO3d R;
  for (auto _ : state) {
    R = R * A;
    benchmark::DoNotOptimize(R);
  }
}
BENCHMARK(BM_SO3Compose);

void BM_SO3RightJacobian(benchmark::State& state) {
  const auto ws = RandomVectors(1024, 1.5);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(pt::SO3d::rightJacobian(ws[i++ & 1023]));
  }
}
BENCHMARK(BM_SO3RightJacobian);

void BM_SO3ExpJet6(benchmark::State& state) {
  using J = ceres::Jet<double, 6>;
  const auto ws = RandomVectors(1024, 1.5);
  size_t i = 0;
  for (auto _ : state) {
    const Eigen::Vector3d& w = ws[i++ & 1023];
    const Eigen::Matrix<J, 3, 1> wj(J(w[0], 0), J(w[1], 1), J(w[2], 2));
    benchmark::DoNotOptimize(pt::SO3<J>::exp(wj));
  }
}
BENCHMARK(BM_SO3ExpJet6);

void BM_SE3ExpLog(benchmark::State& state) {
  const auto a = RandomVectors(1024, 1.5);
  const auto b = RandomVectors(1024, 5.0);
  size_t i = 0;
  for (auto _ : state) {
    Eigen::Matrix<double, 6, 1> xi;
    xi << b[i & 1023], a[i & 1023];
    ++i;
    benchmark::DoNotOptimize(pt::SE3d::exp(xi).log());
  }
}
BENCHMARK(BM_SE3ExpLog);

void BM_SE3ManifoldPlus(benchmark::State& state) {
  const pt::SE3Manifold m;
  double x[7] = {0.1, 0.2, 0.3, 0.927, 1, 2, 3};
  const double d[6] = {1e-3, 2e-3, 3e-3, 1e-3, -1e-3, 2e-3};
  double out[7];
  for (auto _ : state) {
    m.Plus(x, d, out);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_SE3ManifoldPlus);

}  // namespace
