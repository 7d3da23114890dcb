// Scene geometry, the generator's own exact camera, and generated tracks,
// checked through independent paths: lensmodel's CookeCamera (from the
// shot's files through lensmodel's readers) and the scene's ray intersection.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "core/csv.h"
#include "datasets_synth/synth.h"
#include "lensmodel/camera.h"
#include "lensmodel/shot_lens.h"

namespace pt::synth {
namespace {

namespace fs = std::filesystem;
using V3 = Eigen::Vector3d;

TEST(Scene, RectangleHitMissNearestAndSides) {
  Scene s;
  // A wall at y = 5 facing -y, and a nearer one at y = 2 (1 m wide).
  const int far = s.AddRectangle("far", 1, V3(-5, 5, 0), V3::UnitX(), V3::UnitZ(), 10, 3);
  const int near = s.AddRectangle("near", 2, V3(-0.5, 2, 0), V3::UnitX(), V3::UnitZ(), 1, 3);
  EXPECT_LT(s.surfaces()[size_t(far)].Normal().y(), 0);
  SceneHit h;
  // Through the near wall.
  ASSERT_TRUE(s.Intersect(V3(0, 0, 1), V3(0, 1, 0), 0, 1e9, &h));
  EXPECT_EQ(h.surface, near);
  EXPECT_NEAR(h.t, 2.0, 1e-12);
  EXPECT_NEAR(h.u, 0.5, 1e-12);
  EXPECT_NEAR(h.v, 1.0, 1e-12);
  EXPECT_TRUE(h.front);
  // Beside it: the far wall, (u, v) in metres from its corner.
  ASSERT_TRUE(s.Intersect(V3(2, 0, 1.5), V3(0, 2, 0), 0, 1e9, &h));
  EXPECT_EQ(h.surface, far);
  EXPECT_NEAR(h.t, 2.5, 1e-12);  // d not unit: t in units of d
  EXPECT_NEAR(h.u, 7.0, 1e-12);
  EXPECT_NEAR(h.v, 1.5, 1e-12);
  // Above both: nothing; away from them: nothing; t_max respected.
  EXPECT_FALSE(s.Intersect(V3(0, 0, 4), V3(0, 1, 0), 0, 1e9, &h));
  EXPECT_FALSE(s.Intersect(V3(0, 0, 1), V3(0, -1, 0), 0, 1e9, &h));
  EXPECT_FALSE(s.Intersect(V3(0, 0, 1), V3(0, 1, 0), 0, 1.5, &h));
  // From behind the far wall: a hit on its back side.
  ASSERT_TRUE(s.Intersect(V3(0, 8, 1), V3(0, -1, 0), 0, 1e9, &h));
  EXPECT_EQ(h.surface, far);
  EXPECT_FALSE(h.front);
  // Points: visible only from the front and when not blocked.
  const int p_far = s.AddPointOnSurface(far, 5.0, 1.0);   // (0, 5, 1), behind "near"
  const int p_side = s.AddPointOnSurface(far, 8.0, 1.0);  // (3, 5, 1)
  EXPECT_FALSE(s.Visible(s.points()[size_t(p_far)], V3(0, 0, 1)));
  EXPECT_TRUE(s.Visible(s.points()[size_t(p_side)], V3(0, 0, 1)));
  EXPECT_FALSE(s.Visible(s.points()[size_t(p_side)], V3(3, 8, 1)));  // back side
  EXPECT_THROW(s.AddRectangle("bad", 0, V3::Zero(), V3::UnitX(), V3(1, 1, 0), 1, 1),
               std::invalid_argument);
}

TEST(Scene, BoxFacesPointOutwardsAndPointsLieOnSurfaces) {
  Scene s;
  const V3 c(1, 2, 0);
  s.AddBox("b", 100, c, 0.8, 0.6, 1.0, 0.3);
  ASSERT_EQ(s.surfaces().size(), 5u);
  for (const SceneSurface& f : s.surfaces()) {
    const V3 mid = f.PointAt(f.size_u_m / 2, f.size_v_m / 2);
    // Outwards: the face centre plus the normal moves away from the box centre.
    const V3 centre = c + V3(0, 0, 0.5);
    EXPECT_GT((mid + 0.01 * f.Normal() - centre).norm(), (mid - centre).norm()) << f.name;
  }
  Rng rng(3);
  s.SamplePointsOnSurfaces(200, rng);
  ASSERT_EQ(s.points().size(), 200u);
  for (const ScenePoint& p : s.points()) {
    const SceneSurface& f = s.surfaces()[size_t(p.surface)];
    EXPECT_NEAR((p.p_W - f.origin_W).dot(f.Normal()), 0.0, 1e-12);
    EXPECT_GE(p.u, 0);
    EXPECT_LE(p.u, f.size_u_m);
    EXPECT_GE(p.v, 0);
    EXPECT_LE(p.v, f.size_v_m);
  }
}

TEST(SynthCamera, ProjectionInvertsThePixelRay) {
  // The wide lens (strongest distortion and pupil shift) at close focus.
  const SynthLens lens = WideSynthLens18mm().RoundedToFloat32();
  const SynthCamera cam(SynthCameraAtFocus(lens, 300.0, 1920, 1080, 0.0165));
  Rng rng(9);
  for (int i = 0; i < 500; ++i) {
    const double u = Uniform(rng, 0, 1919), v = Uniform(rng, 0, 1079);
    V3 o, d;
    cam.PixelRay(u, v, &o, &d);
    const double depth = Uniform(rng, 0.2, 50.0);
    Eigen::Vector2d uv;
    ASSERT_TRUE(cam.Project(o + depth * d, &uv));
    EXPECT_NEAR(uv.x(), u, 1e-7);
    EXPECT_NEAR(uv.y(), v, 1e-7);
  }
  Eigen::Vector2d uv;
  EXPECT_FALSE(cam.Project(V3(0, 0, -1), &uv));
}

// A written handheld shot (24 frames) and its parsed tracks files.
struct TrackFiles {
  std::string dir;
  SynthShot shot;
  std::map<std::pair<long long, long long>, Eigen::Vector2d> measured, clean;
  std::map<std::pair<long long, long long>, int> outlier;
  std::map<long long, V3> points;
};

const TrackFiles& HandheldFiles() {
  static TrackFiles* files = [] {
    auto* f = new TrackFiles;
    SynthOptions o;
    o.scenario = "handheld";
    o.frames = 24;
    o.seed = 11;
    f->dir = (fs::path(PT_BINARY_DIR) / "synth_test_tmp" / "tracks_handheld").string();
    fs::remove_all(f->dir);
    auto shot = BuildSynthShot(o);
    EXPECT_TRUE(shot.ok()) << shot.error();
    f->shot = *shot;
    EXPECT_TRUE(WriteSynthShot(f->dir, f->shot).ok());
    auto tr = CsvTable::Read(f->dir + "/tracks.csv", {"frame", "track", "u", "v"});
    auto cl =
        CsvTable::Read(f->dir + "/truth/tracks_clean.csv", {"frame", "track", "u", "v", "outlier"});
    auto pts = CsvTable::Read(f->dir + "/truth/points.csv", {"point", "x", "y", "z"});
    EXPECT_TRUE(tr.ok() && cl.ok() && pts.ok());
    for (size_t r = 0; r < tr->rows(); ++r) {
      f->measured[{*tr->GetInt(r, "frame"), *tr->GetInt(r, "track")}] =
          Eigen::Vector2d(*tr->GetDouble(r, "u"), *tr->GetDouble(r, "v"));
    }
    for (size_t r = 0; r < cl->rows(); ++r) {
      const std::pair<long long, long long> k{*cl->GetInt(r, "frame"), *cl->GetInt(r, "track")};
      f->clean[k] = Eigen::Vector2d(*cl->GetDouble(r, "u"), *cl->GetDouble(r, "v"));
      f->outlier[k] = int(*cl->GetInt(r, "outlier"));
    }
    for (size_t r = 0; r < pts->rows(); ++r) {
      f->points[*pts->GetInt(r, "point")] =
          V3(*pts->GetDouble(r, "x"), *pts->GetDouble(r, "y"), *pts->GetDouble(r, "z"));
    }
    return f;
  }();
  return *files;
}

TEST(SynthTracks, CleanTracksAreLensmodelProjectionsOfTheTruth) {
  const TrackFiles& f = HandheldFiles();
  ASSERT_GT(f.clean.size(), 2000u);
  // The independent path: lensmodel's readers of the shot's files and its
  // CookeCamera; truth/camera.csv and truth/points.csv as written.
  auto lens = ShotLens::Load(f.dir);
  ASSERT_TRUE(lens.ok()) << lens.error();
  auto cams = CsvTable::Read(f.dir + "/truth/camera.csv",
                             {"frame", "tx", "ty", "tz", "qw", "qx", "qy", "qz"});
  ASSERT_TRUE(cams.ok());
  std::map<long long, Eigen::Isometry3d> T_W_C;
  for (size_t r = 0; r < cams->rows(); ++r) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(*cams->GetDouble(r, "qw"), *cams->GetDouble(r, "qx"),
                                    *cams->GetDouble(r, "qy"), *cams->GetDouble(r, "qz"))
                     .normalized()
                     .toRotationMatrix();
    T.translation() =
        V3(*cams->GetDouble(r, "tx"), *cams->GetDouble(r, "ty"), *cams->GetDouble(r, "tz"));
    T_W_C[*cams->GetInt(r, "frame")] = T;
  }
  double worst = 0;
  for (const auto& [key, uv] : f.clean) {
    auto cam = lens->CameraAtFrame(key.first);
    ASSERT_TRUE(cam.ok());
    ASSERT_TRUE(f.points.count(key.second)) << "track " << key.second << " has no point";
    const V3 p_C = T_W_C[key.first].inverse() * f.points.at(key.second);
    Eigen::Vector2d ref;
    ASSERT_TRUE(cam->Project(p_C, &ref));
    worst = std::max(worst, (ref - uv).norm());
  }
  // Written with 10 decimals in m for the poses and points, 9 in px: the
  // files limit the agreement to a few 1e-7 px.
  EXPECT_LT(worst, 1e-6) << "largest disagreement " << worst << " px";
  // The same in memory (no file rounding): the two solvers agree to 1e-8 px.
  double worst_mem = 0;
  std::map<long long, const TrackPoint*> point;
  for (const TrackPoint& p : f.shot.tracks.points) point[p.id] = &p;
  size_t k = 0;
  for (const TrackObservation& o : f.shot.tracks.observations) {
    while (f.shot.frames[k].frame != o.frame) ++k;
    auto cam = lens->CameraAtFrame(o.frame);
    Eigen::Vector2d ref;
    ASSERT_TRUE(cam->Project(f.shot.frames[k].T_W_C.inverse() * point.at(o.track)->p_W, &ref));
    worst_mem = std::max(worst_mem, (ref - o.clean).norm());
  }
  EXPECT_LT(worst_mem, 1e-8);
  std::printf(
      "clean tracks vs lensmodel CookeCamera: max %.3g px (files), %.3g px (memory) over "
      "%zu observations\n",
      worst, worst_mem, f.clean.size());
}

TEST(SynthTracks, EveryCleanObservationSeesItsPointFirst) {
  // The pixel's ray (lensmodel's RayFromPixel) hits the scene first at the
  // observed point: not occluded, on the point's front side, and the right
  // point. In-memory truth so that the depth of the hit is exact.
  const TrackFiles& f = HandheldFiles();
  auto lens = ShotLens::Load(f.dir);
  ASSERT_TRUE(lens.ok());
  std::map<long long, const TrackPoint*> point;
  for (const TrackPoint& p : f.shot.tracks.points) point[p.id] = &p;
  size_t k = 0, checked = 0;
  for (const TrackObservation& o : f.shot.tracks.observations) {
    while (f.shot.frames[k].frame != o.frame) ++k;
    const FrameTruth& fr = f.shot.frames[k];
    auto cam = lens->CameraAtFrame(o.frame);
    ASSERT_TRUE(cam.ok());
    const CameraRay ray = cam->RayFromPixel(o.clean);
    const V3 orig = fr.T_W_C * ray.origin_C, dir = fr.T_W_C.so3() * ray.direction_C;
    SceneHit hit;
    ASSERT_TRUE(f.shot.scene.Intersect(orig, dir, 0, 1e9, &hit));
    const V3 p = point.at(o.track)->p_W;
    EXPECT_LT((hit.p_W - p).norm(), 1e-6 * (p - orig).norm())
        << "frame " << o.frame << " track " << o.track;
    EXPECT_TRUE(hit.front);
    ++checked;
  }
  EXPECT_EQ(checked, f.shot.tracks.observations.size());
}

TEST(SynthTracks, NoiseOutliersAndTrackLifetimes) {
  const TrackFiles& f = HandheldFiles();
  const TrackOptions opt;  // the defaults the shot used
  ASSERT_EQ(f.measured.size(), f.clean.size());
  double sum = 0, sum2 = 0;
  size_t n = 0, n_out = 0;
  for (const auto& [key, uv] : f.clean) {
    const Eigen::Vector2d e = f.measured.at(key) - uv;
    if (f.outlier.at(key)) {
      ++n_out;
      // 5-50 px (clamping into the image can only shorten it a little).
      EXPECT_LE(e.norm(), opt.outlier_max_px + 1e-3);
      EXPECT_GE(e.norm(), 0.5);
      continue;
    }
    for (int a = 0; a < 2; ++a) {
      sum += e[a];
      sum2 += e[a] * e[a];
      ++n;
    }
  }
  // Written with 4 decimals: rounding adds (1e-4)^2 / 12 to the variance.
  const double sigma = std::sqrt(sum2 / double(n));
  const double se = opt.noise_px / std::sqrt(2.0 * double(n));  // std error of sigma
  EXPECT_NEAR(sigma, opt.noise_px, 5 * se) << "n " << n;
  EXPECT_NEAR(sum / double(n), 0.0, 5 * opt.noise_px / std::sqrt(double(n)));
  const double m = double(f.clean.size());
  const double p = opt.outlier_fraction;
  EXPECT_NEAR(double(n_out), p * m, 5 * std::sqrt(p * (1 - p) * m)) << n_out;
  // Track ids: each id's frames are one contiguous run (never reused), and
  // every id has a point.
  std::map<long long, std::vector<long long>> frames_of;
  for (const auto& [key, uv] : f.clean) frames_of[key.second].push_back(key.first);
  for (auto& [id, fr] : frames_of) {
    std::sort(fr.begin(), fr.end());
    EXPECT_EQ(fr.back() - fr.front() + 1, (long long)fr.size()) << "track " << id;
    EXPECT_TRUE(f.points.count(id));
  }
  EXPECT_EQ(frames_of.size(), f.points.size());
  // Tracks begin and end inside the shot (whip pans: many leave the frame).
  EXPECT_GT(f.shot.tracks.ended_left_image, 50);
}

}  // namespace
}  // namespace pt::synth
