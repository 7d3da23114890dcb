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

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "ceres/ceres.h"
#include "ceres/rotation.h"
#include "datasets_synth/synth.h"
#include "eval/bal.h"
#include "solver/solve.h"
#include "solver/state.h"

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
                        const pt::SolveOptions& opt, pt::SolveResult* res, double* wall_s,
                        pt::SolverInput* input = nullptr) {
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    auto r = pt::SolveShot(shot, opt, input);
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
double g_bal_us_per_obs_iter = 0;  // the minimizer's time over its iterations
int g_bal_iterations = 0;
std::string g_bal_error;

void MeasureBal() {
  if (g_bal_us_per_obs > 0 || !g_bal_error.empty()) return;
  auto b =
      pt::eval::LoadBal(std::string(PT_SHARED_DIR) + "/reference/data/bal/problem-49-7776-pre.txt");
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
  g_bal_iterations = int(summary.iterations.size()) - 1;
  g_bal_us_per_obs_iter =
      summary.minimizer_time_in_seconds * 1e6 / std::max(1, g_bal_iterations) / double(b->no);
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
  char label[160];
  std::snprintf(label, sizeof(label),
                "observations=31843 us_per_obs=%.1f iterations=%d us_per_obs_iter=%.2f",
                g_bal_us_per_obs, g_bal_iterations, g_bal_us_per_obs_iter);
  state.SetLabel(label);
}
BENCHMARK(BM_BalReference)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

// The engine on the shot's own observation graph: a plain Ceres bundle
// adjustment with the solve's frames as 6-parameter pinhole cameras
// (angle-axis and translation of T_C_W, the frame's focal length fixed;
// PinholeReprojection), its solved points, and its inlier observations re-made
// as exact projections plus 0.3 px noise, started 1 cm / 1 mrad off, solved
// 10 Levenberg-Marquardt iterations with SolveBal's set-up (SPARSE_SCHUR,
// points first) on `threads` threads. The BAL problem's tracks are 4
// observations long, a shot's tens to hundreds: the Schur complement's cost
// grows with the square of a track's length, so the per-observation
// yardstick of the BAL problem says little about a shot's; this one has the
// shot's own sparsity. Returns the wall microseconds per observation and
// iteration (the minimizer's time over its iterations).
struct PinholeReprojection {
  double u, v, f;
  template <typename T>
  bool operator()(const T* cam, const T* X, T* r) const {
    T P[3];
    ceres::AngleAxisRotatePoint(cam, X, P);
    for (int i = 0; i < 3; ++i) P[i] += cam[3 + i];
    r[0] = T(f) * P[0] / P[2] - T(u);
    r[1] = T(f) * P[1] / P[2] - T(v);
    return true;
  }
};

double SameGraphEngineUsPerObsIter(const pt::SolverInput& in, const pt::SolveResult& res,
                                   int threads, int* nobs) {
  const pt::SolveState& st = res.state;
  const int nf = int(in.frames.size());
  std::vector<std::array<double, 6>> cams(nf);
  std::vector<double> f(nf, 0);
  for (int k = 0; k < nf; ++k) {
    if (!st.frame_valid[k]) continue;
    const pt::SE3d T_C_W = pt::CameraPose(in, st, k).inverse();
    const Eigen::Vector3d aa = T_C_W.so3().log();
    for (int i = 0; i < 3; ++i) {
      cams[k][i] = aa[i];
      cams[k][3 + i] = T_C_W.translation()[i];
    }
    f[k] = in.cameras[k].f_px();
  }
  std::vector<std::array<double, 3>> pts(st.points.size());
  for (size_t j = 0; j < pts.size(); ++j) {
    for (int i = 0; i < 3; ++i) pts[j][i] = st.points[j][i];
  }
  std::mt19937 rng(1);
  std::normal_distribution<double> px(0.0, 0.3), cm(0.0, 0.01), mrad(0.0, 1e-3);
  ceres::Problem problem;
  *nobs = 0;
  for (size_t i = 0; i < in.observations.size(); ++i) {
    const pt::Observation& o = in.observations[i];
    const int k = o.frame_index, j = o.landmark_index;
    if (!res.inlier[i] || !st.frame_valid[k] || !st.point_valid[j]) continue;
    double P[3];
    ceres::AngleAxisRotatePoint(cams[k].data(), pts[j].data(), P);
    for (int a = 0; a < 3; ++a) P[a] += cams[k][3 + a];
    if (!(P[2] > 1e-2)) continue;
    const double u = f[k] * P[0] / P[2] + px(rng), v = f[k] * P[1] / P[2] + px(rng);
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PinholeReprojection, 2, 6, 3>(
                                 new PinholeReprojection{u, v, f[k]}),
                             nullptr, cams[k].data(), pts[j].data());
    ++*nobs;
  }
  if (*nobs == 0) return 0;
  for (auto& c : cams) {
    for (int a = 0; a < 3; ++a) c[a] += mrad(rng), c[3 + a] += cm(rng);
  }
  for (auto& p : pts) {
    for (int a = 0; a < 3; ++a) p[a] += cm(rng);
  }
  ceres::Solver::Options opt;
  opt.linear_solver_type = ceres::SPARSE_SCHUR;
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (auto& p : pts) {
    if (problem.HasParameterBlock(p.data())) ordering->AddElementToGroup(p.data(), 0);
  }
  for (auto& c : cams) {
    if (problem.HasParameterBlock(c.data())) ordering->AddElementToGroup(c.data(), 1);
  }
  // The gauge: the first camera held (the scale stays to the damping, as
  // in BAL).
  for (auto& c : cams) {
    if (problem.HasParameterBlock(c.data())) {
      problem.SetParameterBlockConstant(c.data());
      break;
    }
  }
  opt.linear_solver_ordering = ordering;
  opt.num_threads = threads;
  opt.max_num_iterations = 10;
  opt.function_tolerance = 1e-15;
  opt.gradient_tolerance = 1e-20;
  opt.parameter_tolerance = 1e-15;
  ceres::Solver::Summary summary;
  ceres::Solve(opt, &problem, &summary);
  const double iters = std::max<size_t>(1, summary.iterations.size() - 1);
  return summary.minimizer_time_in_seconds * 1e6 / iters / double(*nobs);
}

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
  pt::SolverInput input;
  double wall = 0;
  if (!SolveEachIteration(state, shot, opt, &res, &wall, &input)) return;
  const double obs = std::max(1, res.observations);
  auto ratio = [&](double seconds) { return seconds * 1e6 / obs / g_bal_us_per_obs; };
  std::string label;
  char buf[200];
  std::snprintf(buf, sizeof(buf), "frames=%zu observations=%d us_per_obs=%.1f ratio=%.1f |",
                res.frames.size(), res.observations, wall * 1e6 / obs, ratio(wall));
  label += buf;
  double ba_s = 0;
  for (const auto& t : res.timings) {
    if (t.stage == "total") continue;
    if (t.stage == "bundle_adjustment" || t.stage == "outliers_and_resolve") ba_s += t.seconds;
    std::snprintf(buf, sizeof(buf), " %s %.2fs=%.2f", t.stage.c_str(), t.seconds, ratio(t.seconds));
    label += buf;
  }
  // Per iteration of the bundle adjustments (their stages' time over the
  // Ceres iterations of all of them) against the engine on the same graph.
  int graph_obs = 0;
  const double engine = SameGraphEngineUsPerObsIter(input, res, opt.ceres_threads, &graph_obs);
  const double ours = ba_s * 1e6 / std::max(1, res.ceres_iterations) / obs;
  std::snprintf(buf, sizeof(buf),
                " | ba_iterations=%d us_per_obs_iter=%.2f same_graph_engine_us_per_obs_iter=%.2f "
                "(%d obs, %d thread) iter_ratio=%.2f",
                res.ceres_iterations, ours, engine, graph_obs, opt.ceres_threads,
                engine > 0 ? ours / engine : 0.0);
  label += buf;
  std::snprintf(buf, sizeof(buf), " | peak_rss_mb=%.1f", PeakRssMb());
  label += buf;
  state.SetLabel(label);
}
BENCHMARK_CAPTURE(BM_SolveScenario, handheld, std::string("handheld"))
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_SolveScenario, dolly, std::string("dolly"))
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_SolveScenario, focus_pull, std::string("focus_pull"))
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_SolveScenario, nodal_pan, std::string("nodal_pan"))
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_SolveScenario, low_texture, std::string("low_texture"))
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace
