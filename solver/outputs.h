// A solve's output folder (../shared/spec/FORMATS.md "A solve's output folder"):
//   camera.csv  frame,time_s,tx,ty,tz,qw,qx,qy,qz   T_W_C of each SOLVED frame
//               (C: x right, y down, z forward at the entrance pupil; W z up,
//               metric; time_s = poll time + estimated td, lens clock, s, zero
//               at the first poll); qw >= 0.
//   points.csv  point,x,y,z                          solved landmarks (point = track id)
//   report.json residual statistics (px), per-frame error and inliers, biases
//               and td with 1-sigma, scale uncertainty, timings, warnings.
// No NaN or inf is ever written: a non-finite value makes its frame / point
// unsolved (not written), and report values are checked before writing.
#pragma once

#include <string>

#include "core/result.h"
#include "solver/solve.h"

namespace pt {

Status WriteCameraCsv(const std::string& path, const SolverInput& input, const SolveResult& res);
Status WritePointsCsv(const std::string& path, const SolverInput& input, const SolveResult& res);
Status WriteReportJson(const std::string& path, const SolverInput& input, const SolveResult& res,
                       const SolveOptions& options);
// Creates `out_dir` if needed and writes the three files.
Status WriteSolveOutputs(const std::string& out_dir, const SolverInput& input,
                         const SolveResult& res, const SolveOptions& options);

}  // namespace pt
