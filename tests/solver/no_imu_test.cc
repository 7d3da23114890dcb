// The vision-only solve (`pupiltrack solve --no-imu`, SolveOptions::use_imu =
// false) on synthetic shots generated here with pt_synth (default noise and
// outliers; truth read only by this test), scored with the eval library's
// similarity alignment (eval/eval.h).
//
// Before the incremental vision-only seed (solver/vi_init.h, "Vision only")
// the chained frame-to-frame rotations absorbed the translation flow and the
// one ray adjustment from zero positions ended in a wrong basin: handheld
// 3.7 deg / 0.26 m with frames thrown away, dolly 15 deg / 0.14 m.
//
// Bounds from the track noise. One observation's angular noise is
// a = sigma_px / f_px (rad per axis; 0.3 px / ~1940 px = 1.5e-4 rad = 0.009
// deg here). A frame's rotation is fixed by tens of tracks, so its error is a
// fraction of a; the bound allows 3 a (the alignment's own error and the
// structure's correlated error included). Positions: the same angle seen at
// the far end of the scene, 3 a D with D the deepest surface (the room's far
// wall: 7 m handheld, 10 m dolly), i.e. what a 3 a pointing error would move a
// camera that triangulates against that wall. Every frame must be solved.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include "core/camera_csv.h"

#include "tests/solver/synth_solve_util.h"

namespace pt {
namespace {

struct Case {
  const char* scenario;
  int frames;          // 0: the scenario's default
  double far_depth_m;  // deepest surface of the scenario's scene
};

class NoImuSolve : public ::testing::TestWithParam<Case> {};

TEST_P(NoImuSolve, MatchesTruthToTheNoiseLevel) {
  const Case c = GetParam();
  const std::string dir =
      std::string(PT_BINARY_DIR) + "/test_scratch/solver_no_imu_" + c.scenario;
  synth::SynthOptions so;
  so.scenario = c.scenario;
  so.seed = 1;
  so.frames = c.frames;
  SolveOptions opt;
  opt.use_imu = false;
  opt.num_threads = 2;
  SynthSolveOptions sso;
  sso.keep_shot = false;                        // generated afresh
  sso.eval.mode = eval::EvalMode::kVisionOnly;  // the similarity alignment
  const SolvedSynth s = SolveSynth(so, opt, dir + "/shot", dir + "/out", sso);
  const SolveResult* r = &s.result;
  const eval::EvalResult& e = s.ev;
  EXPECT_EQ(size_t(e.solve_frames), s.input.frames.size()) << "frames thrown away";

  const double a = so.tracks.noise_px / s.input.cameras[0].f_px();
  const double rot_bound_deg = 3.0 * a * 180.0 / M_PI;
  const double pos_bound_m = 3.0 * a * c.far_depth_m;
  std::cerr << c.scenario << ": rotation RMSE " << e.rotation_rmse_deg << " deg (bound "
            << rot_bound_deg << "), position RMSE " << e.position_rmse_m * 1e3 << " mm (bound "
            << pos_bound_m * 1e3 << "), scale " << e.scale << ", RMS " << r->rms_px << " px, "
            << e.matched_frames << " frames\n";
  EXPECT_GT(e.scale, 0.0);
  EXPECT_LE(e.rotation_rmse_deg, rot_bound_deg);
  EXPECT_LE(e.position_rmse_m, pos_bound_m);
}

INSTANTIATE_TEST_SUITE_P(Scenarios, NoImuSolve,
                         ::testing::Values(Case{"handheld", 0, 7.0}, Case{"dolly", 48, 10.0}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           return std::string(i.param.scenario);
                         });

// Vision alone cannot link two parts of a shot that share no track
// (solver/segments.h). handheld (48 frames) with every track renamed from
// frame 1025 on, as a tracker that lost everything at once would: the solve
// must not join the halves; it solves each on its own, writes the second as
// segments/<label>/, and says so (verdict degraded at least, check
// "segments"). Each half is scored against the truth with its own
// similarity, to the bounds above (3 a, 3 a D).
TEST(NoImuSegments, ShotWithoutSharedTracksIsSolvedInSegmentsNeverJoined) {
  const std::string dir = std::string(PT_BINARY_DIR) + "/test_scratch/solver_no_imu_segments";
  std::filesystem::remove_all(dir);
  synth::SynthOptions so;
  so.scenario = "handheld";
  so.seed = 1;
  GenerateSynthOnce(so, dir + "/shot");
  const std::string split = dir + "/shot/tracks_split.csv";
  {
    std::ifstream f(dir + "/shot/tracks.csv");
    std::ofstream o(split);
    std::string line;
    std::getline(f, line);
    o << line << "\n";
    while (std::getline(f, line)) {
      std::stringstream ss(line);
      std::string frame, track, rest;
      std::getline(ss, frame, ',');
      std::getline(ss, track, ',');
      std::getline(ss, rest);
      const long long id = std::stoll(track) + (std::stoll(frame) >= 1025 ? 1000000 : 0);
      o << frame << "," << id << "," << rest << "\n";
    }
  }
  SolveOptions opt;
  opt.use_imu = false;
  opt.num_threads = 2;
  opt.input.tracks_path = split;
  SynthSolveOptions sso;
  sso.eval.mode = eval::EvalMode::kVisionOnly;
  const SolvedSynth s = SolveSynth(so, opt, dir + "/shot", dir + "/out", sso);
  const SolveResult& r = s.result;
  ASSERT_EQ(r.segments.size(), 2u);
  EXPECT_EQ(r.segments[0].segment.label, "segment_1_frames_1001-1024");
  EXPECT_EQ(r.segments[1].segment.label, "segment_2_frames_1025-1048");
  EXPECT_NE(r.verdict.level, VerdictLevel::kGood);
  bool named = false;
  for (const auto& why : r.verdict.reasons) named = named || why.check == "segments";
  EXPECT_TRUE(named);

  const double a = so.tracks.noise_px / s.input.cameras[0].f_px();
  const double rot_bound_deg = 3.0 * a * 180.0 / M_PI;
  const double pos_bound_m = 3.0 * a * 7.0;
  std::set<std::string> folders;
  for (const SegmentSolve& seg : r.segments) {
    const bool here = seg.segment.label == r.segment;
    const std::string folder = here ? dir + "/out" : dir + "/out/segments/" + seg.segment.label;
    folders.insert(folder);
    // Never joined: the folder's camera.csv holds its segment's frames only,
    // every one of them.
    auto rows = ReadCameraCsv(folder + "/camera.csv");
    ASSERT_TRUE(rows.ok()) << rows.error();
    const long long first = seg.input.frames.front().frame, last = seg.input.frames.back().frame;
    EXPECT_EQ(rows->size(), seg.input.frames.size()) << seg.segment.label;
    for (const CameraRow& row : rows.value()) {
      EXPECT_GE(row.frame, first);
      EXPECT_LE(row.frame, last);
    }
    EXPECT_TRUE(std::filesystem::exists(folder + "/report.json"));
    EXPECT_TRUE(std::filesystem::exists(folder + "/points.csv"));
    eval::EvalOptions eo;
    eo.mode = eval::EvalMode::kVisionOnly;
    auto ev = eval::EvaluateSolve(dir + "/shot", folder, eo);
    ASSERT_TRUE(ev.ok()) << ev.error();
    std::cerr << seg.segment.label << ": rotation RMSE " << ev->rotation_rmse_deg << " deg (bound "
              << rot_bound_deg << "), position RMSE " << ev->position_rmse_m * 1e3
              << " mm (bound " << pos_bound_m * 1e3 << ")\n";
    EXPECT_EQ(ev->matched_frames, int(seg.input.frames.size()));
    EXPECT_LE(ev->rotation_rmse_deg, rot_bound_deg) << seg.segment.label;
    EXPECT_LE(ev->position_rmse_m, pos_bound_m) << seg.segment.label;
  }
  EXPECT_EQ(folders.size(), 2u);
  // The frames outside this solve's segment name the one that holds them.
  for (const FrameReport& f : r.frames) {
    if (f.frame >= 1025) EXPECT_NE(f.note.find("segment_2_frames_1025-1048"), std::string::npos);
  }
}

// low_texture (a pan onto a plain wall, 2-7 tracks there, and back; no
// track is seen both before and after the wall) with --no-imu: before the
// segments, one joint solve left 29 frames unsolved and the rest 7.4 deg
// off. Now every frame is accounted for: in a segment's own solve, or noted
// as in none; no segment's camera.csv holds a frame outside it.
TEST(NoImuSegments, LowTextureIsSplitAtTheWall) {
  const std::string dir = std::string(PT_BINARY_DIR) + "/test_scratch/solver_no_imu_low_texture";
  synth::SynthOptions so;
  so.scenario = "low_texture";
  so.seed = 1;
  SolveOptions opt;
  opt.use_imu = false;
  opt.num_threads = 2;
  SynthSolveOptions sso;
  sso.keep_shot = false;
  sso.score = false;
  const SolvedSynth s = SolveSynth(so, opt, dir + "/shot", dir + "/out", sso);
  const SolveResult& r = s.result;
  ASSERT_GE(r.segments.size(), 2u);
  std::vector<int> owner(s.input.frames.size(), -1);
  for (size_t n = 0; n < r.segments.size(); ++n) {
    for (int k : r.segments[n].segment.frames) {
      EXPECT_EQ(owner[size_t(k)], -1) << "frame in two segments";
      owner[size_t(k)] = int(n);
    }
    const std::string folder = r.segments[n].segment.label == r.segment
                                   ? dir + "/out"
                                   : dir + "/out/segments/" + r.segments[n].segment.label;
    auto rows = ReadCameraCsv(folder + "/camera.csv");
    ASSERT_TRUE(rows.ok()) << rows.error();
    for (const CameraRow& row : rows.value()) {
      EXPECT_GE(row.frame, r.segments[n].input.frames.front().frame);
      EXPECT_LE(row.frame, r.segments[n].input.frames.back().frame);
    }
  }
  for (size_t k = 0; k < s.input.frames.size(); ++k) {
    if (r.frames[k].solved) continue;
    if (owner[k] < 0) {
      EXPECT_NE(r.frames[k].note.find("in no segment"), std::string::npos) << r.frames[k].frame;
    } else if (r.segments[size_t(owner[k])].segment.label != r.segment) {
      EXPECT_NE(r.frames[k].note.find(r.segments[size_t(owner[k])].segment.label),
                std::string::npos);
    }
  }
}

}  // namespace
}  // namespace pt
