// TrackAndSolveController (track_and_solve.h).
#include "pipeline/track_and_solve.h"

#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <sstream>
#include <utility>

#include "core/shot.h"
#include "exports/export_all.h"
#include "exports/nuke_chan.h"
#include "exports/stmap_sequence.h"
#include "lensmodel/shot_lens.h"
#include "solver/outputs.h"

namespace pt::pipeline {

namespace fs = std::filesystem;

bool TrackAndSolveOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (shot_dir.empty()) return fail("track and solve: no shot folder");
  if (out_dir.empty()) return fail("track and solve: no output folder");
  std::string w;
  if (!track.Check(&w)) return fail("track options: " + w);
  if (!second_pass_options.Check(&w)) return fail(w);
  return true;
}

TrackAndSolveController::TrackAndSolveController(TrackAndSolveOptions options)
    : options_(std::move(options)) {}

void TrackAndSolveController::Note(const std::string& line) const {
  if (options_.note) options_.note(line);
}

void TrackAndSolveController::Progress(const std::string& line) const {
  if (options_.progress) options_.progress(line);
}

Status TrackAndSolveController::PrepareOutput() {
  // The output folder before any work (issue 15), then the run's one set
  // with its marker: every file the run writes is in it (file comment).
  const Status st = PrepareOutputFolder(options_.out_dir);
  if (!st.ok()) return st;
  set_ = std::make_unique<OutputSet>(options_.out_dir);
  return set_->Begin();
}

std::string TrackAndSolveController::SetPath(const std::string& name) {
  const std::string temp = set_->TempPath(name);
  final_names_.emplace_back(temp, (fs::path(options_.out_dir) / name).string());
  return temp;
}

std::string TrackAndSolveController::FinalNames(std::string line) const {
  for (const auto& [temp, final_name] : final_names_) {
    for (size_t at = line.find(temp); at != std::string::npos;
         at = line.find(temp, at + final_name.size())) {
      line.replace(at, temp.size(), final_name);
    }
  }
  return line;
}

bool TrackAndSolveController::NeedsTracking() const {
  return options_.solve.input.tracks_path.empty() &&
         !fs::exists(ShotPath(options_.shot_dir, "tracks.csv")) &&
         fs::is_directory(ShotPath(options_.shot_dir, "images"));
}

Status TrackAndSolveController::TrackImages() {
  // No tracks yet: track the images first, with the tracker's defaults.
  options_.solve.input.tracks_path = SetPath("tracks.csv");
  Note("solve: " + ShotPath(options_.shot_dir, "tracks.csv") + " not found: tracking " +
       ShotPath(options_.shot_dir, "images") + " into " + FinalNames(options_.solve.input.tracks_path));
  auto tr = tracker::TrackShot(options_.shot_dir, options_.track, options_.track_progress);
  if (!tr.ok()) return Status::Fail(tr.error());
  for (const auto& w : tr->warnings) Note("track: warning: " + w);
  const Status ts = tracker::WriteTracksCsv(options_.solve.input.tracks_path, tr->observations);
  if (!ts.ok()) return ts;
  Note("solve: tracked " + std::to_string(tr->stats.tracks) + " tracks, " +
       std::to_string(tr->stats.observations) + " observations");
  result_.tracked = true;
  result_.tracking = tr->stats;
  first_pass_ = std::move(tr->observations);
  return Status::Ok();
}

Status TrackAndSolveController::Solve() {
  result_.input = SolverInput();
  auto res = SolveShot(options_.shot_dir, options_.solve, &result_.input);
  if (!res.ok()) return Status::Fail(res.error());
  result_.solve = std::move(res.value());
  // The tracks were read from their temporary names: the messages name
  // the files as they will be.
  for (auto& w : result_.solve.warnings) w = FinalNames(w);
  for (auto& w : result_.input.warnings) w = FinalNames(w);
  result_.tracks_path = FinalNames(options_.solve.input.tracks_path);
  return Status::Ok();
}

Status TrackAndSolveController::WriteFirstPass() {
  const std::string first_dir = (fs::path(options_.out_dir) / "first_pass").string();
  const Status st =
      WriteSolveOutputsTo(set_.get(), result_.input, result_.solve, options_.solve, "first_pass/");
  if (!st.ok()) return st;
  result_.first_solve_rms_px = result_.solve.rms_px;
  result_.first_solve_points = result_.solve.landmarks;
  std::ostringstream m;
  m << "solve: first solve: reprojection RMS " << result_.solve.rms_px << " px, "
    << result_.solve.landmarks << " points -> " << first_dir << "; second tracking pass with it";
  Progress(m.str());
  return Status::Ok();
}

Status TrackAndSolveController::SecondPass() {
  // Re-find the features with the first solve, as written (track_and_solve.h).
  auto solved = tracker::ReadSolvedScene(set_->TempPath("first_pass/camera.csv"),
                                         set_->TempPath("first_pass/points.csv"));
  if (!solved.ok()) return Status::Fail(solved.error());
  auto sp = tracker::SecondPass(options_.shot_dir, first_pass_, *solved, options_.track,
                                options_.second_pass_options, options_.second_pass_progress);
  if (!sp.ok()) return Status::Fail(sp.error());
  for (const auto& w : sp->warnings) Note("track: warning: " + w);
  options_.solve.input.tracks_path = SetPath("tracks_second_pass.csv");
  const Status ts = tracker::WriteTracksCsv(options_.solve.input.tracks_path, sp->observations);
  if (!ts.ok()) return ts;
  Progress("solve: second pass: " + tracker::SecondPassSummary(sp->stats) + " -> " +
           FinalNames(options_.solve.input.tracks_path) + "; solving again");
  result_.second_pass = sp->stats;
  return Status::Ok();
}

bool TrackAndSolveController::StMapsWithinBudget(std::string* why) const {
  auto lens = ShotLens::Load(options_.shot_dir);
  if (!lens.ok() || lens->frames().empty()) return true;  // the export itself says why
  auto plan = PlanStMapSequence(*lens, lens->frames().front().frame, lens->frames().back().frame);
  if (!plan.ok()) return true;
  const double pairs = plan->constant ? 1.0 : double(plan->frames.size());
  const double bytes = pairs * 2.0 * double(lens->manifest().width) *
                       double(lens->manifest().height) * 4.0 * sizeof(float);
  if (bytes <= options_.default_stmaps_budget_bytes) return true;
  std::ostringstream m;
  m << "ST maps not written: the lens changes over the shot, so " << plan->frames.size()
    << " frames need a map pair each (" << std::fixed << std::setprecision(1) << bytes / 1e9
    << " GB of float pixels, over the default's " << options_.default_stmaps_budget_bytes / 1e9
    << " GB); nuke.nk reads them from stmaps/ once written: pupiltrack export "
    << options_.shot_dir << " " << options_.out_dir << " --formats stmaps (or pupiltrack stmap "
    << options_.shot_dir << " --frames A-B for a range; solve --exports all writes them "
    << "every time)";
  *why = m.str();
  return false;
}

Status TrackAndSolveController::WriteOutputs() {
  // camera.csv, points.csv, report.json and nuke.chan into the run's set,
  // renamed into place with the rest of it when all are written (issue 15).
  OutputSet& set = *set_;
  const Status st = WriteSolveOutputsTo(&set, result_.input, result_.solve, options_.solve);
  if (!st.ok()) return st;
  const Status cs =
      ExportNukeChan(options_.shot_dir, set.TempPath("camera.csv"), set.TempPath("nuke.chan"));
  if (!cs.ok()) return cs;
  // The other exports, from the same temporary files; when they fail,
  // their files leave the set and the rest stands.
  const size_t exports_mark = set.Mark();
  bool write_exports = !options_.export_formats.empty();
  if (write_exports) {
    int solved = 0;
    for (const auto& f : result_.solve.frames) solved += f.solved ? 1 : 0;
    if (solved == 0) {
      Note("solve: exports not written: no frame solved");
      write_exports = false;
    }
  }
  if (write_exports) {
    ExportOptions e;
    e.shot_dir = options_.shot_dir;
    e.solve_dir = e.out_dir = options_.out_dir;
    e.camera_csv = set.TempPath("camera.csv");
    e.points_csv = set.TempPath("points.csv");
    e.report_json = set.TempPath("report.json");
    auto formats = ResolveExportFormats(options_.export_formats);
    if (!formats.ok()) return Status::Fail(formats.error());
    e.formats.clear();
    const bool by_default = options_.exports_by_default;
    for (const std::string& f : *formats) {
      if (f == "chan") continue;  // nuke.chan is in the solve's own set
      if (f == "stmaps" && by_default) {
        std::string why;
        if (!StMapsWithinBudget(&why)) {
          Note("solve: warning: " + why);
          continue;
        }
      }
      e.formats.push_back(f);
    }
    e.threads = std::max(1, options_.solve.num_threads);
    e.stmap_progress = options_.export_progress;
    if (!e.formats.empty()) {
      auto w = WriteExports(e, &set);
      if (!w.ok()) {
        set.DiscardSince(exports_mark);
        Note("solve: warning: exports not written: " + w.error());
        write_exports = false;
      } else {
        result_.exports = w->formats;
      }
    }
  }
  const Status committed = set.Commit();
  if (!committed.ok() || !write_exports) result_.exports.clear();
  return committed;
}

Result<TrackAndSolveResult> TrackAndSolveController::Run() {
  std::string why;
  if (!options_.Check(&why)) return Result<TrackAndSolveResult>::Fail(why);
  Status s = PrepareOutput();
  if (s.ok() && NeedsTracking()) s = TrackImages();
  if (s.ok()) s = Solve();
  if (s.ok() && result_.tracked && options_.second_pass) {
    s = WriteFirstPass();
    if (s.ok()) s = SecondPass();
    if (s.ok()) s = Solve();
  }
  if (s.ok()) s = WriteOutputs();
  if (!s.ok()) return Result<TrackAndSolveResult>::Fail(s.error());
  return std::move(result_);
}

Result<TrackAndSolveResult> TrackAndSolve(const TrackAndSolveOptions& options) {
  return TrackAndSolveController(options).Run();
}

}  // namespace pt::pipeline
