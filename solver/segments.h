// The segments of a vision-only solve (issue 17, `--no-imu` on long or
// sparse shots). Without the inertial link, frames are tied together by the
// tracks they share only: where no track runs from one part of the shot to
// the next (a pan onto a plain wall and back: low_texture has 2-6 tracks on
// the wall, none of them seen both before and after it), vision alone
// cannot put the two parts in one frame, and a joint solve of both is wrong
// (low_texture --no-imu: 7.4 deg rotation RMSE before this). Such a shot is
// solved as separate segments, each up to its own similarity (origin,
// rotation, scale), never joined:
//   - the largest segment is the solve (camera.csv, points.csv, report.json,
//     the exports); the frames outside it are reported not solved, each with
//     the segment that holds it;
//   - every other segment is written beside it as its own labelled solve,
//     OUT/segments/<label>/ (camera.csv, points.csv, report.json);
//   - report.json "segments" lists them all, and the verdict names the split
//     (check "segments", degraded at least).
// A shot with the IMU is never split: the inertial stream links every frame.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "solver/shot_input.h"

namespace pt {

struct SolveResult;   // solver/state.h
struct SolveOptions;  // solver/options.h

// Linking rule (VisionSegments). A frame can be solved by vision alone when
// it has at least min_frame_observations observations (the solve's own rule,
// solver/solve_frames.cc); two such frames, in frame order and at most
// link_window solvable frames apart, are linked when they share at least
// min_common_tracks tracks (a resection needs 6 known points, the
// vision-only seed's, solver/vision_seed.cc). The segments are the connected
// parts of that graph, each the range of frames from its first to its last
// (the unsolvable frames inside included); parts with fewer than
// min_segment_frames solvable frames are no segment (their frames stay
// unsolved, as in any solve).
struct VisionSegmentOptions {
  int min_frame_observations = 6;
  int min_common_tracks = 6;
  int link_window = 3;
  int min_segment_frames = 3;
};

struct VisionSegment {
  std::vector<int> frames;  // frame indices into the SolverInput, ascending
  std::string label;        // "segment_2_frames_1111-1144"
};

// The segments in frame order. One segment holding every frame when the shot
// links whole (or has no solvable part at all: the solve then says why).
std::vector<VisionSegment> VisionSegments(const SolverInput& in,
                                          const VisionSegmentOptions& options = {});

// One segment's solve on its own sub-shot (SubsetFrames, solver/keyframes.h).
struct SegmentSolve {
  VisionSegment segment;
  SolverInput input;
  std::shared_ptr<const SolveResult> result;
};

// A result of `sub` (the sub-shot of `frames`, SubsetFrames) carried over to
// the whole input: states, observations' inlier flags and per-frame reports
// at their indices in `in`; the other frames not solved with `outside_note`
// (per frame index; empty: "not in this solve's segment"). The figures
// (RMS, counts, uncertainty, timings, warnings) stay the segment's.
SolveResult ExpandToShot(const SolverInput& in, const std::vector<int>& frames,
                         const SolveResult& sub, const std::vector<std::string>& outside_note);

}  // namespace pt
