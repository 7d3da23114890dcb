// The segments of a vision-only solve (solver/segments.h) on inputs built
// here: which frames link (shared tracks, solvable frames, the link window),
// the labels, the parts too short to be a segment, and ExpandToShot's
// carrying of a segment's result over to the whole shot. The solve of a
// real split shot (low_texture --no-imu) is in no_imu_test.cc.
#include "solver/segments.h"

#include <gtest/gtest.h>

#include "solver/state.h"

namespace pt {
namespace {

// A shot of nf frames numbered from 1001, no cameras (VisionSegments reads
// the observations only).
SolverInput Frames(int nf) {
  SolverInput in;
  for (int k = 0; k < nf; ++k) {
    FrameInput f{};
    f.frame = 1001 + k;
    in.frames.push_back(f);
  }
  return in;
}

// Frames [k0, k1] each see tracks [t0, t0 + n).
void See(SolverInput* in, int k0, int k1, int t0, int n) {
  for (int k = k0; k <= k1; ++k) {
    for (int t = t0; t < t0 + n; ++t) {
      while (int(in->track_ids.size()) <= t) in->track_ids.push_back(in->track_ids.size());
      Observation o;
      o.frame_index = k;
      o.landmark_index = t;
      in->observations.push_back(o);
    }
  }
}

std::vector<int> Range(int a, int b) {
  std::vector<int> r;
  for (int k = a; k <= b; ++k) r.push_back(k);
  return r;
}

TEST(VisionSegments, ShotThatLinksIsOneSegmentOfEveryFrame) {
  SolverInput in = Frames(20);
  See(&in, 0, 12, 0, 20);
  See(&in, 8, 19, 100, 20);  // overlaps the first tracks over frames 8-12
  const auto s = VisionSegments(in);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].frames, Range(0, 19));
  EXPECT_EQ(s[0].label, "whole");
}

TEST(VisionSegments, NoSharedTracksAcrossABreakSplitsTheShot) {
  SolverInput in = Frames(22);
  See(&in, 0, 9, 0, 20);
  See(&in, 10, 11, 50, 3);  // unsolvable (3 observations)
  See(&in, 12, 21, 100, 20);
  const auto s = VisionSegments(in);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].frames, Range(0, 9));
  EXPECT_EQ(s[1].frames, Range(12, 21));
  EXPECT_EQ(s[0].label, "segment_1_frames_1001-1010");
  EXPECT_EQ(s[1].label, "segment_2_frames_1013-1022");
}

TEST(VisionSegments, SixSharedTracksLinkFiveDoNot) {
  for (int shared : {5, 6}) {
    SolverInput in = Frames(20);
    See(&in, 0, 9, 0, 20);
    See(&in, 10, 19, 100, 20);
    See(&in, 9, 10, 200, shared);  // the only tracks across the break
    const auto s = VisionSegments(in);
    EXPECT_EQ(s.size(), shared >= 6 ? 1u : 2u) << shared << " shared tracks";
  }
}

TEST(VisionSegments, LinksOverUnsolvableFramesWithinTheWindow) {
  // Frames 10-11 have 4 observations (not solvable), but the tracks 200-209
  // run from frame 9 to frame 12: the window (3 solvable frames) links 9
  // and 12 over them; the unsolvable frames are inside the one segment.
  SolverInput in = Frames(22);
  See(&in, 0, 9, 0, 20);
  See(&in, 12, 21, 100, 20);
  See(&in, 9, 9, 200, 10);
  See(&in, 12, 12, 200, 10);
  See(&in, 10, 11, 300, 4);
  const auto s = VisionSegments(in);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].frames, Range(0, 21));
  // Four solvable frames between them break the window.
  SolverInput far = Frames(26);
  See(&far, 0, 9, 0, 20);
  See(&far, 14, 25, 100, 20);
  See(&far, 9, 9, 200, 10);
  See(&far, 14, 14, 200, 10);
  See(&far, 10, 13, 300, 8);  // solvable, their own tracks only
  const auto t = VisionSegments(far);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t[1].frames, Range(10, 13));
}

TEST(VisionSegments, PartsTooShortAreNoSegment) {
  SolverInput in = Frames(24);
  See(&in, 0, 9, 0, 20);
  See(&in, 10, 11, 50, 20);  // 2 frames: fewer than min_segment_frames
  See(&in, 12, 23, 100, 20);
  const auto s = VisionSegments(in);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].frames, Range(0, 9));
  EXPECT_EQ(s[1].frames, Range(12, 23));
  // A single part left: the whole shot.
  SolverInput one = Frames(12);
  See(&one, 0, 9, 0, 20);
  See(&one, 10, 11, 50, 20);
  const auto o = VisionSegments(one);
  ASSERT_EQ(o.size(), 1u);
  EXPECT_EQ(o[0].label, "whole");
  EXPECT_EQ(o[0].frames, Range(0, 11));
}

TEST(ExpandToShot, CarriesTheSegmentsStatesAndObservationsToTheirIndices) {
  SolverInput in = Frames(5);
  See(&in, 0, 4, 0, 2);  // observations in frame order: 2 per frame
  const std::vector<int> frames = {2, 3};
  SolveResult sub;
  sub.state.T_W_B = {{0, 0, 0, 1, 1, 2, 3}, {0, 0, 0, 1, 4, 5, 6}};
  sub.state.v_W.assign(2, {});
  sub.state.bias.assign(2, {});
  sub.state.frame_valid = {true, false};
  sub.inlier = {true, false, false, true};  // frames 2 and 3's observations
  sub.frames.resize(2);
  sub.frames[0].frame = 1003;
  sub.frames[0].solved = true;
  sub.frames[1].frame = 1004;
  sub.frames[1].note = "its own note";
  sub.rms_px = 0.25;
  std::vector<std::string> note(5);
  note[0] = "in segment A";
  const SolveResult r = ExpandToShot(in, frames, sub, note);
  ASSERT_EQ(r.state.T_W_B.size(), 5u);
  EXPECT_EQ(r.state.T_W_B[2][4], 1.0);
  EXPECT_EQ(r.state.T_W_B[3][6], 6.0);
  EXPECT_EQ(r.state.frame_valid, (std::vector<bool>{false, false, true, false, false}));
  EXPECT_EQ(r.inlier, (std::vector<bool>{false, false, false, false, true, false, false, true,
                                         false, false}));
  ASSERT_EQ(r.frames.size(), 5u);
  EXPECT_EQ(r.frames[0].note, "in segment A");
  EXPECT_EQ(r.frames[1].note, "not in this solve's segment");
  EXPECT_EQ(r.frames[1].frame, 1002);
  EXPECT_TRUE(r.frames[2].solved);
  EXPECT_EQ(r.frames[3].note, "its own note");
  EXPECT_EQ(r.rms_px, 0.25);
}

}  // namespace
}  // namespace pt
