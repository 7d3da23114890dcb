// tracks.csv, the one reader of the format (../shared/spec/FORMATS.md
// "tracks.csv"): a shot's tracks, `pupiltrack track`'s output, the second
// pass's, and a synthetic shot's truth/tracks_clean.csv (same columns).
//
//   frame,track,u,v
//   1001,17,812.345,402.118
//
// u, v: the measured (distorted) position in the pixel frame (origin at the
// centre of the top-left pixel, x right, y down), pixels; track: an integer
// id, stable across frames. Further columns are ignored.
//
// Screening (issue 15), every failure an error naming the file and line
// (and column, for a field that is not an integer / finite number):
//   - a (frame, track) pair given twice: the error names both lines;
//   - with TracksCsvOptions::image_width/height set: a position further
//     outside the image than the image's own size (wrong units or a damaged
//     file: u = 1e300 made Ceres start at an infinite cost). What is done
//     with a position just outside is the caller's (the solve drops those
//     more than 2 px out, solver/shot_input.h).
// The writer is tracker/tracker.h WriteTracksCsv (and the generator's own,
// datasets_synth/, kept independent on purpose).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/result.h"

namespace pt {

struct TrackRow {
  long long frame = 0;
  long long track = 0;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  // pixels
  int line = 0;  // 1-based line in the file (the header is line 1); 0: not from a file
};

struct TracksCsvOptions {
  // The image size in pixels (shot.json); 0: positions are not checked
  // against it.
  int image_width = 0, image_height = 0;
};

// Reads `path` (rows in file order).
Result<std::vector<TrackRow>> ReadTracksCsv(const std::string& path,
                                            const TracksCsvOptions& options = TracksCsvOptions());

}  // namespace pt
