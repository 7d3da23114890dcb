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
//
// The engine's yardstick (issue 17): BM_BalReference solves the shared BAL
// problem (problem-49-7776-pre.txt, 31,843 observations; plain Ceres,
// autodiff Snavely model, SPARSE_SCHUR, LM to convergence, 2 threads:
// eval/bal.h) and reports its wall time per observation; BM_SolveScenario
// solves each synthetic scenario at its test size (the ideal take, seed 1,
// the scenario's default frames, as in docs/scenario_table.md; generated once
// into /tmp/pupiltrack_bench_<scenario>) with the default options
// (num_threads 2) and reports its wall time per observation and the ratio to
// the BAL figure of the same run, whole and per stage (report.json's
// timings: load, init, bundle_adjustment, outliers_and_resolve, ...):
//   ./build/bench/bench_solve --benchmark_filter='Bal|Scenario'
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include "datasets_synth/synth.h"
#include "eval/bal.h"

#include "solver/solve.h"

namespace {

double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // Linux: kilobytes
}

// Generates `so` into `shot` (kept when `reuse` and already there); false
// with the benchmark skipped when the generator fails.
bool GenerateShot(benchmark::State& state, const pt::synth::SynthOptions& so,
                  const std::string& shot, bool reuse) {
  if (reuse && std::filesystem::exists(shot + "/truth/params.json")) return true;
  const pt::Status gen = pt::synth::GenerateSynthShot(so, shot);
  if (!gen.ok()) state.SkipWithError(gen.error().c_str());
  return gen.ok();
}

// Solves `shot` once per benchmark iteration into *res, *wall_s the last
// iteration's wall time; false with the benchmark skipped on an error.
bool SolveEachIteration(benchmark::State& state, const std::string& shot,
                        const pt::SolveOptions& opt, pt::SolveResult* res, double* wall_s) {
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    auto r = pt::SolveShot(shot, opt);
    *wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!r.ok()) {
      state.SkipWithError(r.error().c_str());
      return false;
    }
    *res = std::move(r.value());
  }
  return true;
}

// Solves `shot` once per benchmark iteration; the label says what the solve
// did (a label: a double counter printed garbage with this benchmark build).
void RunSolve(benchmark::State& state, const std::string& shot, const pt::SolveOptions& opt) {
  pt::SolveResult res;
  double wall = 0;
  if (!SolveEachIteration(state, shot, opt, &res, &wall)) return;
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
  if (!GenerateShot(state, so, shot, /*reuse=*/false)) return;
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

// Wall microseconds per observation of the plain Ceres BAL solve; measured
// once per process (by BM_BalReference, or on first use).
double g_bal_us_per_obs = 0;
std::string g_bal_error;

void MeasureBal() {
  if (g_bal_us_per_obs > 0 || !g_bal_error.empty()) return;
  auto b = pt::eval::LoadBal(std::string(PT_SHARED_DIR) +
                             "/reference/data/bal/problem-49-7776-pre.txt");
  if (!b.ok()) {
    g_bal_error = b.error();
    return;
  }
  double initial = 0;
  ceres::Solver::Summary summary;
  const auto t0 = std::chrono::steady_clock::now();
  pt::eval::SolveBal(&b.value(), pt::eval::BalSolveOptions(), &initial, &summary);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  g_bal_us_per_obs = s * 1e6 / double(b->no);
}

void BM_BalReference(benchmark::State& state) {
  for (auto _ : state) {
    g_bal_us_per_obs = 0;
    MeasureBal();
  }
  if (!g_bal_error.empty()) {
    state.SkipWithError(g_bal_error.c_str());
    return;
  }
  char label[96];
  std::snprintf(label, sizeof(label), "observations=31843 us_per_obs=%.1f", g_bal_us_per_obs);
  state.SetLabel(label);
}
BENCHMARK(BM_BalReference)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

void BM_SolveScenario(benchmark::State& state, const std::string& scenario) {
  MeasureBal();
  if (!g_bal_error.empty()) {
    state.SkipWithError(g_bal_error.c_str());
    return;
  }
  const std::string shot = "/tmp/pupiltrack_bench_" + scenario;
  pt::synth::SynthOptions so;  // the member defaults: the ideal take, seed 1
  so.scenario = scenario;
  if (!GenerateShot(state, so, shot, /*reuse=*/true)) return;
  pt::SolveOptions opt;
  opt.num_threads = 2;
  pt::SolveResult res;
  double wall = 0;
  if (!SolveEachIteration(state, shot, opt, &res, &wall)) return;
  const double obs = std::max(1, res.observations);
  auto ratio = [&](double seconds) { return seconds * 1e6 / obs / g_bal_us_per_obs; };
  std::string label;
  char buf[160];
  std::snprintf(buf, sizeof(buf), "frames=%zu observations=%d us_per_obs=%.1f ratio=%.1f |",
                res.frames.size(), res.observations, wall * 1e6 / obs, ratio(wall));
  label += buf;
  for (const auto& t : res.timings) {
    if (t.stage == "total") continue;
    std::snprintf(buf, sizeof(buf), " %s %.2fs=%.2f", t.stage.c_str(), t.seconds,
                  ratio(t.seconds));
    label += buf;
  }
  std::snprintf(buf, sizeof(buf), " | peak_rss_mb=%.1f", PeakRssMb());
  label += buf;
  state.SetLabel(label);
}
BENCHMARK_CAPTURE(BM_SolveScenario, handheld, std::string("handheld"))
    ->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);
BENCHMARK_CAPTURE(BM_SolveScenario, dolly, std::string("dolly"))
    ->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);
BENCHMARK_CAPTURE(BM_SolveScenario, focus_pull, std::string("focus_pull"))
    ->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);
BENCHMARK_CAPTURE(BM_SolveScenario, nodal_pan, std::string("nodal_pan"))
    ->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);
BENCHMARK_CAPTURE(BM_SolveScenario, low_texture, std::string("low_texture"))
    ->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace
