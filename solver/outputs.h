// A solve's output folder (../shared/spec/FORMATS.md "A solve's output folder"):
//   camera.csv  frame,time_s,tx,ty,tz,qw,qx,qy,qz   T_W_C of each SOLVED frame
//               (C: x right, y down, z forward at the entrance pupil; W z up,
//               metric; time_s = poll time + estimated td, lens clock, s, zero
//               at the first poll); qw >= 0.
//   points.csv  point,x,y,z                          solved landmarks (point = track id)
//   report.json residual statistics (px) and their histogram, per-frame error
//               and inliers, the IMU chi-square per window, biases
//               and td with 1-sigma, scale uncertainty, timings, warnings.
// No NaN or inf is ever written: a non-finite value makes its frame / point
// unsolved (not written), and report values are checked before writing.
#pragma once

#include <string>
#include <vector>

#include "core/result.h"
#include "solver/solve.h"

namespace pt {

// Writes `text` to `path` (binary); errors name the file.
Status WriteText(const std::string& path, const std::string& text);

Status WriteCameraCsv(const std::string& path, const SolverInput& input, const SolveResult& res);
Status WritePointsCsv(const std::string& path, const SolverInput& input, const SolveResult& res);
Status WriteReportJson(const std::string& path, const SolverInput& input, const SolveResult& res,
                       const SolveOptions& options);
// A set of output files written under temporary names and renamed when all
// are complete (issue 15): TempPath(name) = DIR/name.partial, the name
// registered; Commit() writes DIR/.pupiltrack_incomplete (listing the set),
// renames every file to its name and removes the marker. A run killed while
// writing leaves the previous complete set untouched; one killed while
// renaming leaves the marker. An uncommitted set removes its own .partial
// files when destroyed; nothing else in DIR is ever touched. A name may have
// folders ("stmaps/undistort.exr"): TempPath creates the ones missing, and an
// uncommitted set removes those it created when they are empty again.
// Begin() writes the marker at the start of a run that writes a set over
// a long time (the images path: tracks, first pass, second pass, solve,
// exports): a run killed at any point then leaves the marker naming the
// .partial files beside the previous complete set; a run that fails
// cleanly removes its .partial files and the marker it wrote. Mark() and
// DiscardSince(mark) drop the files registered after a mark (an optional
// part of the set that failed, e.g. the exports) without touching the rest.
class OutputSet {
 public:
  explicit OutputSet(std::string dir) : dir_(std::move(dir)) {}
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  ~OutputSet();
  std::string TempPath(const std::string& name);
  Status Begin();
  size_t Mark() const { return names_.size(); }
  void DiscardSince(size_t mark);
  Status Commit();
  static constexpr const char* kIncompleteMarker = ".pupiltrack_incomplete";

 private:
  std::string dir_;
  std::vector<std::string> names_;
  std::vector<std::string> created_dirs_;  // by TempPath, in creation order
  bool committed_ = false;
  bool began_ = false;  // Begin() wrote the marker
};

// Checks that `out_dir` is usable before any work: creates it if needed;
// fails (naming it) when it is a file or cannot be created.
Status PrepareOutputFolder(const std::string& out_dir);

// The three files into `set` (temporary names; the caller commits), named
// prefix + "camera.csv" etc. ("first_pass/": in that folder of the set).
Status WriteSolveOutputsTo(OutputSet* set, const SolverInput& input, const SolveResult& res,
                           const SolveOptions& options, const std::string& prefix = "");
// Creates `out_dir` if needed and writes the three files as one OutputSet.
Status WriteSolveOutputs(const std::string& out_dir, const SolverInput& input,
                         const SolveResult& res, const SolveOptions& options);

}  // namespace pt
