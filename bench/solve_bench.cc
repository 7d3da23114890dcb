// The solve, end to end (load + init + bundle adjustment + outlier rounds +
// covariance), on the independent sample shot handheld_48 (48 frames, 2420
// tracks, 89638 observations). Prints wall time per solve and the process'
// peak resident memory (label peak_rss_mb, getrusage ru_maxrss).
// And the synthetic crane_long scenario (~200 tracks a frame) at 500, 1000
// and 2000 frames (issue 5 "Speed": 2000 frames in at most 60 s wall on 2
// cores, peak memory under 2 GB; the growth with shot length should be close
// to linear). Shots of more than 300 frames are solved on keyframes and
// densified (docs/solver.md "Long shots: keyframes"; the label gives the
// stride). Each shot is generated (seed 1, outside the timing) into
// /tmp/pupiltrack_bench_crane_N. Peak RSS is the process' so far: run one size
// per process for a clean memory figure:
//   ./build/bench/bench_solve --benchmark_filter='CraneLong/frames:2000'
//   ./build/bench/bench_solve [--benchmark_repetitions=3]
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <cstdio>
#include <string>

#include "datasets_synth/synth.h"

#include "solver/solve.h"

namespace {

double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // Linux: kilobytes
}

// Solves `shot` once per benchmark iteration; the label says what the solve
// did (a label: a double counter printed garbage with this benchmark build).
void RunSolve(benchmark::State& state, const std::string& shot, const pt::SolveOptions& opt) {
  pt::SolveResult res;
  for (auto _ : state) {
    auto r = pt::SolveShot(shot, opt);
    if (!r.ok()) {
      state.SkipWithError(r.error().c_str());
      return;
    }
    res = std::move(r.value());
  }
  char label[192];
  std::snprintf(label, sizeof(label),
                "observations=%d inliers=%d rms_px=%.4f keyframe_stride=%d keyframes=%d "
                "peak_rss_mb=%.1f",
                res.observations, res.inliers, res.rms_px, res.keyframe_stride,
                res.keyframe_stride > 1 ? res.keyframes : int(res.frames.size()), PeakRssMb());
  state.SetLabel(label);
}

void BM_SolveHandheld48(benchmark::State& state) {
  const std::string shot = std::string(PT_SHARED_DIR) + "/reference/sample_shots/handheld_48";
  pt::SolveOptions opt;
  // ceres_threads 1 is the deterministic default; 2 shows what it costs.
  opt.ceres_threads = int(state.range(0));
  opt.ba.compute_covariance = state.range(1) != 0;
  RunSolve(state, shot, opt);
}
BENCHMARK(BM_SolveHandheld48)
    ->ArgNames({"ceres_threads", "covariance"})
    ->Args({1, 0})
    ->Args({2, 0})
    ->Args({2, 1})
    ->Unit(benchmark::kSecond)
    ->Iterations(1);

void BM_SolveCraneLong(benchmark::State& state) {
  const int frames = int(state.range(0));
  const std::string shot = "/tmp/pupiltrack_bench_crane_" + std::to_string(frames);
  pt::synth::SynthOptions so;
  so.scenario = "crane_long";
  so.frames = frames;
  const pt::Status gen = pt::synth::GenerateSynthShot(so, shot);
  if (!gen.ok()) {
    state.SkipWithError(gen.error().c_str());
    return;
  }
  pt::SolveOptions opt;
  opt.num_threads = 2;
  RunSolve(state, shot, opt);
}
BENCHMARK(BM_SolveCraneLong)
    ->ArgName("frames")
    ->Arg(500)
    ->Arg(1000)
    ->Arg(2000)
    ->Unit(benchmark::kSecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime()
    ->Iterations(1);

}  // namespace
