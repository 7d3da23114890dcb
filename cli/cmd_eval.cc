// pupiltrack eval SHOT SOLVE_DIR: score a solve against a synthetic shot's truth.
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include "cli/command.h"
#include "eval/eval.h"

namespace {

struct EvalArgs {
  std::string shot, solve, tracks, output;
  bool vision_only = false, imu = false, quiet = false;
};

void Setup(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = pt::cli::AddCommand(
      app, "eval", "Score a solve against a synthetic shot's truth",
      "Score a solve against a synthetic shot's truth: SOLVE_DIR/camera.csv against\n"
      "SHOT/truth/camera.csv on common frames, after aligning what the solve leaves free\n"
      "(yaw + translation for IMU-aided solves, a similarity for vision-only ones; the mode\n"
      "comes from SOLVE_DIR/report.json options.imu unless a flag says). Position RMSE/max\n"
      "(m), rotation RMSE (deg), gravity (roll/pitch) error, scale error, time-offset error\n"
      "(when report.json has one), per-frame errors; with --tracks, track accuracy against\n"
      "the truth projection (truth/tracks_clean.csv). Writes JSON with -o. docs/eval.md.");
  cmd->add_option("SHOT", args->shot, "synthetic shot folder (with truth/)")->required();
  cmd->add_option("SOLVE_DIR", args->solve, "solve output folder (camera.csv, report.json)")
      ->required();
  cmd->add_option("--tracks", args->tracks, "a tracks.csv to score against the truth projection");
  cmd->add_option("-o,--output", args->output, "write eval.json here");
  auto* v = cmd->add_flag("--vision-only", args->vision_only,
                          "align with a similarity (vision-only solve)");
  cmd->add_flag("--imu", args->imu, "align with yaw + translation (IMU-aided solve)")->excludes(v);
  cmd->add_flag("-q,--quiet", args->quiet, "no summary on stdout");
  cmd->callback([args]() {
    pt::eval::EvalOptions options;
    options.tracks_path = args->tracks;
    if (args->vision_only) options.mode = pt::eval::EvalMode::kVisionOnly;
    if (args->imu) options.mode = pt::eval::EvalMode::kImuAided;
    auto r = pt::eval::EvaluateSolve(args->shot, args->solve, options);
    if (!r.ok()) pt::cli::Fail("eval", r.error(), 1);
    if (!args->output.empty()) {
      std::ofstream out(args->output, std::ios::binary);
      out << pt::eval::EvalJson(*r);
      out.close();
      if (!out) pt::cli::Fail("eval", args->output + ": cannot write", 1);
    }
    if (!args->quiet) std::cout << pt::eval::EvalSummary(*r);
  });
}

}  // namespace

PT_REGISTER_COMMAND(95, Setup);
