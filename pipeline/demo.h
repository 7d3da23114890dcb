// `pupiltrack demo`'s job as a library (issue 14: job logic lives in the
// libraries, the command only parses options and prints; cli/cmd_demo.cc
// prints the table of DemoResult against the targets).
//
// 1. The output folder (PrepareDemoFolder): OUT/shot and OUT/solve, OUT
//    marked with kDemoMarker; a later run replaces those two folders only
//    where the marker says a demo wrote them. Nothing else in OUT is touched,
//    and a shot/ or solve/ the demo did not write is refused, never removed
//    (issue 15: `demo -o DIR` used to remove DIR with everything in it).
// 2. Generate the synthetic `handheld` scenario as a real take (what `synth`
//    writes by default, issue 13) with its truth, into OUT/shot.
// 3. Solve it exactly as `pupiltrack solve` does (tracks.csv + kdi.bin + lens
//    files; never truth/) into OUT/solve: camera.csv, points.csv,
//    report.json, nuke.chan.
// 4. Score the solve against the generator's truth (eval's EvaluateSolve,
//    yaw + translation, and the rotations' shape, a constant rotation
//    removed; written to OUT/solve/eval.json) and the rotation with the yaw
//    taken from the rotations themselves (what is left is the tilt).
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "core/result.h"
#include "eval/align.h"
#include "eval/eval.h"
#include "solver/solve.h"

namespace pt::pipeline {

constexpr const char* kDemoMarker = ".pupiltrack_demo";

struct DemoResult;

struct DemoOptions {
  std::string out = "pupiltrack_demo";
  uint64_t seed = 1;
  int threads = 2;  // the solve's worker threads (its outputs are the same at any value)
  // The solve's progress lines (null: none).
  std::function<void(const std::string&)> progress;
  // Called before each step (1 generating, 2 solving, 3 scoring) with the
  // result so far (the folders; before step 3 also the solve).
  std::function<void(int step, const DemoResult& so_far)> stage;
};

struct DemoResult {
  std::string shot_dir, solve_dir;
  int frames = 0;
  double solve_wall_s = 0;
  double track_noise_px = 0;  // the generator's track noise (per axis)
  SolveResult solve;
  eval::EvalResult eval;
  // The rotation with the yaw taken from the rotations themselves
  // (kYawTranslation, positions ignored): what is left is the tilt. (The
  // rotations' shape is eval's rotation_shape_rmse_deg.)
  TrajectoryScore own_yaw;
};

// Step 1 alone (the folder's rules above).
Status PrepareDemoFolder(const std::string& out);

// Steps 1-4.
Result<DemoResult> RunDemo(const DemoOptions& options);

}  // namespace pt::pipeline
