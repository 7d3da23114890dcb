// pupiltrack solve SHOT -o OUT: the visual-inertial bundle adjustment. The job
// (track, solve, second pass, re-solve, outputs) is pipeline/track_and_solve.h;
// this file parses the options, prints and maps the verdict to the exit code.
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>

#include "cli/command.h"
#include "cli/progress.h"
#include "exports/export_all.h"
#include "pipeline/track_and_solve.h"
#include "solver/solve.h"

namespace {

struct SolveArgs {
  std::string shot, out, tracks;
  std::string exports;
  bool no_imu = false, no_pupil_shift = false, fixed_focus = false, quiet = false;
  bool no_imu_noise_estimation = false;
  bool single_pass = false;
  bool no_export = false;
  int threads = pt::cli::kDefaultThreads;
  int ceres_threads = 1;
  int keyframe_stride = 0;
  double noise_px = 0;
  double accel_bias_prior = -1, gyro_bias_prior = -1;
};

std::string Num(double v) {
  std::ostringstream m;
  m << v;
  return m.str();
}

// ~170 lines on purpose: the command's help text and one add_option /
// add_flag per option, each with its text and check, then the callback
// that maps them onto the library's options; split up, the option list
// would only be scattered over functions that each run once.
void Setup(CLI::App& app) {
  auto args = std::make_shared<SolveArgs>();
  CLI::App* cmd = pt::cli::AddCommand(
      app, "solve", "Solve a shot's camera motion; the exit code is the verdict",
      "Solve a shot's camera motion: Ceres visual-inertial bundle adjustment of\n"
      "tracks.csv through the shot's own non-central, focus-dependent Cooke lens\n"
      "(frames.csv + lens_distortion.bin), with the decoded inertial stream (kdi.bin +\n"
      "lens_k61.bin) preintegrated between frames, gyro/accel biases as random walks and\n"
      "the camera-to-lens-clock offset td estimated (exposure = poll time + td).\n"
      "Initialisation: gyro rotations, vision structure, inertial alignment of scale,\n"
      "gravity, velocities and accel bias, a joint refinement; then the full solve,\n"
      "outlier rejection and a re-solve. Writes OUT/camera.csv (T_W_C per solved\n"
      "frame, W gravity-aligned z up, metres, time_s on the lens clock), OUT/points.csv,\n"
      "OUT/report.json (residuals in px, per-frame error and inliers, biases and td\n"
      "with 1-sigma, timings, warnings), OUT/nuke.chan and the other exports of\n"
      "pupiltrack export (nuke.nk, points.obj, blender_camera.py, stmaps/; --no-export:\n"
      "nuke.chan alone).\n"
      "Tracks: --tracks FILE, else SHOT/tracks.csv; a shot with images/ but no\n"
      "tracks.csv is tracked first (pupiltrack track's defaults) into OUT/tracks.csv,\n"
      "solved (OUT/first_pass/), tracked a second time with that solve (features that\n"
      "come back re-found where the solved camera predicts them, keeping their ids:\n"
      "OUT/tracks_second_pass.csv; pupiltrack track --second-pass) and solved again\n"
      "into OUT; --single-pass stops after the first solve.\n"
      "Progress on stderr. Exit code: 0 the solve is good; 2 solved but degraded (frames\n"
      "not solved, no parallax, weak scale, an IMU far off its class, ...: the outputs are\n"
      "written, report.json \"verdict\" and the terminal name every reason); 3 failed (most\n"
      "frames unsolved or most tracks disagreeing, residuals of pixels, cameras thrown away:\n"
      "outputs written for inspection only); 1 an input or usage error (nothing solved).\n"
      "Details: docs/solver.md.");
  cmd->add_option("SHOT", args->shot,
                  "shot folder (shot.json, frames.csv, lens files, kdi.bin, "
                  "tracks.csv or images/)")
      ->required();
  cmd->add_option("--tracks", args->tracks,
                  "tracks.csv to solve from (default SHOT/tracks.csv; tracked from SHOT/images/ "
                  "into OUT/tracks.csv when that does not exist)");
  cmd->add_option("-o,--output", args->out, "output folder (created if needed)")->required();
  cmd->add_flag("--no-imu", args->no_imu,
                "no inertial residuals, vision-only bundle adjustment (kdi.bin is not read; "
                "rotations seeded from the tracks); output is not gravity-aligned nor metric; "
                "a shot whose parts share no tracks is solved part by part, never joined: "
                "camera.csv holds the largest, the others are written to OUT/segments/");
  cmd->add_flag("--no-imu-noise-estimation", args->no_imu_noise_estimation,
                "keep the assumed IMU noise densities (MEMS class) instead of estimating "
                "accelerometer and gyro variance factors from the inertial residuals "
                "(report.json \"imu_noise_scale\"; docs/solver.md)");
  cmd->add_flag("--no-pupil-shift", args->no_pupil_shift,
                "central camera: ignore the entrance-pupil shift S1 r^2 + S2 r^4");
  cmd->add_flag("--fixed-focus", args->fixed_focus,
                "use the first frame's lens (focus, entrance pupil) for every frame");
  pt::cli::AddThreadsOption(cmd, &args->threads,
                            "for the solve's parts whose results do not depend on the thread "
                            "count (the covariance's Jacobian, the long-shot densify) and the "
                            "tracking of images/; outputs are the same at any value");
  cmd->add_option("--ceres-threads", args->ceres_threads,
                  "Ceres' own threads (default 1). More is faster but not deterministic: "
                  "Ceres 2.1 sums per-thread partial sums and Schur updates in arrival order, "
                  "so outputs then differ between runs in the last digits, and on weakly "
                  "determined shots by more (docs/solver.md \"Determinism\")")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--noise-px", args->noise_px,
                  "track noise sigma in px per axis (default: estimated from the residuals)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--accel-bias-prior", args->accel_bias_prior,
                  "1-sigma (m/s^2, per axis) of the accelerometer's turn-on bias prior, "
                  "centred on 0 (default " + Num(pt::SolveOptions().model.accel_bias_prior_sigma) +
                      "); on a shot with little rotation against gravity it sets the tilt's "
                      "uncertainty (tilt ~ b_a / 9.81; docs/solver.md)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--gyro-bias-prior", args->gyro_bias_prior,
                  "1-sigma (rad/s, per axis) of the gyro's turn-on bias prior, centred on the "
                  "init's estimate (default " + Num(pt::SolveOptions().model.gyro_bias_prior_sigma) +
                      ")")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--keyframe-stride", args->keyframe_stride,
                  "long shots: solve every N-th frame (plus the last) as a keyframe, then "
                  "densify to all frames (docs/solver.md \"Long shots: keyframes\"); 1: every "
                  "frame; default 0 = automatic (1 up to 300 frames, else the stride at which "
                  "the median track spans 8 keyframes, 2..16)")
      ->check(CLI::Range(0, 1000));
  cmd->add_flag("--single-pass", args->single_pass,
                "when the solve tracks the images itself: no second tracking pass and "
                "re-solve (the first solve is the result)");
  CLI::Option* exports_opt = cmd->add_option("--exports", args->exports,
                  "the exports to write besides nuke.chan, comma-separated names of `pupiltrack "
                  "export --formats` (nk, blender, stmaps, opentrackio, report, all; default: "
                  "all, but per-frame ST maps over 8 GiB of pixels are left out with a warning "
                  "naming the command that writes them; named here, they are always written)");
  cmd->add_flag("--no-export", args->no_export,
                "write no exports besides nuke.chan (no nuke.nk, blender_camera.py, stmaps/, "
                "...: pupiltrack export writes them later)")
      ->excludes(exports_opt);
  cmd->add_flag("-q,--quiet", args->quiet, "no progress on stderr");
  cmd->callback([args]() {
    pt::SolveOptions opt;
    opt.use_imu = !args->no_imu;
    opt.input.pupil_shift = !args->no_pupil_shift;
    opt.input.fixed_focus = args->fixed_focus;
    opt.imu_noise_estimation.enabled = !args->no_imu_noise_estimation;
    opt.num_threads = args->threads;
    opt.ceres_threads = args->ceres_threads;
    opt.model.noise_px = args->noise_px;
    opt.keyframes.stride = args->keyframe_stride;
    if (args->accel_bias_prior > 0) opt.model.accel_bias_prior_sigma = args->accel_bias_prior;
    if (args->gyro_bias_prior > 0) opt.model.gyro_bias_prior_sigma = args->gyro_bias_prior;
    if (!args->quiet) {
      opt.progress = pt::cli::StageMessages("solve");
    }
    opt.input.tracks_path = args->tracks;
    pt::pipeline::TrackAndSolveOptions job;
    job.shot_dir = args->shot;
    job.out_dir = args->out;
    job.solve = opt;
    job.track.threads = args->threads;
    job.second_pass = !args->single_pass;
    job.note = [](const std::string& m) { pt::cli::PrintLine(m); };
    if (!args->quiet) {
      job.progress = job.note;
      job.track_progress = pt::cli::FrameProgress("track");
      job.second_pass_progress = pt::cli::StepProgress("track: second pass");
      job.export_progress = pt::cli::FrameProgress("solve: exports: stmaps");
    }
    if (!args->exports.empty()) {
      job.export_formats = pt::SplitFormatList(args->exports);
      job.exports_by_default = false;
    }
    if (args->no_export) job.export_formats.clear();
    auto run = pt::pipeline::TrackAndSolve(job);
    if (!run.ok()) pt::cli::Fail("solve", run.error(), 1);
    const bool tracked = run->tracked;
    if (run->second_pass) {
      std::cout << "second pass: " << run->second_pass->refound_written
                << " observations re-found, " << run->second_pass->merged_tracks
                << " tracks merged into older ids; first solve RMS " << std::setprecision(4)
                << run->first_solve_rms_px << " px, " << run->first_solve_points << " points\n";
    }
    const auto& r = run->solve;
    int solved = 0;
    for (const auto& f : r.frames) solved += f.solved ? 1 : 0;
    std::cout << std::setprecision(4) << "solved " << solved << "/" << r.frames.size()
              << " frames, " << r.landmarks << " points; reprojection RMS " << r.rms_px
              << " px (inliers " << r.inliers << "/" << r.observations << ")";
    if (opt.use_imu) {
      std::cout << "; td " << r.state.td_s * 1e3 << " +- " << r.uncertainty.td_sigma_s * 1e3 << " ms";
      if (r.verdict.static_camera) std::cout << " (not determined: static camera)";
    }
    std::cout << "\n";
    for (const auto& w : r.warnings) pt::cli::PrintLine("solve: warning: " + w);
    // The verdict (solver/verdict.h) before the "wrote" line; it is the exit code.
    const pt::SolveVerdict& v = r.verdict;
    std::cout << "verdict: " << pt::VerdictName(v.level);
    if (!v.not_determined.empty()) {
      std::cout << " (not determined:";
      for (const auto& n : v.not_determined) std::cout << " " << n;
      std::cout << ")";
    }
    std::cout << "\n";
    for (const auto& reason : v.reasons) {
      std::cout << "  " << pt::VerdictName(reason.level) << ": " << reason.check << ": "
                << reason.message << "\n";
    }
    std::cout << "wrote " << args->out << "/camera.csv, points.csv, report.json, nuke.chan";
    if (!run->exports.empty()) std::cout << ", " << pt::ExportFileList(run->exports);
    if (tracked) std::cout << ", tracks.csv";
    if (run->second_pass) std::cout << ", tracks_second_pass.csv, first_pass/";
    for (const auto& seg : r.segments) {
      if (seg.segment.label != r.segment) std::cout << ", segments/" << seg.segment.label << "/";
    }
    std::cout << std::endl;
    const int code = pt::VerdictExitCode(v.level);
    if (code != 0) std::exit(code);
  });
}

}  // namespace

PT_REGISTER_COMMAND(60, Setup);
