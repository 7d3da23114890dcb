// The solve, end to end (load + init + bundle adjustment + outlier rounds +
// covariance), on the independent sample shot handheld_48 (48 frames, 2420
// tracks, 89638 observations). Prints wall time per solve and the process'
// peak resident memory (label peak_rss_mb, getrusage ru_maxrss).
//   ./build/bench/bench_solve [--benchmark_repetitions=3]
// crane_long-sized synthetic problems (500 / 1000 / 2000 frames) are to be
// added once the synthetic generator writes tracks (issue 5, "Speed").
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <cstdio>

#include "solver/solve.h"

namespace {

double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // Linux: kilobytes
}

void BM_SolveHandheld48(benchmark::State& state) {
  const std::string shot = std::string(PT_SHARED_DIR) + "/reference/sample_shots/handheld_48";
  pt::SolveOptions opt;
  opt.num_threads = int(state.range(0));
  opt.compute_covariance = state.range(1) != 0;
  double rms = 0;
  int inliers = 0;
  for (auto _ : state) {
    auto r = pt::SolveShot(shot, opt);
    if (!r.ok()) {
      state.SkipWithError(r.error().c_str());
      return;
    }
    rms = r->rms_px;
    inliers = r->inliers;
  }
  // As a label (a double counter printed garbage with this benchmark build).
  char label[96];
  std::snprintf(label, sizeof(label), "rms_px=%.4f inliers=%d peak_rss_mb=%.1f", rms, inliers,
                PeakRssMb());
  state.SetLabel(label);
}
BENCHMARK(BM_SolveHandheld48)
    ->ArgNames({"threads", "covariance"})
    ->Args({1, 0})
    ->Args({2, 0})
    ->Args({2, 1})
    ->Unit(benchmark::kSecond)
    ->Iterations(1);

}  // namespace
