// 2D feature tracks of a synthetic shot (tracks.csv, truth/tracks_clean.csv,
// truth/points.csv; FORMATS.md).
//
// Per frame k and scene point P (scene.h), the clean observation is the
// exact non-central projection (camera_synth.h) of p_C = T_W_C(k)^-1 p_W.
// P is visible at frame k when
//   - the projection exists (in front of its ray origin, inside the region
//     where the lens correction is one-to-one) and lies inside the image
//     (pixel centres, u in [0, W-1], v in [0, H-1]) with `margin_px`;
//   - the ray origin of that pixel sees P: P is on the front side of its
//     surface and no other surface cuts the segment (Scene::Visible).
// A track is a maximal run of frames in which its point is visible and has
// not dropped out: while a track is alive, each frame ends it with
// probability `dropout_per_frame` (a tracker losing the feature). A track
// ends when its point leaves the frame, is occluded or drops out. Track ids
// are never reused: the first track of point P has id P; a point seen again
// after its track ended (at least `reacquire_gap_frames` later) starts a new
// track with a fresh id (n_points, n_points + 1, ...), written to
// truth/points.csv as a point of its own at the same position.
//
// Measured observation = clean + N(0, noise_px^2) per axis, except a share
// `outlier_fraction` of gross outliers: clean + an offset of uniform length
// in [outlier_min_px, outlier_max_px] in a uniform direction (redrawn up to
// 8 times to stay inside the image, then clamped into it), with no
// Gaussian noise added. Outliers are drawn per observation.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "datasets_synth/random.h"
#include "datasets_synth/scene.h"

namespace pt::synth {

struct TrackOptions {
  double noise_px = 0.3;           // Gaussian sigma per axis, pixels
  double outlier_fraction = 0.02;  // share of gross outliers
  double outlier_min_px = 5.0, outlier_max_px = 50.0;
  double dropout_per_frame = 0.004;  // per alive track and frame
  int reacquire_gap_frames = 12;     // a lost point may start a new track this much later
  double margin_px = 0.0;            // visibility margin inside the image
  bool Check(std::string* why = nullptr) const;
};

struct TrackObservation {
  uint32_t frame = 0;
  int track = 0;
  Eigen::Vector2d clean = Eigen::Vector2d::Zero();     // exact projection, px
  Eigen::Vector2d measured = Eigen::Vector2d::Zero();  // written to tracks.csv
  bool outlier = false;
};

struct TrackPoint {
  int id = 0;           // track id = point id
  int scene_point = 0;  // index in Scene::points()
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
};

struct SynthTracks {
  std::vector<TrackObservation> observations;  // by frame, then track id
  std::vector<TrackPoint> points;              // every point with a track, by id
  std::vector<int> visible_per_frame;          // observations per frame
  int n_tracks = 0, n_outliers = 0;
  int ended_left_image = 0, ended_occluded = 0, ended_dropout = 0;
};

struct FrameTruth;  // synth.h

// The tracks of `frames` over `scene`. Deterministic in rng.
SynthTracks GenerateTracks(const Scene& scene, const std::vector<FrameTruth>& frames,
                           const TrackOptions& options, Rng& rng,
                           const std::function<void(double)>& progress = {});

// The clean projection of one point at one frame; false if not visible
// (the rules above, without drop-out).
bool ProjectVisible(const Scene& scene, const ScenePoint& point, const FrameTruth& frame,
                    double margin_px, Eigen::Vector2d* uv);

}  // namespace pt::synth
