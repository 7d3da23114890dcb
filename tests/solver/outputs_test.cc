// A solve's outputs are written as one set (issue 15; solver/outputs.h
// OutputSet): temporary names, renamed when all are complete; nothing else in
// the folder touched; an unfinished set leaves the previous complete one; an
// output folder that is a file refused before any work.
#include "solver/outputs.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace pt {
namespace {

namespace fs = std::filesystem;

std::string Read(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

fs::path Scratch(const std::string& name) {
  const fs::path d = fs::path(PT_BINARY_DIR) / "test_scratch" / ("solver_outputs_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

int CountPartial(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    n += e.path().extension() == ".partial" ? 1 : 0;
  }
  return n;
}

TEST(SolveOutputs, WrittenAsOneSetBesideTheUsersFiles) {
  const fs::path d = Scratch("set");
  std::ofstream(d / "notes.txt") << "the user's\n";
  const SolverInput in;
  const SolveResult res;
  ASSERT_TRUE(WriteSolveOutputs(d.string(), in, res, SolveOptions{}).ok());
  for (const char* f : {"camera.csv", "points.csv", "report.json", "notes.txt"}) {
    EXPECT_TRUE(fs::exists(d / f)) << f;
  }
  EXPECT_EQ(Read(d / "notes.txt"), "the user's\n");
  EXPECT_EQ(Read(d / "camera.csv").rfind("frame,time_s,", 0), 0u);
  EXPECT_FALSE(fs::exists(d / OutputSet::kIncompleteMarker));
  EXPECT_EQ(CountPartial(d), 0);
}

TEST(SolveOutputs, UnfinishedSetLeavesThePreviousOne) {
  const fs::path d = Scratch("unfinished");
  std::ofstream(d / "camera.csv") << "previous\n";
  {
    OutputSet set(d.string());
    std::ofstream(set.TempPath("camera.csv")) << "new\n";
    std::ofstream(set.TempPath("report.json")) << "{}\n";
    EXPECT_EQ(CountPartial(d), 2);
    // Destroyed without Commit (a failed run): its own partial files go.
  }
  EXPECT_EQ(Read(d / "camera.csv"), "previous\n");
  EXPECT_FALSE(fs::exists(d / "report.json"));
  EXPECT_EQ(CountPartial(d), 0);
  {
    OutputSet set(d.string());
    std::ofstream(set.TempPath("camera.csv")) << "new\n";
    ASSERT_TRUE(set.Commit().ok());
  }
  EXPECT_EQ(Read(d / "camera.csv"), "new\n");
}

// Begin(): the marker from the start (a run killed before Commit leaves
// it beside its .partial files); a set that ends uncommitted removes the
// marker it wrote; DiscardSince drops the files registered after a mark
// (and, at Commit, the folders made for them), the rest is committed.
TEST(SolveOutputs, BegunSetMarksTheRunAndDiscardsAFailedPart) {
  const fs::path d = Scratch("begun");
  std::ofstream(d / "camera.csv") << "previous\n";
  const fs::path marker = d / OutputSet::kIncompleteMarker;
  {
    OutputSet set(d.string());
    ASSERT_TRUE(set.Begin().ok());
    EXPECT_TRUE(fs::exists(marker));
    std::ofstream(set.TempPath("camera.csv")) << "new\n";
  }
  EXPECT_FALSE(fs::exists(marker));
  EXPECT_EQ(Read(d / "camera.csv"), "previous\n");
  EXPECT_EQ(CountPartial(d), 0);
  {
    OutputSet set(d.string());
    ASSERT_TRUE(set.Begin().ok());
    std::ofstream(set.TempPath("camera.csv")) << "new\n";
    const size_t mark = set.Mark();
    std::ofstream(set.TempPath("stmaps/undistort.exr")) << "map\n";
    std::ofstream(set.TempPath("nuke.nk")) << "nk\n";
    EXPECT_TRUE(fs::exists(marker));
    set.DiscardSince(mark);
    EXPECT_FALSE(fs::exists(d / "nuke.nk.partial"));
    EXPECT_FALSE(fs::exists(d / "stmaps" / "undistort.exr.partial"));
    ASSERT_TRUE(set.Commit().ok());
  }
  EXPECT_EQ(Read(d / "camera.csv"), "new\n");
  EXPECT_FALSE(fs::exists(d / "nuke.nk"));
  EXPECT_FALSE(fs::exists(d / "stmaps"));
  EXPECT_FALSE(fs::exists(marker));
  EXPECT_EQ(CountPartial(d), 0);
}

TEST(SolveOutputs, OutputFolderThatIsAFileIsRefused) {
  const fs::path d = Scratch("file");
  const fs::path f = d / "out";
  std::ofstream(f) << "a file\n";
  const Status s = PrepareOutputFolder(f.string());
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().find(f.string()), std::string::npos) << s.error();
  EXPECT_EQ(Read(f), "a file\n");
  EXPECT_TRUE(PrepareOutputFolder((d / "new" / "deeper").string()).ok());
  EXPECT_TRUE(fs::is_directory(d / "new" / "deeper"));
}

}  // namespace
}  // namespace pt
