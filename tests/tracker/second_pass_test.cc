// The second tracking pass after a first solve and per-frame masks, on a
// rendered synthetic handheld shot at test size (the whip pans +55 / -40 deg
// take the features out of the frame and bring them back), against truth the
// tracker and the solver never see:
//  - every track's truth point: its first observation cast through the
//    generator's own camera (SynthCamera) into the scene; a re-found
//    observation's truth is that point's exact projection in its frame;
//  - camera poses: truth/camera.csv, scored after the gauge alignment.
// Thresholds: the accuracy targets (median 0.1 px, p95 0.5 px).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include "datasets_synth/render.h"
#include "datasets_synth/synth.h"
#include "imageio/image_io.h"
#include "eval/align.h"
#include "solver/outputs.h"
#include "solver/solve.h"
#include "tracker/plate.h"
#include "tracker/second_pass.h"
#include "tracker/tracker.h"
#include "tests/tracker/tracker_test_util.h"

namespace pt::tracker {
namespace {

namespace fs = std::filesystem;
using test_util::Percentile;
using test_util::RenderShot;
using test_util::Shot;
using test_util::TestOptions;

// The handheld scenario over 96 frames at 640 x 360 pixels of 3 x 0.0165 mm,
// seed 1, flat plain surfaces (as tests/tracker/accuracy_test.cc, rendered
// into its own folder).
const Shot& HandheldShot() {
  static Shot* s = RenderShot("tracker_second_pass_handheld96", "handheld", 96);
  return *s;
}

// Ray-cast truth of each track: its first observation through the
// generator's camera into the scene.
struct Truth {
  const Shot* s;
  std::map<long long, size_t> frame_index;
  explicit Truth(const Shot& shot) : s(&shot) {
    for (size_t i = 0; i < shot.shot.frames.size(); ++i) frame_index[shot.shot.frames[i].frame] = i;
  }
  bool PointOf(const TrackObservation& o, Eigen::Vector3d* p_W) const {
    const synth::FrameTruth& ft = s->shot.frames[frame_index.at(o.frame)];
    const synth::SynthCamera cam(ft.camera);
    Eigen::Vector3d oc, dc;
    cam.PixelRay(o.u, o.v, &oc, &dc);
    synth::SceneHit hit;
    if (!s->shot.scene.Intersect(ft.T_W_C * oc, ft.T_W_C.so3() * dc, 1e-6, 1e9, &hit)) return false;
    *p_W = hit.p_W;
    return true;
  }
  bool Project(long long frame, const Eigen::Vector3d& p_W, Eigen::Vector2d* uv) const {
    const synth::FrameTruth& ft = s->shot.frames[frame_index.at(frame)];
    return synth::SynthCamera(ft.camera).Project(ft.T_W_C.inverse() * p_W, uv);
  }
};

std::map<long long, TrackObservation> FirstObservations(const std::vector<TrackObservation>& obs) {
  std::map<long long, TrackObservation> first;
  for (const auto& o : obs) first.emplace(o.track, o);  // by frame: the first wins
  return first;
}

// Solves `tracks` (a file) into out_dir; returns the trajectory score
// against truth/camera.csv (yaw + translation gauge: the IMU-aided solve).
TrajectoryScore SolveAndScore(const Shot& s, const std::string& tracks, const std::string& out_dir,
                              SolveResult* res_out) {
  SolveOptions so;
  so.input.tracks_path = tracks;
  SolverInput in;
  auto res = SolveShot(s.dir, so, &in);
  EXPECT_TRUE(res.ok()) << res.error();
  if (!res.ok()) return {};
  EXPECT_TRUE(WriteSolveOutputs(out_dir, in, *res, so).ok());
  *res_out = *res;
  auto est = ReadCameraCsv((fs::path(out_dir) / "camera.csv").string());
  auto truth = ReadCameraCsv((fs::path(s.dir) / "truth" / "camera.csv").string());
  EXPECT_TRUE(est.ok() && truth.ok());
  return AlignAndScore(*est, *truth, AlignMode::kYawTranslation);
}

TEST(SecondPass, RefindsReturningFeaturesKeepsIdsClosesLoops) {
  const Shot& s = HandheldShot();
  const Truth truth(s);
  auto first = TrackShot(s.dir, TestOptions());
  ASSERT_TRUE(first.ok()) << first.error();
  const std::string pass1 = (fs::path(s.dir) / "pass1_tracks.csv").string();
  ASSERT_TRUE(WriteTracksCsv(pass1, first->observations).ok());
  const std::string solve1 = (fs::path(s.dir) / "solve1").string();
  SolveResult r1;
  const TrajectoryScore sc1 = SolveAndScore(s, pass1, solve1, &r1);

  auto scene = ReadSolvedScene(solve1);
  ASSERT_TRUE(scene.ok()) << scene.error();
  auto sp = SecondPass(s.dir, first->observations, *scene, TestOptions());
  ASSERT_TRUE(sp.ok()) << sp.error();
  const SecondPassStats& st = sp->stats;
  std::printf("second pass: %s\n", SecondPassSummary(st).c_str());

  // Re-found observations against the truth projection of their track's point.
  const auto first_obs = FirstObservations(first->observations);
  std::vector<double> err;
  int no_truth = 0, wrong_point = 0;
  for (const auto& o : sp->refound) {
    Eigen::Vector3d p_W;
    Eigen::Vector2d uv;
    if (!truth.PointOf(first_obs.at(o.track), &p_W) || !truth.Project(o.frame, p_W, &uv)) {
      ++no_truth;
      continue;
    }
    const double e = (uv - Eigen::Vector2d(o.u, o.v)).norm();
    err.push_back(e);
    // Another point (a wrong id): 4 x the p95 target, ~40 x the track noise.
    if (e > 2.0) ++wrong_point;
  }
  const double med = Percentile(err, 0.5), p95 = Percentile(err, 0.95);
  std::printf(
      "re-found against truth: %zu observations, median %.4f px, p95 %.4f px, max %.3f px, "
      "%d beyond 2 px, %d without truth\n",
      err.size(), med, p95, Percentile(err, 1.0), wrong_point, no_truth);
  ASSERT_GT(err.size(), 1000u);
  EXPECT_LE(med, 0.1);
  EXPECT_LE(p95, 0.5);
  EXPECT_LE(wrong_point, int(0.01 * double(err.size())));

  // Merges: the merged track's first observation, shifted by the merge's
  // offset (as written), lies on the kept track's truth point seen from the
  // merged track's first frame; a wrong merge is one beyond the merge
  // radius (1 px, ~20 x the track noise), at most 2% of them.
  ASSERT_GT(sp->merges.size(), 0u);
  EXPECT_EQ(st.merged_tracks, (long long)sp->merges.size());
  int merge_bad = 0;
  std::vector<double> merge_err;
  for (const auto& m : sp->merges) {
    EXPECT_LT(m.kept, m.merged);
    Eigen::Vector3d p_kept;
    Eigen::Vector2d uv;
    const TrackObservation& fm = first_obs.at(m.merged);
    if (!truth.PointOf(first_obs.at(m.kept), &p_kept) || !truth.Project(fm.frame, p_kept, &uv)) {
      ++merge_bad;
      continue;
    }
    const double e = (uv - Eigen::Vector2d(fm.u, fm.v)).norm();
    const double es = (uv - Eigen::Vector2d(fm.u, fm.v) - m.offset_px).norm();
    merge_err.push_back(es);
    if (es > 1.0) {
      if (es > 1.0) ++merge_bad;
      std::printf("  merge %lld <- %lld: %d coinciding frames, offset (%.3f, %.3f) spread %.3f, "
                  "first obs of the merged one %.3f px from the kept truth point, %.3f shifted\n",
                  m.kept, m.merged, m.coinciding_frames, m.offset_px.x(), m.offset_px.y(),
                  m.spread_px, e, es);
    }
  }
  std::printf("merges: %zu, merged track vs kept truth point: median %.4f px, max %.3f px, %d bad\n",
              sp->merges.size(), Percentile(merge_err, 0.5), Percentile(merge_err, 1.0), merge_bad);
  EXPECT_LE(merge_bad, int(0.02 * double(sp->merges.size())));

  // Output: ids of the first pass only, merged ids gone, one observation per
  // (frame, track), sorted by frame then track; loops: tracks that reappear
  // after at least 10 frames without an observation.
  std::set<long long> merged;
  for (const auto& m : sp->merges) merged.insert(m.merged);
  std::set<std::pair<long long, long long>> seen;
  std::map<long long, long long> last;
  int loops = 0;
  for (size_t i = 0; i < sp->observations.size(); ++i) {
    const auto& o = sp->observations[i];
    EXPECT_TRUE(first_obs.count(o.track)) << o.track;
    EXPECT_FALSE(merged.count(o.track)) << o.track;
    EXPECT_TRUE(seen.insert({o.frame, o.track}).second) << o.frame << " " << o.track;
    if (i > 0) {
      const auto& p = sp->observations[i - 1];
      EXPECT_TRUE(p.frame < o.frame || (p.frame == o.frame && p.track < o.track));
    }
    auto it = last.find(o.track);
    if (it != last.end() && o.frame - it->second > 10) ++loops;
    last[o.track] = o.frame;
  }
  std::printf("tracks reappearing after > 10 frames: %d\n", loops);
  EXPECT_GT(loops, 0);

  // The solve of the second pass's tracks against the first.
  const std::string pass2 = (fs::path(s.dir) / "pass2_tracks.csv").string();
  ASSERT_TRUE(WriteTracksCsv(pass2, sp->observations).ok());
  SolveResult r2;
  const TrajectoryScore sc2 = SolveAndScore(s, pass2, (fs::path(s.dir) / "solve2").string(), &r2);
  std::printf(
      "solve, first pass: rotation RMSE %.5f deg, position RMSE %.4f mm, %d points, RMS %.4f px\n"
      "solve, second pass: rotation RMSE %.5f deg, position RMSE %.4f mm, %d points, RMS %.4f "
      "px\n",
      sc1.rotation_rmse_deg, 1e3 * sc1.position_rmse_m, r1.landmarks, r1.rms_px,
      sc2.rotation_rmse_deg, 1e3 * sc2.position_rmse_m, r2.landmarks, r2.rms_px);
  EXPECT_EQ(sc2.matched, sc1.matched);
  EXPECT_LE(sc2.rotation_rmse_deg, sc1.rotation_rmse_deg);
  EXPECT_LE(sc2.position_rmse_m, sc1.position_rmse_m);
}

// Per-frame masks (moving actors): a 160 px wide box sweeping across the
// frame, one mask file per frame (mask.%04d.png, the frame number mod
// 10000). No observation lies inside its frame's box, and nothing comes back
// under a track's id after it entered the box; without the mask, features
// are tracked there (so the check can fail). A missing mask file is an error
// naming it; the second pass re-finds nothing inside the masks either.
TEST(TrackerMask, PerFrameMaskSequence) {
  const Shot& s = HandheldShot();
  const fs::path mdir = fs::path(s.dir) / "masks";
  fs::create_directories(mdir);
  const int W = 640, H = 360, box = 160;
  auto box_x0 = [&](long long frame) { return double(frame - 1001) * (W - box) / 95.0; };
  for (const auto& f : s.shot.frames) {
    Image m = Image::Make(W, H, 1, PixelDepth::kU8);
    const int x0 = int(std::lround(box_x0(f.frame)));
    for (int y = 0; y < H; ++y) {
      for (int x = x0; x < std::min(W, x0 + box); ++x) m.u16[size_t(y * W + x)] = 255;
    }
    char name[64];
    std::snprintf(name, sizeof name, "mask.%04d.png", int(f.frame % 10000));
    ASSERT_TRUE(WriteImage((mdir / name).string(), m).ok());
  }
  // Masked in frame f at (u, v): the pixel it rounds to is in the box.
  auto in_box = [&](const TrackObservation& o) {
    const long long x = std::llround(o.u);
    const int x0 = int(std::lround(box_x0(o.frame)));
    return x >= x0 && x < x0 + box;
  };
  TrackOptions o = TestOptions();
  ASSERT_TRUE(ReadMaskFile((mdir / "mask.%04d.png").string(), &o).ok());
  EXPECT_EQ(o.mask_sequence, (mdir / "mask.%04d.png").string());
  auto masked = TrackShot(s.dir, o);
  ASSERT_TRUE(masked.ok()) << masked.error();
  auto plain = TrackShot(s.dir, TestOptions());
  ASSERT_TRUE(plain.ok()) << plain.error();
  int inside_plain = 0, inside_masked = 0, came_back = 0;
  for (const auto& ob : plain->observations) inside_plain += in_box(ob) ? 1 : 0;
  std::map<long long, long long> last;
  for (const auto& ob : masked->observations) {
    inside_masked += in_box(ob) ? 1 : 0;
    auto it = last.find(ob.track);
    if (it != last.end() && ob.frame != it->second + 1) ++came_back;  // a hole in a track
    last[ob.track] = ob.frame;
  }
  std::printf(
      "per-frame mask: %zu observations (%lld tracks ended by the mask, %lld observations "
      "dropped); %d inside the box; without the mask %zu observations, %d inside the box\n",
      masked->observations.size(), masked->stats.mask_cuts,
      masked->stats.mask_observations_dropped, inside_masked, plain->observations.size(),
      inside_plain);
  EXPECT_GT(inside_plain, 1000);
  EXPECT_EQ(inside_masked, 0);
  EXPECT_EQ(came_back, 0);
  // The tracker itself ends features entering their frame's mask (as border
  // ends) and detects outside it, so the free cells fill again: more than
  // 80 % of what the plain run has outside the box is kept (8747 of 25315
  // observations when the mask was applied only to the tracker's output).
  std::printf("tracks ended at the border or mask: %d masked, %d plain\n",
              masked->stats.ended.border, plain->stats.ended.border);
  EXPECT_GT(masked->stats.ended.border, plain->stats.ended.border);
  EXPECT_GT(double(masked->observations.size()),
            0.8 * double(plain->observations.size() - size_t(inside_plain)));

  // The second pass with the same masks (the first solve of the test above,
  // or a fresh one).
  const std::string solve1 = (fs::path(s.dir) / "solve1").string();
  if (!fs::exists(fs::path(solve1) / "points.csv")) {
    const std::string pass1 = (fs::path(s.dir) / "pass1_tracks.csv").string();
    ASSERT_TRUE(WriteTracksCsv(pass1, plain->observations).ok());
    SolveResult r;
    SolveAndScore(s, pass1, solve1, &r);
  }
  auto scene = ReadSolvedScene(solve1);
  ASSERT_TRUE(scene.ok()) << scene.error();
  auto first1 = ReadTracksCsv((fs::path(s.dir) / "pass1_tracks.csv").string());
  ASSERT_TRUE(first1.ok()) << first1.error();
  auto sp = SecondPass(s.dir, *first1, *scene, o);
  ASSERT_TRUE(sp.ok()) << sp.error();
  int refound_inside = 0;
  for (const auto& ob : sp->refound) refound_inside += in_box(ob) ? 1 : 0;
  EXPECT_GT(sp->refound.size(), 1000u);
  EXPECT_EQ(refound_inside, 0);

  // A missing mask frame: an error naming the file.
  const fs::path gone = mdir / "mask.1050.png";
  fs::remove(gone);
  auto bad = TrackShot(s.dir, o);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find(gone.string()), std::string::npos) << bad.error();
  EXPECT_NE(bad.error().find("frame 1050"), std::string::npos) << bad.error();
  // A pattern with two conversions is refused by name.
  TrackOptions two = TestOptions();
  const Status st = ReadMaskFile((mdir / "m%d.%04d.png").string(), &two);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().find("m%d.%04d.png"), std::string::npos) << st.error();
  EXPECT_EQ(MaskPathForFrame("a/m.%04d.png", 1001), "a/m.1001.png");
  EXPECT_EQ(MaskPathForFrame("a/100%%_%d.png", 7), "a/100%_7.png");
}

}  // namespace
}  // namespace pt::tracker
