#include "datasets_synth/tracks.h"

#include <algorithm>
#include <cmath>

#include "datasets_synth/synth.h"

namespace pt::synth {

bool TrackOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(noise_px >= 0 && noise_px < 100)) return fail("track noise must be in [0, 100) px");
  if (!(outlier_fraction >= 0 && outlier_fraction <= 1)) {
    return fail("outlier fraction must be in [0, 1]");
  }
  if (!(outlier_min_px >= 0 && outlier_max_px >= outlier_min_px)) {
    return fail("outlier offsets must satisfy 0 <= min <= max");
  }
  if (!(dropout_per_frame >= 0 && dropout_per_frame < 1)) {
    return fail("dropout per frame must be in [0, 1)");
  }
  if (reacquire_gap_frames < 1) return fail("reacquire gap must be >= 1 frame");
  if (!(margin_px >= 0)) return fail("margin must be >= 0");
  return true;
}

bool ProjectVisible(const Scene& scene, const ScenePoint& point, const FrameTruth& frame,
                    double margin_px, Eigen::Vector2d* uv) {
  const SE3d T_C_W = frame.T_W_C.inverse();
  const Eigen::Vector3d p_C = T_C_W * point.p_W;
  if (!(p_C.z() > 0)) return false;
  const SynthCameraParams& c = frame.camera;
  // Cheap pinhole pre-test: far outside the image (by a quarter of its
  // width, more than any distortion of the lens moves a point) is rejected
  // before the Newton solve.
  const double fpx = c.f_mm / c.pixel_pitch_mm;
  const double u0 = fpx * p_C.x() / p_C.z(), v0 = fpx * p_C.y() / p_C.z();
  if (std::abs(u0) > 0.75 * c.width || std::abs(v0) > 0.75 * c.width) return false;
  const SynthCamera camera(c);
  Eigen::Vector2d px;
  if (!camera.Project(p_C, &px)) return false;
  if (!camera.InImage(px, margin_px)) return false;
  // The ray origin of that pixel (pupil shift) in W.
  const Eigen::Vector2d d = camera.PixelToD(px);
  const Eigen::Vector3d o_C(0, 0, SynthPupilShiftMm(c, d.squaredNorm()) * 1e-3);
  if (!scene.Visible(point, frame.T_W_C * o_C)) return false;
  *uv = px;
  return true;
}

SynthTracks GenerateTracks(const Scene& scene, const std::vector<FrameTruth>& frames,
                           const TrackOptions& options, Rng& rng,
                           const std::function<void(double)>& progress) {
  std::string why;
  if (!options.Check(&why)) throw std::invalid_argument("GenerateTracks: " + why);
  SynthTracks out;
  const std::vector<ScenePoint>& sp = scene.points();
  const int n_points = int(sp.size());
  // Per scene point: current track id (-1 none), frame index its last track ended.
  std::vector<int> current(size_t(n_points), -1);
  std::vector<int> ended_at(size_t(n_points), -1000000);
  std::vector<bool> used(size_t(n_points), false);
  int next_id = n_points;
  out.visible_per_frame.assign(frames.size(), 0);

  for (size_t k = 0; k < frames.size(); ++k) {
    const FrameTruth& f = frames[k];
    const int width = f.camera.width, height = f.camera.height;
    for (int i = 0; i < n_points; ++i) {
      const ScenePoint& p = sp[size_t(i)];
      Eigen::Vector2d uv;
      const bool visible = ProjectVisible(scene, p, f, options.margin_px, &uv);
      int& id = current[size_t(i)];
      if (!visible) {
        if (id >= 0) {
          // Why did it end: outside the image, or occluded / back-facing.
          const SE3d T_C_W = f.T_W_C.inverse();
          Eigen::Vector2d px;
          const bool in_image = SynthCamera(f.camera).Project(T_C_W * p.p_W, &px) &&
                                SynthCamera(f.camera).InImage(px, options.margin_px);
          (in_image ? out.ended_occluded : out.ended_left_image)++;
          id = -1;
          ended_at[size_t(i)] = int(k);
        }
        continue;
      }
      if (id >= 0 && Uniform01(rng) < options.dropout_per_frame) {
        out.ended_dropout++;
        id = -1;
        ended_at[size_t(i)] = int(k);
        continue;
      }
      if (id < 0) {
        if (int(k) - ended_at[size_t(i)] < options.reacquire_gap_frames) continue;
        id = used[size_t(i)] ? next_id++ : i;
        used[size_t(i)] = true;
        out.points.push_back({id, i, p.p_W});
      }
      TrackObservation o;
      o.frame = f.frame;
      o.track = id;
      o.clean = uv;
      if (Uniform01(rng) < options.outlier_fraction) {
        o.outlier = true;
        Eigen::Vector2d m = uv;
        for (int attempt = 0; attempt < 8; ++attempt) {
          const double len = Uniform(rng, options.outlier_min_px, options.outlier_max_px);
          const double ang = Uniform(rng, 0, 2 * M_PI);
          m = uv + len * Eigen::Vector2d(std::cos(ang), std::sin(ang));
          if (m.x() >= 0 && m.x() <= width - 1 && m.y() >= 0 && m.y() <= height - 1) break;
        }
        m.x() = std::clamp(m.x(), 0.0, double(width - 1));
        m.y() = std::clamp(m.y(), 0.0, double(height - 1));
        o.measured = m;
        out.n_outliers++;
      } else {
        const double nx = Gaussian(rng), ny = Gaussian(rng);
        o.measured = uv + options.noise_px * Eigen::Vector2d(nx, ny);
      }
      out.observations.push_back(o);
      out.visible_per_frame[k]++;
    }
    // Within a frame: by track id.
    const size_t first = out.observations.size() - size_t(out.visible_per_frame[k]);
    std::sort(
        out.observations.begin() + long(first), out.observations.end(),
        [](const TrackObservation& a, const TrackObservation& b) { return a.track < b.track; });
    if (progress && k % 32 == 0) progress(double(k) / double(frames.size()));
  }
  std::sort(out.points.begin(), out.points.end(),
            [](const TrackPoint& a, const TrackPoint& b) { return a.id < b.id; });
  out.n_tracks = int(out.points.size());
  return out;
}

}  // namespace pt::synth
