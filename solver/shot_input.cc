#include "solver/shot_input.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <unordered_map>

#include "core/tracks_csv.h"

namespace pt {

// ~155 lines, one reader in order: shot.json, the frames (frames.csv and
// the polls), the lens per frame, the inertial stream, the tracks and their
// screening; each step names its file in its errors (solver/shot_input.h).
Result<SolverInput> LoadSolverInput(const std::string& shot_dir,
                                    const SolverInputOptions& options) {
  SolverInput in;
  in.shot_dir = shot_dir;
  auto lens = ShotLens::Load(shot_dir, options.lens);
  if (!lens.ok()) return Result<SolverInput>::Fail(lens.error());
  in.manifest = lens->manifest();
  for (const auto& w : lens->warnings()) in.warnings.push_back(w);

  if (options.load_imu) {
    auto imu = DecodeShotImu(shot_dir);
    if (!imu.ok()) return Result<SolverInput>::Fail(imu.error());
    in.imu = std::move(imu.value());
    in.has_imu = true;
    for (const auto& w : in.imu.report.warnings) in.warnings.push_back("imu: " + w);
  }

  // Frames: frames.csv rows with a poll time. Without the IMU stream the poll
  // times are the nominal frame period (only used for time_s).
  std::unordered_map<long long, int> frame_index;
  int dropped_no_poll = 0;
  const auto& rows = lens->frames();
  for (size_t i = 0; i < rows.size(); ++i) {
    FrameInput f;
    f.frame = rows[i].frame;
    if (in.has_imu) {
      const auto poll = PollTimeNs(in.imu, uint32_t(f.frame));
      const auto interp = poll ? poll : FrameTimeNs(in.imu, uint32_t(f.frame));
      if (!interp) {
        ++dropped_no_poll;
        continue;
      }
      f.poll_ns = *interp;
      f.poll_interpolated = !poll.has_value();
    } else {
      f.poll_ns = int64_t(double(f.frame - rows.front().frame) * 1e9 / in.manifest.fps + 0.5);
      f.poll_interpolated = true;
    }
    CookeCamera cam = lens->CameraAtIndex(i);
    const Eigen::Isometry3d T = cam.T_B_C();
    f.T_B_C = SE3d(Eigen::Matrix3d(T.linear()), Eigen::Vector3d(T.translation()));
    frame_index[f.frame] = int(in.frames.size());
    in.frames.push_back(f);
    in.cameras.push_back(std::move(cam));
  }
  if (in.has_imu && in.frames.size() >= 3) {
    // shot.json's fps against the lens's polls (one per frame): the solve
    // times frames by the polls, so a wrong fps changes nothing here, but it
    // is what exports (Nuke, Blender) write for the plate's rate.
    std::vector<double> rate;
    for (size_t k = 0; k + 1 < in.frames.size(); ++k) {
      const FrameInput &a = in.frames[k], &b = in.frames[k + 1];
      if (a.poll_interpolated || b.poll_interpolated || b.poll_ns <= a.poll_ns) continue;
      rate.push_back(double(b.frame - a.frame) * 1e9 / double(b.poll_ns - a.poll_ns));
    }
    if (!rate.empty()) {
      std::nth_element(rate.begin(), rate.begin() + long(rate.size() / 2), rate.end());
      const double measured = rate[rate.size() / 2];
      if (std::abs(measured / in.manifest.fps - 1.0) > 0.01) {
        std::ostringstream m;
        m.precision(6);
        m << ShotPath(shot_dir, "shot.json") << ": fps " << in.manifest.fps
          << " disagrees with the lens's polls in kdi.bin (" << measured
          << " frames per second, median over " << rate.size()
          << " frame pairs); the solve times frames by the polls, the exports write shot.json's "
             "fps: check it";
        in.warnings.push_back(m.str());
      }
    }
  }
  if (dropped_no_poll > 0) {
    in.warnings.push_back(std::to_string(dropped_no_poll) +
                          " frames of frames.csv have no poll time in kdi.bin (not solved)");
  }
  if (in.frames.empty()) {
    return Result<SolverInput>::Fail(ShotPath(shot_dir, "frames.csv") +
                                     ": no frame with a poll time in kdi.bin");
  }

  const std::string tracks_path =
      options.tracks_path.empty() ? ShotPath(shot_dir, "tracks.csv") : options.tracks_path;
  // Screening (issue 15): the reader refuses a (frame, track) pair given
  // twice and a position further outside the image than the image's own
  // size (core/tracks_csv.h); a position more than kOutsideMarginPx outside
  // the image is not used here (counted, the first line named).
  TracksCsvOptions topt;
  topt.image_width = in.manifest.width;
  topt.image_height = in.manifest.height;
  auto track_rows = ReadTracksCsv(tracks_path, topt);
  if (!track_rows.ok()) return Result<SolverInput>::Fail(track_rows.error());
  struct Raw {
    int frame_index;
    long long track;
    Eigen::Vector2d uv;
  };
  std::vector<Raw> raw;
  raw.reserve(track_rows->size());
  std::map<long long, int> count;
  int unknown_frame = 0;
  constexpr double kOutsideMarginPx = 2.0;
  const double W = in.manifest.width, H = in.manifest.height;
  int outside = 0;
  int first_outside_line = 0;
  for (const TrackRow& row : *track_rows) {
    const double u = row.uv.x(), v = row.uv.y();
    if (W > 0 && H > 0) {
      const double du = std::max(-0.5 - u, u - (W - 0.5));
      const double dv = std::max(-0.5 - v, v - (H - 0.5));
      if (du > kOutsideMarginPx || dv > kOutsideMarginPx) {
        if (outside++ == 0) first_outside_line = row.line;
        continue;
      }
    }
    const auto it = frame_index.find(row.frame);
    if (it == frame_index.end()) {
      ++unknown_frame;
      continue;
    }
    raw.push_back({it->second, row.track, row.uv});
    ++count[row.track];
  }
  if (outside > 0) {
    in.warnings.push_back(tracks_path + ": " + std::to_string(outside) +
                          " observations more than " + std::to_string(int(kOutsideMarginPx)) +
                          " px outside the image (not used; the first at line " +
                          std::to_string(first_outside_line) + ")");
  }
  if (unknown_frame > 0) {
    in.warnings.push_back(tracks_path + ": " + std::to_string(unknown_frame) +
                          " observations of frames without lens data or poll time (not used)");
  }
  std::unordered_map<long long, int> landmark;
  int single = 0;
  for (const auto& [track, n] : count) {
    if (n < 2) {
      ++single;
      continue;
    }
    landmark[track] = int(in.track_ids.size());
    in.track_ids.push_back(track);
  }
  if (single > 0) {
    in.warnings.push_back(tracks_path + ": " + std::to_string(single) +
                          " tracks seen in one frame only (not used)");
  }
  in.observations.reserve(raw.size());
  for (const auto& o : raw) {
    const auto it = landmark.find(o.track);
    if (it == landmark.end()) continue;
    in.observations.push_back({o.frame_index, it->second, o.uv});
  }
  if (in.observations.empty()) {
    return Result<SolverInput>::Fail(tracks_path + ": no track seen in two or more frames");
  }
  return in;
}

}  // namespace pt
