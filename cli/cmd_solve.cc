// pupiltrack solve SHOT -o OUT: the visual-inertial bundle adjustment.
#include <iomanip>
#include <iostream>
#include <string>

#include "cli/command.h"
#include "solver/outputs.h"
#include "solver/solve.h"

namespace {

struct SolveArgs {
  std::string shot, out;
  bool no_imu = false, no_pupil_shift = false, fixed_focus = false, quiet = false;
  int threads = 2;
  double noise_px = 0;
};

void Setup(CLI::App& app) {
  auto args = std::make_shared<SolveArgs>();
  CLI::App* cmd = app.add_subcommand(
      "solve",
      "Solve a shot's camera motion: Ceres visual-inertial bundle adjustment of\n"
      "tracks.csv through the shot's own non-central, focus-dependent Cooke lens\n"
      "(frames.csv + lens_distortion.bin), with the decoded inertial stream (kdi.bin +\n"
      "lens_k61.bin) preintegrated between frames, gyro/accel biases as random walks and\n"
      "the camera-to-lens-clock offset td estimated (exposure = poll time + td).\n"
      "Initialisation: gyro rotations, then a linear solve of positions, velocities,\n"
      "gravity, accel bias and points; then the full solve, outlier rejection and a\n"
      "re-solve. Writes OUT/camera.csv (T_W_C per solved frame, W gravity-aligned z up,\n"
      "metres, time_s on the lens clock), OUT/points.csv and OUT/report.json (residuals\n"
      "in px, per-frame error and inliers, biases and td with 1-sigma, timings,\n"
      "warnings). Progress on stderr. Exit 1 on an input or solve error.\n"
      "Details: docs/solver.md.");
  cmd->add_option("SHOT", args->shot,
                  "shot folder (shot.json, frames.csv, lens files, kdi.bin, "
                  "tracks.csv)")
      ->required();
  cmd->add_option("-o,--output", args->out, "output folder (created if needed)")->required();
  cmd->add_flag("--no-imu", args->no_imu,
                "no inertial residuals, vision-only bundle adjustment (the gyro still seeds the "
                "initial rotations); output is not gravity-aligned nor metric");
  cmd->add_flag("--no-pupil-shift", args->no_pupil_shift,
                "central camera: ignore the entrance-pupil shift S1 r^2 + S2 r^4");
  cmd->add_flag("--fixed-focus", args->fixed_focus,
                "use the first frame's lens (focus, entrance pupil) for every frame");
  cmd->add_option("--threads", args->threads, "Ceres threads (default 2)")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--noise-px", args->noise_px,
                  "track noise sigma in px per axis (default: estimated from the residuals)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("-q,--quiet", args->quiet, "no progress on stderr");
  cmd->callback([args]() {
    pt::SolveOptions opt;
    opt.use_imu = !args->no_imu;
    opt.pupil_shift = !args->no_pupil_shift;
    opt.fixed_focus = args->fixed_focus;
    opt.num_threads = args->threads;
    opt.noise_px = args->noise_px;
    if (!args->quiet) {
      opt.progress = [](const std::string& m) { std::cerr << "solve: " << m << "\n"; };
    }
    pt::SolverInput input;
    auto res = pt::SolveShot(args->shot, opt, &input);
    if (!res.ok()) pt::cli::Fail("solve", res.error(), 1);
    const auto st = pt::WriteSolveOutputs(args->out, input, res.value(), opt);
    if (!st.ok()) pt::cli::Fail("solve", st.error(), 1);
    const auto& r = res.value();
    int solved = 0;
    for (const auto& f : r.frames) solved += f.solved ? 1 : 0;
    std::cout << std::setprecision(4) << "solved " << solved << "/" << r.frames.size()
              << " frames, " << r.landmarks << " points; reprojection RMS " << r.rms_px
              << " px (inliers " << r.inliers << "/" << r.observations << ")";
    if (opt.use_imu) {
      std::cout << "; td " << r.state.td_s * 1e3 << " +- " << r.td_sigma_s * 1e3 << " ms";
    }
    std::cout << "\nwrote " << args->out << "/camera.csv, points.csv, report.json\n";
    for (const auto& w : r.warnings) std::cerr << "solve: warning: " << w << "\n";
  });
}

}  // namespace

PT_REGISTER_COMMAND(60, Setup);
