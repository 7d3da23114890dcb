// The solve job end to end, as a library (`pupiltrack solve` is a thin
// front end over it; ../shared/DESIGN.md "pipeline"):
//
//   PrepareOutput  OUT usable before any work (solver/outputs.h), and the
//                  run's OutputSet begun: OUT/.pupiltrack_incomplete
//                  written. Every file below is written into that one set
//                  under a temporary name (NAME.partial) and renamed into
//                  place with the others only when the whole run is done,
//                  so a run killed at any stage leaves the previous
//                  complete set, the marker and its .partial files; one
//                  that fails cleanly leaves the previous set alone and
//                  removes its own files and the marker.
//   TrackImages    only when the shot has images/ and no tracks.csv and no
//                  --tracks was given: the tracker's defaults ->
//                  OUT/tracks.csv (tracker/tracker.h)
//   Solve          the solve of those tracks (solver/solve.h SolveShot)
//   and, when TrackImages ran and options.second_pass:
//   WriteFirstPass the first solve -> OUT/first_pass/ (camera.csv,
//                  points.csv, report.json)
//   SecondPass     features re-found with that solve, read back from those
//                  files (tracker/second_pass.h) ->
//                  OUT/tracks_second_pass.csv
//   Solve          again, of those tracks
//   WriteOutputs   OUT/camera.csv, points.csv, report.json and nuke.chan;
//                  nuke.chan from the temporary camera.csv
//                  (exports/nuke_chan.h), so it is what `pupiltrack export`
//                  writes from the solve. Then the other exports
//                  (options.export_formats, exports/export_all.h: nuke.nk,
//                  points.obj, blender_camera.py, stmaps/, opentrackio.jsonl,
//                  report.html) from the same temporary files; when they
//                  fail (or no frame was solved) their files leave the set,
//                  the rest of it stands and a note says why the exports
//                  are missing. Then the whole set is renamed into place.
//
// Each stage is a method of TrackAndSolveController; Run() is the chain.
// Between the passes the solve reads its tracks from the file the stage
// before wrote, and the second pass reads the first solve from its written
// files (under their temporary names): the written files round their
// values (4 decimals for pixels, 10 for metres), and reading them back is
// what makes the second pass and the re-solve see exactly what a user
// re-running them from the files would (`pupiltrack track --second-pass`,
// `pupiltrack solve --tracks`). SolveShot also loads the shot's lens and inertial files again
// for the re-solve (a few milliseconds on a shot of hundreds of frames).
//
// Never reads truth/. Deterministic as the solve is (SolveOptions).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/result.h"
#include "solver/outputs.h"
#include "solver/solve.h"
#include "tracker/second_pass.h"
#include "tracker/tracker.h"

namespace pt::pipeline {

struct TrackAndSolveOptions {
  std::string shot_dir;  // SHOT: shot.json, frames.csv, lens files, kdi.bin, tracks.csv or images/
  std::string out_dir;   // OUT, created if needed
  // The solve's options; solve.tracks_path: the tracks to solve (--tracks;
  // empty: SHOT/tracks.csv, or the shot is tracked when it has none).
  // solve.progress: the solve's progress lines.
  SolveOptions solve;
  // Tracking when the shot has no tracks (the tracker's defaults).
  tracker::TrackOptions track;
  // After a solve of tracks this job tracked: the second tracking pass and
  // the re-solve (false: --single-pass, the first solve is the result).
  bool second_pass = true;
  tracker::SecondPassOptions second_pass_options;
  // Lines for the user, without the newline ("solve: ...", "track:
  // warning: ..."): `note` always (the CLI prints them even with --quiet),
  // `progress` for the first solve's and the second pass's summaries (the
  // CLI leaves it empty with --quiet). Empty functions print nothing.
  std::function<void(const std::string&)> note, progress;
  // Frame progress of the tracking passes (the CLI's FrameProgress).
  tracker::TrackProgressFn track_progress, second_pass_progress;
  // The exports written with the outputs besides nuke.chan (always
  // written): names of exports/export_all.h's table or "all"; empty: none
  // (`solve --no-export`). export_progress: the ST maps' frames.
  std::vector<std::string> export_formats = {"all"};
  std::function<void(int done, int total)> export_progress;
  // With exports_by_default (export_formats not asked for by name): the
  // ST maps are left out, with a warning naming the command that writes
  // them, when their pixels would exceed this many bytes (two float RGBA
  // maps per pair; one pair per frame on a focus pull). 8 GiB is 124 frames
  // of 1920 x 1080 pairs, ~2.2 GB on disk (18 MB a pair, measured): a
  // 300-frame focus pull would write 5.4 GB and take 0.67 s a frame after
  // every solve, which a matchmover re-running the solve does not want by
  // default. Asked for by name (--exports stmaps), they are always written.
  double default_stmaps_budget_bytes = 8.0 * 1024 * 1024 * 1024;
  bool exports_by_default = true;

  // shot_dir and out_dir given, track and second_pass_options valid (their
  // own Check); false with the reason in *why.
  bool Check(std::string* why = nullptr) const;
};

struct TrackAndSolveResult {
  SolverInput input;        // the final solve's input
  SolveResult solve;        // the final solve (its verdict is the job's)
  bool tracked = false;     // TrackImages ran: OUT/tracks.csv
  std::string tracks_path;  // the tracks the final solve read
  std::optional<tracker::TrackingStats> tracking;
  // The second pass, when it ran (OUT/tracks_second_pass.csv, OUT/first_pass/).
  std::optional<tracker::SecondPassStats> second_pass;
  // The export formats written besides nuke.chan (empty: none, see note).
  std::vector<std::string> exports;
  double first_solve_rms_px = 0;  // the first solve's reprojection RMS (px) and points
  int first_solve_points = 0;
};

class TrackAndSolveController {
 public:
  explicit TrackAndSolveController(TrackAndSolveOptions options);

  // The chain (file comment), after options.Check(). Errors name the file;
  // nothing is left in OUT under a final name by a stage that failed
  // (OutputSet).
  Result<TrackAndSolveResult> Run();

 private:
  Status PrepareOutput();
  bool NeedsTracking() const;
  Status TrackImages();
  Status Solve();
  Status WriteFirstPass();
  Status SecondPass();
  Status WriteOutputs();
  // The default's ST maps within default_stmaps_budget_bytes; else false and why.
  bool StMapsWithinBudget(std::string* why) const;

  void Note(const std::string& line) const;
  void Progress(const std::string& line) const;

  // set_->TempPath(name), remembered with the name's final path.
  std::string SetPath(const std::string& name);
  // `line` with every temporary path of SetPath replaced by its final one.
  std::string FinalNames(std::string line) const;

  TrackAndSolveOptions options_;
  TrackAndSolveResult result_;
  // Every file of the run (PrepareOutput; committed by WriteOutputs).
  std::unique_ptr<OutputSet> set_;
  std::vector<std::pair<std::string, std::string>> final_names_;  // temp, final
  std::vector<tracker::TrackObservation> first_pass_;  // TrackImages' observations
};

// TrackAndSolveController(options).Run().
Result<TrackAndSolveResult> TrackAndSolve(const TrackAndSolveOptions& options);

}  // namespace pt::pipeline
