// The lens model against the independent writer's sample shots
// (../shared/reference/sample_shots): per-frame parameters (truth/frames_lens.csv),
// T_B_C (truth/body.csv -> truth/camera.csv) and the projection of
// truth/points.csv through truth/camera.csv (truth/tracks_clean.csv).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "core/binary_io.h"
#include "core/csv.h"
#include "lensmodel/shot_lens.h"

namespace pt {
namespace {

const std::string kShots = std::string(PT_SHARED_DIR) + "/reference/sample_shots/";

CsvTable MustRead(const std::string& path) {
  auto t = CsvTable::Read(path);
  if (!t) throw std::runtime_error(t.error());
  return std::move(t).value();
}

double D(const CsvTable& t, size_t r, const std::string& c) {
  auto v = t.GetDouble(r, c);
  if (!v) throw std::runtime_error(v.error());
  return *v;
}

Eigen::Isometry3d PoseRow(const CsvTable& t, size_t r) {
  const Eigen::Quaterniond q(D(t, r, "qw"), D(t, r, "qx"), D(t, r, "qy"), D(t, r, "qz"));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(D(t, r, "tx"), D(t, r, "ty"), D(t, r, "tz"));
  return T;
}

class ReferenceShot : public ::testing::TestWithParam<std::string> {
 protected:
  std::string dir() const { return kShots + GetParam() + "/"; }
};

// frames_lens.csv prints 12 significant digits ("%.12g"); our double
// evaluation of the same float32 coefficients agrees to that print rounding
// (relative 5e-12) plus a few ulp of cubic evaluation: relative 1e-11.
TEST_P(ReferenceShot, PerFrameParametersMatchFramesLens) {
  auto shot = ShotLens::Load(dir());
  ASSERT_TRUE(shot.ok()) << shot.error();
  const CsvTable t = MustRead(dir() + "truth/frames_lens.csv");
  ASSERT_EQ(t.rows(), shot->frames().size());
  double max_rel = 0;
  for (size_t r = 0; r < t.rows(); ++r) {
    const long long frame = *t.GetInt(r, "frame");
    auto p = shot->ParamsAtFrame(frame);
    ASSERT_TRUE(p.ok()) << p.error();
    const std::map<std::string, double> ours = {{"d_n", p->d_n},  {"f", p->f_mm},  {"cx", p->cx_mm},
                                                {"cy", p->cy_mm}, {"K1", p->K1},   {"K2", p->K2},
                                                {"K3", p->K3},    {"P1", p->P1},   {"P2", p->P2},
                                                {"S1", p->S1_mm}, {"S2", p->S2_mm}};
    for (const auto& [name, value] : ours) {
      const double truth = D(t, r, name);
      max_rel = std::max(max_rel, std::abs(value - truth) / std::abs(truth));
      EXPECT_NEAR(value, truth, 1e-11 * std::abs(truth))
          << GetParam() << " frame " << frame << " " << name;
    }
    auto row = shot->LensRowForFrame(frame);
    ASSERT_TRUE(row.ok());
    EXPECT_EQ(row->entrance_pupil_mm, D(t, r, "entrance_pupil_mm"));
  }
  std::printf("%s: frames_lens.csv max relative deviation %.3g\n", GetParam().c_str(), max_rel);
}

// The lens file holds exactly the float32 values of the writer's coefficients.
TEST_P(ReferenceShot, LensFileMatchesWriterCoefficients) {
  auto lens = ReadLensData(dir() + "lens_distortion.bin");
  ASSERT_TRUE(lens.ok()) << lens.error();
  std::ifstream in(dir() + "truth/params.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(lens->S_min_mm, double(float(j["lens"]["S_min"].get<double>())));
  EXPECT_EQ(lens->a_nom_mm, double(float(j["lens"]["a_nom"].get<double>())));
  for (int p = 0; p < kLensNumParams; ++p) {
    const auto& c = j["lens"]["poly"][LensParamName(p)];
    ASSERT_EQ(c.size(), 4u);
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ(lens->poly[p][k], double(float(c[k].get<double>()))) << LensParamName(p) << k;
    }
  }
}

// T_W_C = T_W_B T_B_C. camera.csv and body.csv print translations with 10
// decimals (rounding 5e-11 m) and quaternions with 12 (5e-13): composed
// error bound ~1e-10 m and ~2e-12 rad; tolerances 2e-10 m and 1e-11.
TEST_P(ReferenceShot, BodyToCameraReproducesCameraCsv) {
  auto shot = ShotLens::Load(dir());
  ASSERT_TRUE(shot.ok()) << shot.error();
  const CsvTable body = MustRead(dir() + "truth/body.csv");
  const CsvTable cam = MustRead(dir() + "truth/camera.csv");
  ASSERT_EQ(body.rows(), cam.rows());
  double max_dt = 0, max_dR = 0;
  for (size_t r = 0; r < body.rows(); ++r) {
    const long long frame = *body.GetInt(r, "frame");
    ASSERT_EQ(frame, *cam.GetInt(r, "frame"));
    auto camera = shot->CameraAtFrame(frame);
    ASSERT_TRUE(camera.ok()) << camera.error();
    const Eigen::Isometry3d T_W_C = PoseRow(body, r) * camera->T_B_C();
    const Eigen::Isometry3d truth = PoseRow(cam, r);
    const double dt = (T_W_C.translation() - truth.translation()).norm();
    const double dR = (T_W_C.linear() - truth.linear()).norm();
    EXPECT_LT(dt, 2e-10) << frame;
    EXPECT_LT(dR, 1e-11) << frame;
    max_dt = std::max(max_dt, dt);
    max_dR = std::max(max_dR, dR);
  }
  std::printf("%s: T_W_B T_B_C vs camera.csv: max %.3g m, %.3g (rotation)\n", GetParam().c_str(),
              max_dt, max_dR);
}

// Every observation of truth/tracks_clean.csv (the noise-free projection;
// rows flagged `outlier` are the observations the writer displaced in
// tracks.csv, their clean position is still the projection) is reproduced
// by projecting truth/points.csv through truth/camera.csv, below 1e-6 px.
TEST_P(ReferenceShot, ProjectionReproducesCleanTracks) {
  auto shot = ShotLens::Load(dir());
  ASSERT_TRUE(shot.ok()) << shot.error();
  const CsvTable cam = MustRead(dir() + "truth/camera.csv");
  const CsvTable pts = MustRead(dir() + "truth/points.csv");
  const CsvTable tracks = MustRead(dir() + "truth/tracks_clean.csv");
  std::map<long long, Eigen::Isometry3d> T_C_W;
  for (size_t r = 0; r < cam.rows(); ++r)
    T_C_W[*cam.GetInt(r, "frame")] = PoseRow(cam, r).inverse();
  std::map<long long, Eigen::Vector3d> p_W;
  for (size_t r = 0; r < pts.rows(); ++r) {
    p_W[*pts.GetInt(r, "point")] = Eigen::Vector3d(D(pts, r, "x"), D(pts, r, "y"), D(pts, r, "z"));
  }
  std::map<long long, CookeCamera> cameras;
  for (const auto& row : shot->frames())
    cameras.emplace(row.frame, *shot->CameraAtFrame(row.frame));

  double max_err = 0, max_err_outlier = 0;
  size_t n = 0, n_outlier = 0, n_fail = 0;
  for (size_t r = 0; r < tracks.rows(); ++r) {
    const long long frame = *tracks.GetInt(r, "frame");
    const long long track = *tracks.GetInt(r, "track");
    const bool outlier = *tracks.GetInt(r, "outlier") != 0;
    ASSERT_TRUE(T_C_W.count(frame) && p_W.count(track) && cameras.count(frame)) << "row " << r;
    const Eigen::Vector3d p_C = T_C_W[frame] * p_W[track];
    Eigen::Vector2d uv;
    if (!cameras.at(frame).Project(p_C, &uv)) {
      ++n_fail;
      continue;
    }
    const double err = (uv - Eigen::Vector2d(D(tracks, r, "u"), D(tracks, r, "v"))).norm();
    (outlier ? max_err_outlier : max_err) = std::max(outlier ? max_err_outlier : max_err, err);
    ++(outlier ? n_outlier : n);
  }
  EXPECT_EQ(n_fail, 0u);
  EXPECT_GT(n, 1000u);
  EXPECT_GT(n_outlier, 0u);
  EXPECT_LT(max_err, 1e-6) << GetParam() << ": " << n << " inlier rows";
  EXPECT_LT(max_err_outlier, 1e-6) << GetParam() << ": " << n_outlier << " outlier rows";
  std::printf("%s: %zu inlier + %zu outlier rows, max error %.3g / %.3g px\n", GetParam().c_str(),
              n, n_outlier, max_err, max_err_outlier);
}

INSTANTIATE_TEST_SUITE_P(Shots, ReferenceShot, ::testing::Values("cooke_example", "handheld_48"));

}  // namespace
}  // namespace pt
