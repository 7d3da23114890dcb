// Shared set-up of the tracker tests that render a synthetic shot at test
// size (accuracy_test.cc, second_pass_test.cc).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "datasets_synth/render.h"
#include "datasets_synth/synth.h"
#include "tracker/tracker.h"

namespace pt::tracker::test_util {

namespace fs = std::filesystem;

// 640 x 360 pixels of 3 x 0.0165 mm: the full sensor's field of view at a
// third of the resolution, flat-textured surfaces (the marks and the
// procedural textures carry the corners). Rendered once into the build
// tree's test_scratch (kept between runs).
struct Shot {
  std::string dir;
  synth::SynthShot shot;
};

inline Shot* RenderShot(const std::string& name, const std::string& scenario, int frames) {
  auto* out = new Shot;
  out->dir = (fs::path(PT_BINARY_DIR) / "test_scratch" / name).string();
  synth::SynthOptions o;
  o.scenario = scenario;
  o.seed = 1;
  o.frames = frames;
  o.width = 640;
  o.height = 360;
  o.pixel_pitch_mm = 3 * 0.0165;
  auto shot = synth::BuildSynthShot(o);
  EXPECT_TRUE(shot.ok()) << shot.error();
  out->shot = std::move(shot.value());
  char last[64];
  std::snprintf(last, sizeof last, "frame_%06lld.png",
                static_cast<long long>(out->shot.frames.back().frame));
  if (!fs::exists(fs::path(out->dir) / "images" / last)) {
    EXPECT_TRUE(synth::WriteSynthShot(out->dir, out->shot).ok());
    synth::RenderOptions r;
    r.seed = o.seed;
    synth::TextureSpec plain;
    plain.kind = synth::TextureKind::kFlat;
    r.textures[synth::kPlainTexture] = plain;
    auto st = synth::RenderShotImages(out->shot, out->shot.scene, r, out->dir);
    EXPECT_TRUE(st.ok()) << st.error();
  }
  return out;
}

// Ray-cast truth (accuracy_test.cc): each track's first observation is cast
// through the generator's own camera into the scene; the hit point's exact
// projection in each later frame is the track's truth there.
struct Scored {
  std::vector<double> err;                    // all observations after the first
  std::map<int, std::vector<double>> by_age;  // age -> errors
  int no_truth = 0;                           // first ray hits nothing / projection fails
  std::map<long long, int> length;
  std::map<long long, std::vector<double>> per_track;  // track -> errors by age 1, 2, ...
};

inline Scored ScoreAgainstRayCast(const Shot& s, const std::vector<TrackObservation>& obs) {
  Scored sc;
  std::map<long long, size_t> frame_index;
  for (size_t i = 0; i < s.shot.frames.size(); ++i) frame_index[s.shot.frames[i].frame] = i;
  std::map<long long, std::pair<long long, Eigen::Vector3d>> point;  // track -> (first frame, p_W)
  std::map<long long, bool> bad;
  for (const auto& o : obs) {
    ++sc.length[o.track];
    const synth::FrameTruth& ft = s.shot.frames[frame_index.at(o.frame)];
    const synth::SynthCamera cam(ft.camera);
    auto it = point.find(o.track);
    if (it == point.end()) {
      Eigen::Vector3d oc, dc;
      cam.PixelRay(o.u, o.v, &oc, &dc);
      const Eigen::Vector3d ow = ft.T_W_C * oc;
      const Eigen::Vector3d dw = ft.T_W_C.so3() * dc;
      synth::SceneHit hit;
      if (!s.shot.scene.Intersect(ow, dw, 1e-6, 1e9, &hit)) {
        bad[o.track] = true;
        ++sc.no_truth;
        point[o.track] = {o.frame, Eigen::Vector3d::Zero()};
      } else {
        point[o.track] = {o.frame, hit.p_W};
      }
      continue;
    }
    if (bad.count(o.track)) continue;
    Eigen::Vector2d uv;
    if (!cam.Project(ft.T_W_C.inverse() * it->second.second, &uv)) {
      ++sc.no_truth;
      continue;
    }
    const double e = (uv - Eigen::Vector2d(o.u, o.v)).norm();
    sc.err.push_back(e);
    sc.by_age[int(o.frame - it->second.first)].push_back(e);
    sc.per_track[o.track].push_back(e);
  }
  return sc;
}

inline TrackOptions TestOptions() {
  TrackOptions o;
  o.target_features = 250;
  o.grid_cols = 8;
  o.grid_rows = 5;
  o.min_distance_px = 8;
  return o;
}

inline double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t k = std::min(v.size() - 1, size_t(q * double(v.size() - 1) + 0.5));
  return v[k];
}

}  // namespace pt::tracker::test_util
