// Tracking a rendered synthetic handheld shot (datasets_synth render: the
// exact lens, vignetting, sensor noise) at test size, against truth the
// tracker never sees:
//  - ray-cast truth: each track's first observation is cast through the
//    generator's own camera (SynthCamera, independent of lensmodel/) into the
//    scene; the hit point's exact projection in each later frame is the
//    truth of the track there (every track is scored, not only marks);
//  - eval's ScoreTracks on the tracks that start at a scene point's mark.
// Figures are printed; the thresholds are the issue's.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "datasets_synth/render.h"
#include "datasets_synth/synth.h"
#include "eval/eval.h"
#include "tracker/tracker.h"
#include "tests/tracker/tracker_test_util.h"

namespace pt::tracker {
namespace {

namespace fs = std::filesystem;
using test_util::Percentile;
using test_util::ScoreAgainstRayCast;
using test_util::Scored;
using test_util::RenderShot;
using test_util::Shot;
using test_util::TestOptions;

// The handheld scenario over 96 frames (4 s): the +55 / -40 degree whip pans
// keep their full speed (0.35 s and 0.5 s), with longer walks between them.
const Shot& HandheldShot() {
  static Shot* s = RenderShot("tracker_handheld96", "handheld", 96);
  return *s;
}

// The dolly scenario (96 frames): a slow lateral move with a compensating
// pan, so tracks live for 50 frames and more (the drift test).
const Shot& DollyShot() {
  static Shot* s = RenderShot("tracker_dolly96", "dolly", 96);
  return *s;
}

double MeanLength(const std::vector<TrackObservation>& obs) {
  std::map<long long, int> len;
  for (const auto& o : obs) ++len[o.track];
  return len.empty() ? 0.0 : double(obs.size()) / double(len.size());
}

// The accuracy targets on every track (ray-cast truth) and the
// survival of the whip pans.
TEST(TrackerAccuracy, HandheldAgainstTruth) {
  const Shot& s = HandheldShot();
  auto res = TrackShot(s.dir, TestOptions());
  ASSERT_TRUE(res.ok()) << res.error();
  const auto& st = res->stats;
  EXPECT_TRUE(st.gyro_prediction_used);
  ASSERT_EQ(res->frames.size(), s.shot.frames.size());
  const Scored sc = ScoreAgainstRayCast(s, res->observations);
  ASSERT_GT(sc.err.size(), 5000u);
  const double med = Percentile(sc.err, 0.5), p95 = Percentile(sc.err, 0.95);
  std::printf(
      "handheld 640x360 96 frames: %lld tracks, %lld observations (%.1f per frame), mean length "
      "%.1f, max %d; ended klt %d fb %d appearance %d verification %d border %d; re-anchors "
      "%lld; %lld tracks under %d frames left out; mean |final - prediction| %.2f px\n",
      st.tracks, st.observations, st.mean_features_per_frame, st.mean_track_length,
      st.max_track_length, st.ended.klt_lost, st.ended.forward_backward, st.ended.appearance,
      st.ended.verification, st.ended.border, st.reanchors, st.short_tracks_dropped,
      TestOptions().min_track_length, st.mean_prediction_error_px);
  std::printf(
      "ray-cast truth: %zu observations, median %.4f px, p95 %.4f px, max %.3f px, "
      "no truth %d\n",
      sc.err.size(), med, p95, Percentile(sc.err, 1.0), sc.no_truth);
  EXPECT_LE(med, 0.1);
  EXPECT_LE(p95, 0.5);
  EXPECT_GE(st.mean_track_length, 20.0);
  EXPECT_NEAR(MeanLength(res->observations), st.mean_track_length, 1e-9);
  for (int a0 : {1, 5, 10, 20, 30, 40}) {
    std::vector<double> bin;
    for (const auto& [age, e] : sc.by_age) {
      if (age >= a0 && age < a0 + 5) bin.insert(bin.end(), e.begin(), e.end());
    }
    std::printf("  age %2d-%2d: n %5zu median %.4f p95 %.4f\n", a0, a0 + 4, bin.size(),
                Percentile(bin, 0.5), Percentile(bin, 0.95));
  }

  // eval's ScoreTracks on the tracks that start within 1 px of a scene
  // point's mark. Printed, not a target: at this test size a mark's radius
  // is ~1.3 px (4 px at full resolution), so the corner detected on it sits
  // a few tenths of a pixel off the point (a constant per track, which the
  // ray-cast truth above does not count and the solve absorbs in the point).
  std::vector<eval::TrackRow> rows;
  for (const auto& o : res->observations) rows.push_back({o.frame, o.track, {o.u, o.v}});
  auto cl = eval::ReadTrackRows((fs::path(s.dir) / "truth" / "tracks_clean.csv").string());
  ASSERT_TRUE(cl.ok()) << cl.error();
  const eval::TrackAccuracy acc = eval::ScoreTracks(rows, *cl, 1.0);
  std::printf(
      "ScoreTracks (marks, 1 px association): %d of %d tracks, %d observations, median "
      "%.4f p95 %.4f max %.3f px\n",
      acc.n_tracks_associated, acc.n_tracks, acc.n_observations, acc.median_px, acc.p95_px,
      acc.max_px);
  EXPECT_GT(acc.n_tracks_associated, 20);
}

// Drift: on the longest tracks of the dolly shot (>= 50 frames), the error
// at a track's 50th frame is no larger than at its 5th. A chain of
// frame-to-frame steps of independent error s would grow as sqrt(age), x 3.2
// from age 5 to 50; the allowance here is two standard errors of the
// difference of the two medians (from the spread of the errors themselves).
// Also the accuracy targets on this shot.
TEST(TrackerAccuracy, NoDriftOnLongTracks) {
  const Shot& s = DollyShot();
  auto res = TrackShot(s.dir, TestOptions());
  ASSERT_TRUE(res.ok()) << res.error();
  const Scored sc = ScoreAgainstRayCast(s, res->observations);
  std::vector<double> e5, e50;
  for (const auto& [id, v] : sc.per_track) {
    // v[k]: the error k + 1 frames after the first observation, i.e. at the
    // track's (k + 2)-th frame.
    if (v.size() < 49) continue;
    e5.push_back(v[3]);
    e50.push_back(v[48]);
  }
  const auto& st = res->stats;
  std::printf(
      "dolly 640x360 96 frames: %lld tracks, mean length %.1f, max %d; ray-cast median %.4f p95 "
      "%.4f px\n",
      st.tracks, st.mean_track_length, st.max_track_length, Percentile(sc.err, 0.5),
      Percentile(sc.err, 0.95));
  ASSERT_GE(e5.size(), 30u) << "too few tracks of 50 frames";
  // Standard error of a median: 1.2533 sd / sqrt(n) (normal approximation),
  // sd from the median absolute deviation (1.4826 MAD: the few sliding
  // occlusion junctions below must not widen the allowance).
  auto se_median = [](const std::vector<double>& v) {
    const double m = Percentile(v, 0.5);
    std::vector<double> dev;
    for (double x : v) dev.push_back(std::abs(x - m));
    return 1.2533 * 1.4826 * Percentile(dev, 0.5) / std::sqrt(double(v.size()));
  };
  const double m5 = Percentile(e5, 0.5), m50 = Percentile(e50, 0.5);
  const double allow = 2 * std::hypot(se_median(e5), se_median(e50));
  std::printf(
      "drift on %zu tracks of >= 50 frames: error at the 5th frame median %.4f p95 %.4f, at the "
      "50th median %.4f p95 %.4f px (allowance %.4f)\n",
      e5.size(), m5, Percentile(e5, 0.95), m50, Percentile(e50, 0.95), allow);
  EXPECT_LE(m50, m5 + allow);
  EXPECT_LE(Percentile(sc.err, 0.5), 0.1);
  EXPECT_LE(Percentile(sc.err, 0.95), 0.5);
}

TEST(TrackerAccuracy, GyroPredictionKeepsTracksThroughWhipPans) {
  const Shot& s = HandheldShot();
  auto on = TrackShot(s.dir, TestOptions());
  TrackOptions o = TestOptions();
  o.gyro_prediction = false;
  auto off = TrackShot(s.dir, o);
  ASSERT_TRUE(on.ok() && off.ok());
  EXPECT_FALSE(off->stats.gyro_prediction_used);
  // Survivors: observations that continue a track from the previous frame.
  auto survivors = [](const TrackingResult& r) {
    std::map<long long, long long> last;
    long long n = 0;
    for (const auto& ob : r.observations) {
      auto it = last.find(ob.track);
      if (it != last.end() && it->second == ob.frame - 1) ++n;
      last[ob.track] = ob.frame;
    }
    return n;
  };
  const long long s_on = survivors(*on), s_off = survivors(*off);
  std::printf(
      "gyro prediction on: %lld frame-to-frame survivals, mean length %.1f, %lld tracks\n"
      "gyro prediction off: %lld survivals, mean length %.1f, %lld tracks (%.1f%% fewer "
      "survivals)\n",
      s_on, on->stats.mean_track_length, on->stats.tracks, s_off, off->stats.mean_track_length,
      off->stats.tracks, 100.0 * double(s_on - s_off) / double(s_on));
  EXPECT_LE(s_off, s_on);
  EXPECT_LE(off->stats.mean_track_length, on->stats.mean_track_length);
}

}  // namespace
}  // namespace pt::tracker
