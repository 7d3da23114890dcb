// Everything the solve reads from a shot folder, in memory: per-frame poll
// times and cameras, the decoded inertial stream, the track observations
// (../shared/spec/FORMATS.md: shot.json, frames.csv, lens_distortion.bin,
// kdi.bin, lens_k61.bin, tracks.csv). Never reads truth/.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "core/result.h"
#include "core/shot.h"
#include "imu/decode.h"
#include "lensmodel/camera.h"
#include "lensmodel/shot_lens.h"
#include "lie/se3.h"

namespace pt {

// One track observation: the measured (distorted) pixel of track `track` in
// frame index `frame_index` (into SolverInput::frames).
struct Observation {
  int frame_index = 0;
  int landmark_index = 0;  // into SolverInput::track_ids
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
};

struct FrameInput {
  long long frame = 0;     // video frame number
  int64_t poll_ns = 0;     // poll time on the lens clock (ns, zero at the first poll)
  bool poll_interpolated;  // no poll recorded: interpolated in frame number
  SE3d T_B_C;              // camera in body, from the frame's pupil and lens centre
};

struct SolverInput {
  std::string shot_dir;
  ShotManifest manifest;
  std::vector<FrameInput> frames;    // in frame order
  std::vector<CookeCamera> cameras;  // one per frame (same index)
  std::vector<long long> track_ids;  // landmark index -> track id
  std::vector<Observation> observations;
  bool has_imu = false;
  DecodedImu imu;
  std::vector<std::string> warnings;
};

struct SolverInputOptions {
  ShotLensOptions lens;  // --no-pupil-shift, --fixed-focus
  bool load_imu = true;  // false: --no-imu (kdi.bin not read)
  std::string tracks_path;  // the track observations; empty: SHOT/tracks.csv
};

// Reads the shot. Errors name the file and position. Frames of frames.csv
// without a poll time (outside the recorded polls) are dropped with a warning;
// observations of unknown frames are counted in a warning and dropped.
// Tracks with fewer than two observations are not used (warning with count).
// tracks.csv is read by core/tracks_csv.h (a pair given twice or a position
// far outside the image is an error naming the line); observations more than
// 2 px outside the image are not used (warning with count and first line).
Result<SolverInput> LoadSolverInput(const std::string& shot_dir,
                                    const SolverInputOptions& options = SolverInputOptions());

}  // namespace pt
