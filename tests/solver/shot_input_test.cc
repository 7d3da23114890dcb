// LoadSolverInput's tracks_path option (pupiltrack solve --tracks, and the
// tracks.csv that solve writes when it tracks the images itself), on the
// independent sample shot handheld_48.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "eval/align.h"
#include "solver/shot_input.h"

namespace pt {
namespace {

const std::string kShot = std::string(PT_SHARED_DIR) + "/reference/sample_shots/handheld_48";

TEST(ShotInput, TracksPathReplacesTheShotsTracks) {
  auto all = LoadSolverInput(kShot);
  ASSERT_TRUE(all.ok()) << all.error();
  ASSERT_GT(all->track_ids.size(), 10u);
  const long long dropped = all->track_ids[all->track_ids.size() / 2];
  size_t dropped_obs = 0;
  for (const auto& o : all->observations) {
    dropped_obs += all->track_ids[o.landmark_index] == dropped ? 1 : 0;
  }
  ASSERT_GT(dropped_obs, 1u);

  // The same tracks without track `dropped`, in another folder.
  const std::string dir = std::string(PT_BINARY_DIR) + "/test_scratch/solver_shot_input";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/other_tracks.csv";
  {
    std::ifstream in(kShot + "/tracks.csv");
    std::ofstream out(path);
    std::string line;
    std::getline(in, line);
    out << line << "\n";
    const std::string key = "," + std::to_string(dropped) + ",";
    while (std::getline(in, line)) {
      const size_t c = line.find(',');
      if (c != std::string::npos && line.compare(c, key.size(), key) == 0) continue;
      out << line << "\n";
    }
  }
  SolverInputOptions opt;
  opt.tracks_path = path;
  auto sub = LoadSolverInput(kShot, opt);
  ASSERT_TRUE(sub.ok()) << sub.error();
  EXPECT_EQ(sub->observations.size(), all->observations.size() - dropped_obs);
  EXPECT_EQ(sub->track_ids.size(), all->track_ids.size() - 1);
  EXPECT_EQ(std::count(sub->track_ids.begin(), sub->track_ids.end(), dropped), 0);
  EXPECT_EQ(sub->frames.size(), all->frames.size());
}

TEST(ShotInput, MissingTracksPathIsNamed) {
  SolverInputOptions opt;
  opt.tracks_path = std::string(PT_BINARY_DIR) + "/test_scratch/no_such_dir/tracks.csv";
  auto r = LoadSolverInput(kShot, opt);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find(opt.tracks_path), std::string::npos) << r.error();
}

// The sample shot's tracks.csv with one data row replaced or appended
// (issue 15: input screening); returns the path of the copy.
std::string EditedTracks(const std::string& name, int replace_row, const std::string& row_text) {
  const std::string dir = std::string(PT_BINARY_DIR) + "/test_scratch/solver_shot_input";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/" + name;
  std::ifstream in(kShot + "/tracks.csv");
  std::ofstream out(path);
  std::string line;
  for (int row = 0; std::getline(in, line); ++row) {  // row 0: the header
    out << (row == replace_row ? row_text : line) << "\n";
  }
  if (replace_row < 0) out << row_text << "\n";
  return path;
}

std::string Row(int row) {
  std::ifstream in(kShot + "/tracks.csv");
  std::string line;
  for (int r = 0; r <= row; ++r) std::getline(in, line);
  return line;
}

TEST(ShotInput, AbsurdCoordinateIsAnErrorNamingTheLine) {
  std::istringstream r5(Row(5));
  std::string frame, track;
  std::getline(r5, frame, ',');
  std::getline(r5, track, ',');
  SolverInputOptions opt;
  opt.tracks_path = EditedTracks("absurd.csv", 5, frame + "," + track + ",1e300,400.0");
  auto r = LoadSolverInput(kShot, opt);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("line 6"), std::string::npos) << r.error();  // header is line 1
  EXPECT_NE(r.error().find("far outside"), std::string::npos) << r.error();
}

TEST(ShotInput, OutsideTheImageIsDroppedAndCounted) {
  auto all = LoadSolverInput(kShot);
  ASSERT_TRUE(all.ok()) << all.error();
  std::istringstream r5(Row(5));
  std::string frame, track;
  std::getline(r5, frame, ',');
  std::getline(r5, track, ',');
  const int W = all->manifest.width;
  SolverInputOptions opt;
  opt.tracks_path =
      EditedTracks("outside.csv", 5, frame + "," + track + "," + std::to_string(W + 10) + ",400.0");
  auto r = LoadSolverInput(kShot, opt);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->observations.size() + 1, all->observations.size());
  bool warned = false;
  for (const auto& w : r->warnings) {
    warned = warned || (w.find("1 observations more than 2 px outside the image") !=
                            std::string::npos &&
                        w.find("line 6") != std::string::npos);
  }
  EXPECT_TRUE(warned);
}

TEST(ShotInput, DuplicateFrameTrackIsAnErrorNamingBothLines) {
  SolverInputOptions opt;
  opt.tracks_path = EditedTracks("duplicate.csv", -1, Row(3));
  auto r = LoadSolverInput(kShot, opt);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("already given at line 4"), std::string::npos) << r.error();
}


// camera.csv screening (issue 15): a quaternion that is not a rotation
// (was normalised silently), repeated or decreasing frames are errors naming
// the line; a writer's 6-digit rounding is accepted; non-finite values were
// already refused by the CSV layer (kept here as a case).
TEST(CameraCsv, ImplausibleRowsNameTheLine) {
  const std::string dir = std::string(PT_BINARY_DIR) + "/test_scratch/camera_csv_screening";
  std::filesystem::create_directories(dir);
  const std::string head = "frame,time_s,tx,ty,tz,qw,qx,qy,qz\n";
  const std::string ok1 = "1001,0.0,0,0,0,1,0,0,0\n";
  auto read = [&](const std::string& name, const std::string& body) {
    const std::string p = dir + "/" + name + ".csv";
    std::ofstream(p) << head << body;
    return ReadCameraCsv(p);
  };
  // Rounded to 6 digits (norm 1 - 3e-7): read, normalised.
  auto good = read("rounded", ok1 + "1002,0.04,0.1,0,0,0.707107,0.707107,0,0\n");
  ASSERT_TRUE(good.ok()) << good.error();
  EXPECT_NEAR(good->back().q.norm(), 1.0, 1e-15);
  struct Bad {
    std::string name, body, says;
  };
  for (const Bad& b : std::vector<Bad>{
           {"nonfinite", ok1 + "1002,0.04,nan,0,0,1,0,0,0\n", "line 3, column tx: 'nan' is not finite"},
           {"norm", ok1 + "1002,0.04,0,0,0,0.9,0.1,0,0\n", "line 3: quaternion"},
           {"repeat", ok1 + ok1, "line 3: frame 1001 repeats"},
           {"order", "1002,0.0,0,0,0,1,0,0,0\n" + ok1, "line 3: frame 1001 comes after frame 1002"},
       }) {
    auto r = read(b.name, b.body);
    ASSERT_FALSE(r.ok()) << b.name;
    EXPECT_NE(r.error().find(b.says), std::string::npos) << b.name << ": " << r.error();
    EXPECT_NE(r.error().find(b.name + ".csv"), std::string::npos) << r.error();
  }
}

}  // namespace
}  // namespace pt
