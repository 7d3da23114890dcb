// The solve job as a library (pipeline/track_and_solve.h): its stages in
// order on a small rendered synthetic shot (640 x 360, 36 frames of the
// handheld scenario): tracked, solved, re-found, solved again, the outputs
// written as one set; a single pass; a given tracks.csv; the errors before
// any work. The figures of the chain are the CLI's tests'
// (tracker/pipeline, cli/solve_verdict): here, what each stage leaves.
#include "pipeline/track_and_solve.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "exports/nuke_chan.h"
#include "solver/shot_input.h"
#include "tests/pipeline/rendered_shot_util.h"

namespace pt::pipeline {
namespace {

namespace fs = std::filesystem;

const fs::path kScratch = fs::path(PT_BINARY_DIR) / "test_scratch" / "pipeline_track_and_solve";

std::string Slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// The rendered shot (made once), with its generated tracks.csv kept as
// given_tracks.csv and removed from the shot, so that the job tracks it.
const fs::path& Shot() {
  static const fs::path dir = test_shots::RenderSmallShot(kScratch / "shot", "handheld", 3, 36);
  return dir;
}

TrackAndSolveOptions Options(const std::string& out, std::vector<std::string>* lines) {
  TrackAndSolveOptions o;
  o.shot_dir = Shot().string();
  o.out_dir = (kScratch / out).string();
  fs::remove_all(o.out_dir);
  o.solve.num_threads = 2;
  o.note = [lines](const std::string& m) { lines->push_back(m); };
  o.progress = o.note;
  return o;
}

// Options of a job on the shot's generated tracks (no tracking), no covariance.
TrackAndSolveOptions GivenTracksOptions(const std::string& out, std::vector<std::string>* lines) {
  TrackAndSolveOptions o = Options(out, lines);
  o.solve.input.tracks_path = (Shot() / "given_tracks.csv").string();
  o.solve.ba.compute_covariance = false;
  return o;
}

bool Has(const std::vector<std::string>& lines, const std::string& text) {
  for (const auto& l : lines)
    if (l.find(text) != std::string::npos) return true;
  return false;
}

// No temporary or marker file left in `dir` (the set was committed; a
// folder of a temporary name is not one of the set's).
void ExpectCommitted(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (!e.is_directory()) {
      EXPECT_EQ(name.find(".partial"), std::string::npos) << e.path();
    }
    EXPECT_NE(name, ".pupiltrack_incomplete") << dir;
  }
}

TEST(TrackAndSolve, ImagesAreTrackedSolvedReFoundAndSolvedAgain) {
  std::vector<std::string> lines;
  const TrackAndSolveOptions o = Options("two_pass", &lines);
  auto r = TrackAndSolve(o);
  ASSERT_TRUE(r.ok()) << r.error();
  const fs::path out(o.out_dir);
  // TrackImages -> OUT/tracks.csv; the first solve -> OUT/first_pass/.
  EXPECT_TRUE(r->tracked);
  ASSERT_TRUE(r->tracking.has_value());
  EXPECT_GT(r->tracking->observations, 1000);
  EXPECT_TRUE(Has(lines, "not found: tracking " + (Shot() / "images").string()));
  EXPECT_TRUE(Has(lines, "solve: tracked " + std::to_string(r->tracking->tracks) + " tracks"));
  ASSERT_TRUE(fs::exists(out / "tracks.csv"));
  for (const char* f : {"camera.csv", "points.csv", "report.json"}) {
    EXPECT_TRUE(fs::exists(out / "first_pass" / f)) << f;
  }
  ExpectCommitted(out / "first_pass");
  EXPECT_GT(r->first_solve_points, 0);
  EXPECT_TRUE(Has(lines, "solve: first solve: reprojection RMS"));
  // SecondPass -> OUT/tracks_second_pass.csv, which the final solve read.
  ASSERT_TRUE(r->second_pass.has_value());
  EXPECT_GT(r->second_pass->refound_written, 0);
  EXPECT_EQ(r->tracks_path, (out / "tracks_second_pass.csv").string());
  EXPECT_TRUE(Has(lines, "solve: second pass: "));
  SolverInputOptions io;
  io.tracks_path = r->tracks_path;
  auto again = LoadSolverInput(o.shot_dir, io);
  ASSERT_TRUE(again.ok()) << again.error();
  EXPECT_EQ(again->observations.size(), r->input.observations.size());
  EXPECT_EQ(again->track_ids, r->input.track_ids);
  // WriteOutputs: the set, and nuke.chan as exporting the written camera.csv.
  for (const char* f : {"camera.csv", "points.csv", "report.json", "nuke.chan"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  ExpectCommitted(out);
  const fs::path chan = kScratch / "two_pass_export.chan";
  ASSERT_TRUE(ExportNukeChan(o.shot_dir, (out / "camera.csv").string(), chan.string()).ok());
  EXPECT_EQ(Slurp(chan), Slurp(out / "nuke.chan"));
  std::ifstream rep(out / "report.json");
  const nlohmann::json j = nlohmann::json::parse(rep);
  EXPECT_EQ(j["verdict"]["level"], VerdictName(r->solve.verdict.level));
  EXPECT_EQ(j["residuals"]["inliers"], r->solve.inliers);
}

// The run's files are one set (issue 15): while it runs, the folder holds
// the previous complete set, the marker and the run's .partial files, so a
// run killed at that moment leaves exactly that (a kill runs no code: what
// the folder holds at a stage is what a kill there leaves). Checked at the
// first solve's and the second pass's lines, over a previous complete set
// and a file of the user's; at the end every file is the run's.
TEST(TrackAndSolve, AKilledRunLeavesThePreviousSetAndItsMarker) {
  std::vector<std::string> lines;
  TrackAndSolveOptions o = Options("killed", &lines);
  o.solve.ba.compute_covariance = false;
  const fs::path out(o.out_dir);
  const std::vector<std::string> previous = {"tracks.csv",       "camera.csv",
                                             "points.csv",       "report.json",
                                             "nuke.chan",        "tracks_second_pass.csv",
                                             "first_pass/camera.csv"};
  fs::create_directories(out / "first_pass");
  for (const auto& f : previous) std::ofstream(out / f) << "previous " << f << "\n";
  std::ofstream(out / "keep.txt") << "the user's\n";
  std::vector<std::string> checked;
  o.progress = [&](const std::string& line) {
    lines.push_back(line);
    const bool first = line.rfind("solve: first solve", 0) == 0;
    const bool second = line.rfind("solve: second pass", 0) == 0;
    if (!first && !second) return;
    checked.push_back(line);
    EXPECT_TRUE(fs::exists(out / ".pupiltrack_incomplete")) << line;
    for (const auto& f : previous) EXPECT_EQ(Slurp(out / f), "previous " + f + "\n") << f;
    EXPECT_TRUE(fs::exists(out / "tracks.csv.partial"));
    EXPECT_TRUE(fs::exists(out / "first_pass" / "camera.csv.partial"));
    EXPECT_FALSE(fs::exists(out / "first_pass" / "points.csv"));
    EXPECT_EQ(fs::exists(out / "tracks_second_pass.csv.partial"), second) << line;
  };
  auto r = TrackAndSolve(o);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(checked.size(), 2u);
  // The messages name the files by their final names.
  EXPECT_EQ(r->tracks_path, (out / "tracks_second_pass.csv").string());
  EXPECT_FALSE(Has(lines, ".partial"));
  EXPECT_FALSE(Has(r->solve.warnings, ".partial"));
  for (const auto& f : previous) EXPECT_NE(Slurp(out / f), "previous " + f + "\n") << f;
  EXPECT_EQ(Slurp(out / "tracks.csv").rfind("frame,track,u,v\n", 0), 0u);
  EXPECT_EQ(Slurp(out / "keep.txt"), "the user's\n");
  ExpectCommitted(out);
  ExpectCommitted(out / "first_pass");
}

TEST(TrackAndSolve, SinglePassStopsAfterTheFirstSolve) {
  std::vector<std::string> lines;
  TrackAndSolveOptions o = Options("single_pass", &lines);
  o.second_pass = false;
  auto r = TrackAndSolve(o);
  ASSERT_TRUE(r.ok()) << r.error();
  const fs::path out(o.out_dir);
  EXPECT_TRUE(r->tracked);
  EXPECT_FALSE(r->second_pass.has_value());
  EXPECT_EQ(r->tracks_path, (out / "tracks.csv").string());
  EXPECT_FALSE(fs::exists(out / "first_pass"));
  EXPECT_FALSE(fs::exists(out / "tracks_second_pass.csv"));
  EXPECT_FALSE(Has(lines, "first solve"));
  for (const char* f : {"tracks.csv", "camera.csv", "points.csv", "report.json", "nuke.chan"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  ExpectCommitted(out);
}

TEST(TrackAndSolve, GivenTracksAreSolvedOnceAndNotTracked) {
  std::vector<std::string> lines;
  TrackAndSolveOptions o = GivenTracksOptions("given_tracks", &lines);
  auto r = TrackAndSolve(o);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_FALSE(r->tracked);
  EXPECT_FALSE(r->tracking.has_value());
  EXPECT_FALSE(r->second_pass.has_value());
  EXPECT_EQ(r->tracks_path, o.solve.input.tracks_path);
  EXPECT_TRUE(lines.empty()) << lines.front();
  EXPECT_FALSE(fs::exists(fs::path(o.out_dir) / "tracks.csv"));
  EXPECT_TRUE(fs::exists(fs::path(o.out_dir) / "nuke.chan"));
  // The default exports (exports/export_all.h) beside them.
  EXPECT_EQ(r->exports,
            (std::vector<std::string>{"nk", "blender", "stmaps", "opentrackio", "report"}));
  // (the handheld scenario pulls focus 3.5 m -> 1.6 m: a map pair per frame)
  for (const char* f : {"nuke.nk", "points.obj", "blender_camera.py",
                        "stmaps/undistort.001001.exr", "opentrackio.jsonl", "report.html"}) {
    EXPECT_TRUE(fs::exists(fs::path(o.out_dir) / f)) << f;
  }
  ExpectCommitted(o.out_dir);
}

TEST(TrackAndSolve, NoExportAndFailingExportsKeepTheSolvesOwnSet) {
  // --no-export: nuke.chan alone. Exports that cannot be written (a folder
  // named like a temporary file is in the way): the solve's set still
  // stands, the exports are missing, a note says why.
  for (bool fail : {false, true}) {
    SCOPED_TRACE(fail ? "failing exports" : "no export");
    std::vector<std::string> lines;
    TrackAndSolveOptions o = GivenTracksOptions(fail ? "exports_fail" : "no_export", &lines);
    if (fail) {
      fs::create_directories(fs::path(o.out_dir) / "nuke.nk.partial");
    } else {
      o.export_formats.clear();
    }
    auto r = TrackAndSolve(o);
    ASSERT_TRUE(r.ok()) << r.error();
    EXPECT_TRUE(r->exports.empty());
    const fs::path out(o.out_dir);
    for (const char* f : {"camera.csv", "points.csv", "report.json", "nuke.chan"}) {
      EXPECT_TRUE(fs::exists(out / f)) << f;
    }
    for (const char* f : {"nuke.nk", "points.obj", "blender_camera.py", "stmaps"}) {
      EXPECT_FALSE(fs::exists(out / f)) << f;
    }
    EXPECT_EQ(Has(lines, "solve: warning: exports not written: nk: "), fail);
  }
}

// The default's ST maps over their budget (here 1 byte: this shot pulls
// focus, a pair per frame) are left out with a warning naming the command
// that writes them; every other export is written. Asked for by name
// (exports_by_default false: solve --exports), they are written anyway.
TEST(TrackAndSolve, DefaultStMapsOverTheirBudgetAreLeftOutWithAWarning) {
  for (bool by_default : {true, false}) {
    SCOPED_TRACE(by_default ? "default" : "asked for");
    std::vector<std::string> lines;
    TrackAndSolveOptions o =
        GivenTracksOptions(by_default ? "stmaps_budget" : "stmaps_named", &lines);
    o.default_stmaps_budget_bytes = 1;
    o.exports_by_default = by_default;
    auto r = TrackAndSolve(o);
    ASSERT_TRUE(r.ok()) << r.error();
    const fs::path out(o.out_dir);
    EXPECT_EQ(fs::exists(out / "stmaps"), !by_default);
    for (const char* f : {"nuke.nk", "blender_camera.py", "opentrackio.jsonl", "report.html"}) {
      EXPECT_TRUE(fs::exists(out / f)) << f;
    }
    const std::string warning = "solve: warning: ST maps not written: the lens changes over the "
                                "shot, so 36 frames need a map pair each";
    EXPECT_EQ(Has(lines, warning), by_default);
    EXPECT_EQ(Has(lines, "pupiltrack export " + o.shot_dir + " " + o.out_dir + " --formats stmaps"),
              by_default);
  }
}

TEST(TrackAndSolve, AnOutputFolderThatIsAFileFailsBeforeAnyWork) {
  std::vector<std::string> lines;
  TrackAndSolveOptions o = Options("a_file", &lines);
  fs::create_directories(kScratch);
  std::ofstream(o.out_dir) << "not a folder\n";
  auto r = TrackAndSolve(o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find(o.out_dir), std::string::npos) << r.error();
  EXPECT_TRUE(lines.empty());  // nothing tracked
  fs::remove(o.out_dir);
}

TEST(TrackAndSolve, InvalidOptionsFailBeforeAnyWork) {
  std::vector<std::string> lines;
  TrackAndSolveOptions o = Options("invalid", &lines);
  std::string why;
  EXPECT_TRUE(o.Check(&why)) << why;
  o.second_pass_options.min_ncc = 2;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("min_ncc"), std::string::npos) << why;
  auto r = TrackAndSolve(o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error(), why);
  EXPECT_FALSE(fs::exists(o.out_dir));  // not even created
  o = Options("invalid", &lines);
  o.out_dir.clear();
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("no output folder"), std::string::npos) << why;
}

TEST(TrackAndSolve, AMissingTracksFileIsAnErrorNamingIt) {
  std::vector<std::string> lines;
  TrackAndSolveOptions o = Options("missing_tracks", &lines);
  o.solve.input.tracks_path = (kScratch / "no_such_tracks.csv").string();
  auto r = TrackAndSolve(o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find(o.solve.input.tracks_path), std::string::npos) << r.error();
  EXPECT_FALSE(fs::exists(fs::path(o.out_dir) / "camera.csv"));
  // A run that fails cleanly removes its own marker (and has no files).
  ExpectCommitted(o.out_dir);
}

}  // namespace
}  // namespace pt::pipeline
