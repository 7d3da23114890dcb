// Shared set-up of the tracker tests that render a synthetic shot at test
// size (accuracy_test.cc, second_pass_test.cc).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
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
