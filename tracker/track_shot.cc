// TrackShot: a shot folder's images/ -> tracks (tracker.h), WriteTracksCsv,
// ReadMaskFile.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <set>
#include <tuple>

#include "imu/decode.h"
#include "imu/preintegration.h"
#include "lensmodel/frame_vignetting.h"
#include "lensmodel/shot_lens.h"
#include "tracker/image_sequence.h"
#include "tracker/plate.h"
#include "tracker/tracker.h"

namespace pt::tracker {

namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  for (size_t i = 0; i < suffix.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])) != suffix[i]) {
      return false;
    }
  }
  return true;
}

}  // namespace

Status ReadMaskFile(const std::string& path, TrackOptions* options) {
  if (path.find('%') != std::string::npos) {
    if (!IsMaskPattern(path)) {
      return Status::Fail(path + ": a per-frame mask pattern needs exactly one frame-number "
                          "conversion (%d, %04d, ...; a literal '%' is written %%)");
    }
    options->mask_sequence = path;
    return Status::Ok();
  }
  if (EndsWith(path, ".png") || EndsWith(path, ".exr")) {
    options->mask_image = path;
    return Status::Ok();
  }
  std::ifstream in(path);
  if (!in) return Status::Fail(path + ": cannot open the mask file");
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    for (char& c : line) {
      if (c == ',') c = ' ';
    }
    std::istringstream ls(line);
    std::string first;
    if (!(ls >> first)) continue;  // blank
    std::istringstream all(line);
    MaskRect r;
    std::string extra;
    if (!(all >> r.x0 >> r.y0 >> r.x1 >> r.y1) || (all >> extra)) {
      return Status::Fail(path + ": line " + std::to_string(line_no) +
                          ": expected a rectangle x0,y0,x1,y1 (pixels)");
    }
    if (!(r.x1 > r.x0 && r.y1 > r.y0) || !std::isfinite(r.x0 + r.x1 + r.y0 + r.y1)) {
      return Status::Fail(path + ": line " + std::to_string(line_no) +
                          ": the rectangle needs x1 > x0 and y1 > y0");
    }
    options->mask_rects.push_back(r);
  }
  return Status::Ok();
}

Status WriteTracksCsv(const std::string& path, const std::vector<TrackObservation>& observations) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return Status::Fail(path + ": cannot open for writing");
  std::fputs("frame,track,u,v\n", f);
  for (const auto& o : observations) {
    std::fprintf(f, "%lld,%lld,%.4f,%.4f\n", o.frame, o.track, o.u, o.v);
  }
  const bool ok = std::ferror(f) == 0;
  if (std::fclose(f) != 0 || !ok) return Status::Fail(path + ": write failed");
  return Status::Ok();
}

Result<TrackingResult> TrackShot(const std::string& shot_dir, const TrackOptions& options,
                                 const TrackProgressFn& progress) {
  using R = Result<TrackingResult>;
  std::string why;
  if (!options.Check(&why)) return R::Fail("track options: " + why);
  auto seq = ListShotImages(shot_dir);
  if (!seq.ok()) return R::Fail(seq.error());
  auto lens = ShotLens::Load(shot_dir);
  if (!lens.ok()) return R::Fail(lens.error());
  const ShotManifest& man = lens->manifest();
  TrackingResult result;
  for (const auto& g : seq->gaps) {
    result.warnings.push_back(seq->dir + ": " + std::to_string(g.missing) +
                              " frame(s) missing between " + std::to_string(g.after_frame) +
                              " and " + std::to_string(g.before_frame) + "; tracks end there");
  }
  if (seq->ignored_files > 0) {
    result.warnings.push_back(seq->dir + ": " + std::to_string(seq->ignored_files) +
                              " file(s) not named frame_NNNNNN.png/.exr ignored");
  }
  {
    int without_image = 0;
    std::map<long long, bool> have;
    for (const auto& f : seq->frames) have[f.frame] = true;
    for (const auto& row : lens->frames()) without_image += have.count(row.frame) ? 0 : 1;
    if (without_image > 0) {
      result.warnings.push_back("frames.csv: " + std::to_string(without_image) +
                                " frame(s) have no image in " + seq->dir);
    }
  }

  // The inertial stream, for prediction and verification.
  std::optional<DecodedImu> imu;
  if (options.gyro_prediction || options.verify) {
    auto dec = DecodeShotImu(shot_dir);
    if (dec.ok()) {
      imu = std::move(dec.value());
    } else {
      result.warnings.push_back("no gyro prediction or verification: " + dec.error());
    }
  }
  const std::optional<ShadingModel> shading = PlateShading(shot_dir, options, &result.warnings);

  FeatureTracker tracker(man.width, man.height, options);
  auto mask = TrackMask::Make(options, man.width, man.height);
  if (!mask.ok()) return R::Fail(mask.error());
  if (!mask->static_allowed().empty()) tracker.SetAllowedMask(mask->static_allowed());
  PlateReader plate(shot_dir, &lens.value(), shading, options.threads);
  std::set<long long> cut;  // tracks ended by a per-frame mask

  std::vector<float> grey;
  long long prev_frame = 0;
  int64_t prev_t_ns = 0;
  bool have_prev_time = false;
  const ImuBias zero_bias;
  const ImuNoiseParams noise;
  const int64_t td_ns = int64_t(std::llround(options.td_s * 1e9));
  int done = 0;
  for (const auto& sf : seq->frames) {
    const bool gap = done > 0 && sf.frame != prev_frame + 1;
    auto camera = lens->CameraAtFrame(sf.frame);
    if (!camera.ok()) {
      // No frames.csv row: no lens for this frame; treated as a gap.
      result.warnings.push_back(sf.path + ": " + camera.error() + "; frame skipped");
      have_prev_time = false;
      prev_frame = -2;  // the next frame starts a new segment
      ++done;
      continue;
    }
    const Status rs = plate.Read(sf, &grey);
    if (!rs.ok()) return R::Fail(rs.error());
    const Status ms = mask->SetFrame(sf.frame);
    if (!ms.ok()) return R::Fail(ms.error());
    if (mask->has_sequence()) tracker.SetFrameMask(mask->frame_allowed());
    FrameGeometry geom;
    geom.camera = &camera.value();
    geom.T_B_C = camera->T_B_C();
    std::optional<int64_t> t_ns;
    if (imu) {
      t_ns = FrameTimeNs(*imu, uint32_t(sf.frame));
      if (t_ns) *t_ns += td_ns;
    }
    if (t_ns && have_prev_time && !gap && CoversWindow(imu->accel, imu->gyro, prev_t_ns, *t_ns) &&
        *t_ns > prev_t_ns) {
      const PreintegratedImu pim =
          PreintegrateTwoClock(imu->accel, imu->gyro, prev_t_ns, *t_ns, zero_bias, noise, false);
      geom.R_Bprev_B = pim.dR.matrix();
    }
    const size_t first_new = result.observations.size();
    tracker.AddFrame(sf.frame, grey.data(), &geom, gap, &result.observations);
    if (mask->has_sequence()) {
      // A track that enters this frame's mask ends there (the tracker ends
      // a feature inside its frame mask; this drops what reaches the mask
      // between the tracker's check and its final refinement).
      size_t w = first_new;
      for (size_t i = first_new; i < result.observations.size(); ++i) {
        const TrackObservation& o = result.observations[i];
        if (cut.count(o.track)) {
          ++result.stats.mask_observations_dropped;
          continue;
        }
        if (mask->Masked(o.u, o.v)) {
          ++result.stats.mask_observations_dropped;
          ++result.stats.mask_cuts;
          cut.insert(o.track);
          continue;
        }
        result.observations[w++] = o;
      }
      result.observations.resize(w);
    }
    result.frames.push_back(tracker.last_frame_stats());
    have_prev_time = t_ns.has_value();
    if (t_ns) prev_t_ns = *t_ns;
    prev_frame = sf.frame;
    ++done;
    if (progress) progress(done, int(seq->frames.size()));
  }
  const long long mask_dropped = result.stats.mask_observations_dropped;
  const long long mask_cuts = result.stats.mask_cuts;
  result.stats = tracker.Finish();
  result.stats.mask_observations_dropped = mask_dropped;
  result.stats.mask_cuts = mask_cuts;
  if (options.min_track_length > 1 || mask->has_sequence()) {
    std::map<long long, int> length;
    for (const auto& o : result.observations) ++length[o.track];
    std::vector<TrackObservation> kept;
    kept.reserve(result.observations.size());
    for (const auto& o : result.observations) {
      if (length[o.track] >= options.min_track_length) kept.push_back(o);
    }
    TrackingStats& st = result.stats;
    long long n_kept = 0, longest = 0;
    for (const auto& [id, len] : length) {
      if (len >= options.min_track_length) {
        ++n_kept;
        longest = std::max<long long>(longest, len);
      }
    }
    st.short_tracks_dropped = st.tracks - n_kept;
    st.short_observations_dropped = (long long)(result.observations.size() - kept.size());
    st.tracks = n_kept;
    st.observations = (long long)kept.size();
    st.mean_track_length = n_kept ? double(kept.size()) / double(n_kept) : 0.0;
    st.max_track_length = int(longest);
    st.mean_features_per_frame = st.frames ? double(kept.size()) / double(st.frames) : 0.0;
    result.observations = std::move(kept);
  }
  if (imu && options.gyro_prediction && !result.stats.gyro_prediction_used) {
    result.warnings.push_back("kdi.bin does not cover the frames: no gyro prediction");
  }
  return result;
}

}  // namespace pt::tracker
