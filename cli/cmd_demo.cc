// pupiltrack demo: the main job on a built-in default, end to end. The job
// is pipeline/demo.h's RunDemo; this file parses the options and prints.
//
// 1. Generate the synthetic `handheld` scenario as a real take (what `synth`
//    writes by default, issue 13: 2 s rests before and after the motion, a
//    bump, 5x the datasheet IMU noise, consumer-MEMS turn-on and wandering
//    biases; 156 frames at 24 fps, 0.3 px track noise, 2 % outliers, focus
//    pull; docs/datasets_synth.md) with its truth.
// 2. Solve it exactly as `pupiltrack solve` does (tracks.csv + kdi.bin + lens
//    files; never truth/), writing camera.csv, points.csv, report.json.
// 3. Score the solve against the generator's truth with the eval module
//    (`pupiltrack eval`: yaw + translation alignment) and print the figures
//    against the targets, one row each:
//      label  value  <=|in  bound  ok|NOT MET
//    and the figures that are information, not targets (the rotation RMSE
//    after yaw + translation: its yaw is a gauge and its tilt is set by the
//    accelerometer's horizontal turn-on bias, issue 17), one row each:
//      label  value  (information)
//    (tests/cli/demo_test.cc parses these rows).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>

#include "cli/command.h"
#include "cli/progress.h"
#include "pipeline/demo.h"

namespace pt::cli {
namespace {

struct DemoOptions {
  std::string out = "pupiltrack_demo";
  uint64_t seed = 1;
  bool quiet = false;
  int threads = kDefaultThreads;
};

constexpr double kRadToDeg = 180.0 / M_PI;

// One table row; returns whether the target is met.
bool Row(const char* label, double value, double bound) {
  const bool ok = std::abs(value) <= bound;
  std::printf("  %-50s %12.5g  <=  %-14.5g %s\n", label, value, bound, ok ? "ok" : "NOT MET");
  return ok;
}

void InfoRow(const char* label, double value) {
  std::printf("  %-50s %12.5g  (information)\n", label, value);
}

bool RangeRow(const char* label, double value, double lo, double hi) {
  const bool ok = value >= lo && value <= hi;
  char range[64];
  std::snprintf(range, sizeof range, "%.5g..%.5g", lo, hi);
  std::printf("  %-50s %12.5g  in  %-14s %s\n", label, value, range, ok ? "ok" : "NOT MET");
  return ok;
}

void RunDemo(const DemoOptions& o) {
  pipeline::DemoOptions po;
  po.out = o.out;
  po.seed = o.seed;
  po.threads = o.threads;
  if (!o.quiet) po.progress = StageMessages("solve");
  std::cout << "pupiltrack demo: synthetic handheld real take (seed " << o.seed
            << "), visual-inertial solve, score against the generator's truth\n\n"
            << std::flush;
  po.stage = [](int step, const pipeline::DemoResult& d) {
    if (step == 1) std::cout << "[1/3] generating " << d.shot_dir << "\n";
    if (step == 2) std::cout << "[2/3] solving into " << d.solve_dir << "\n";
    if (step == 3) {
      std::printf("      %d frames, %d observations, %d points, %.1f s wall\n", d.frames,
                  d.solve.observations, d.solve.landmarks, d.solve_wall_s);
      std::cout << "[3/3] scoring against " << d.shot_dir << "/truth (pupiltrack eval)\n\n";
    }
    std::cout << std::flush;
  };
  auto run = pipeline::RunDemo(po);
  if (!run.ok()) Fail("demo", run.error());
  const pipeline::DemoResult& d = *run;
  const SolveResult* res = &d.solve;
  const eval::EvalResult* ev = &d.eval;
  const TrajectoryScore& own_yaw = d.own_yaw;
  const std::string& shot_dir = d.shot_dir;
  const std::string& solve_dir = d.solve_dir;
  const double sigma_px = d.track_noise_px;
  int met = 0, rows = 0;
  std::printf("  %-50s %12s  %-18s %s\n", "figure (target)", "value", "target", "");
  auto count = [&](bool ok) {
    ++rows;
    met += ok ? 1 : 0;
  };
  count(Row("position RMSE (mm)", ev->position_rmse_m * 1e3, 2.0));
  count(Row("rotation RMSE, constant rotation removed (deg)", ev->rotation_shape_rmse_deg, 0.02));
  count(Row("gravity error (deg), 3 reported sigmas", ev->gravity_rmse_deg,
            3.0 * res->uncertainty.tilt_sigma_rad * kRadToDeg));
  if (ev->scale_error) {
    count(Row("scale error (%), 3 reported sigmas", *ev->scale_error * 100.0,
              3.0 * res->uncertainty.scale_sigma_rel * 100.0));
  }
  if (ev->td_error_s) {
    count(Row("time offset error (ms)", *ev->td_error_s * 1e3, 0.5));
    count(Row("time offset error (ms), 3 reported sigmas", *ev->td_error_s * 1e3,
              3.0 * res->uncertainty.td_sigma_s * 1e3));
  }
  char rms_label[80];
  std::snprintf(rms_label, sizeof rms_label, "reprojection RMS (px), track noise %.3g +- 15%%",
                sigma_px);
  count(RangeRow(rms_label, res->rms_px, 0.85 * sigma_px, 1.15 * sigma_px));
  InfoRow("rotation RMSE after yaw + translation (deg)", ev->rotation_rmse_deg);
  InfoRow("rotation RMSE, yaw from the rotations (deg)", own_yaw.rotation_rmse_deg);
  std::printf("\n  targets met: %d/%d\n", met, rows);
  std::cout << "\nShot: " << shot_dir << "; solve: " << solve_dir
            << " (camera.csv, points.csv, report.json, eval.json). Try: pupiltrack eval "
            << shot_dir << " " << solve_dir << "\n";
}

void SetupDemo(CLI::App& app) {
  auto opts = std::make_shared<DemoOptions>();
  auto* sub = pt::cli::AddCommand(
      app, "demo", "The main job on a built-in default: synthetic shot, solve, score",
      "Run the main job on a built-in default: generate a synthetic handheld shot as a\n"
      "real take (156 frames with 2 s rests, a bump, 5x the datasheet IMU noise,\n"
      "consumer-MEMS biases; known truth), solve it with the visual-inertial bundle\n"
      "adjustment, score the solve against the truth (as pupiltrack eval) and print the\n"
      "figures against the accuracy targets. Takes about a minute on 2 cores.");
  auto* output = sub->add_option("-o,--output", opts->out,
                                 "folder for the demo's shot/ and solve/ (created; a previous "
                                 "demo's two are replaced, nothing else in the folder is touched, "
                                 "and a shot/ or solve/ the demo did not write is refused)")
                     ->capture_default_str();
  // --out: the demo's earlier spelling, still accepted; not in --help (every
  // command's output is -o, --output). Both at once is a usage error.
  auto* old_output = sub->add_option("--out", opts->out, "old spelling of --output")->group("");
  sub->add_option("--seed", opts->seed, "Random seed of the generator")->capture_default_str();
  AddThreadsOption(sub, &opts->threads, "for the solve (its outputs are the same at any value)");
  sub->add_flag("-q,--quiet", opts->quiet, "no solve progress on stderr");
  sub->callback([opts, output, old_output] {
    if (output->count() > 0 && old_output->count() > 0) {
      Fail("demo", "--out is the old spelling of -o, --output: give the folder once");
    }
    RunDemo(*opts);
  });
}

}  // namespace

PT_REGISTER_COMMAND(5, SetupDemo);

}  // namespace pt::cli
