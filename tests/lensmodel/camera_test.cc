// The per-frame CookeCamera: pixel <-> D numbers, the non-central ray,
// projection (round trip, ray-through-point, failure cases), Jacobians
// (analytic and Jet) against numeric differences, T_B_C numbers, FOV.
#include "lensmodel/camera.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/frames.h"

namespace pt {
namespace {

// The S7/i 32mm sample lens at 3 m (truth/frames_lens.csv of cooke_example).
LensParams S7_32() {
  LensParams p;
  p.d_n = 0.116922129313;
  p.f_mm = 32.0396581556;
  p.cx_mm = -0.041061180102;
  p.cy_mm = -0.0282705634516;
  p.K1 = 0.0186850801133;
  p.K2 = -0.00414896671867;
  p.K3 = 0.000804110874277;
  p.P1 = -3.48793450561e-05;
  p.P2 = -0.00019548665543;
  p.S1_mm = -2.32936638961;
  p.S2_mm = -0.925108922434;
  return p;
}

// A wide, strongly distorted lens with an exaggerated pupil shift.
LensParams Wide() {
  LensParams p;
  p.f_mm = 14.0;
  p.cx_mm = 0.12;
  p.cy_mm = -0.08;
  p.K1 = -0.12;
  p.K2 = 0.03;
  p.K3 = -0.004;
  p.P1 = 0.002;
  p.P2 = -0.0015;
  p.S1_mm = 6.0;
  p.S2_mm = -3.0;
  return p;
}

CookeCamera MakeCamera(const LensParams& p, const CameraOptions& o = CameraOptions()) {
  return CookeCamera(1920, 1080, 0.0165, 45.455, p, 117.9, o);
}

TEST(CookeCamera, PixelToDNumbers) {
  LensParams p;
  p.f_mm = 30;
  p.cx_mm = 0.033;    // 2 px right
  p.cy_mm = -0.0165;  // 1 px up
  const CookeCamera cam(1920, 1080, 0.0165, 45.0, p, 100.0);
  // The lens centre is the image centre (959.5, 539.5) shifted by (cx, cy) / pitch.
  EXPECT_NEAR(cam.PixelToD({961.5, 538.5}).norm(), 0.0, 1e-15);
  EXPECT_NEAR((cam.lens_centre_px() - Eigen::Vector2d(961.5, 538.5)).norm(), 0.0, 1e-12);
  // Top-left pixel centre: X_mm = -959.5 pitch, Y_mm = -539.5 pitch.
  const Eigen::Vector2d d = cam.PixelToD({0, 0});
  EXPECT_NEAR(d.x(), (-959.5 * 0.0165 - 0.033) / 22.5, 1e-15);
  EXPECT_NEAR(d.y(), (-539.5 * 0.0165 + 0.0165) / 22.5, 1e-15);
  const Eigen::Vector2d uv(123.25, 987.5);
  EXPECT_NEAR((cam.DToPixel(cam.PixelToD(uv)) - uv).norm(), 0.0, 1e-12);
  EXPECT_NEAR(cam.f_px(), 30 / 0.0165, 1e-9);
}

TEST(CookeCamera, RayDefinition) {
  const LensParams p = S7_32();
  const CookeCamera cam = MakeCamera(p);
  const Eigen::Vector2d uv(100.0, 900.0);
  const Eigen::Vector2d d = cam.PixelToD(uv);
  const double r2 = d.squaredNorm();
  // Written out independently of the library's helpers.
  const double g = 1 + p.K1 * r2 + p.K2 * r2 * r2 + p.K3 * r2 * r2 * r2;
  const double xu = d.x() * g + p.P1 * (r2 + 2 * d.x() * d.x()) + 2 * p.P2 * d.x() * d.y();
  const double yu = d.y() * g + 2 * p.P1 * d.x() * d.y() + p.P2 * (r2 + 2 * d.y() * d.y());
  const Eigen::Vector3d dir =
      Eigen::Vector3d(xu * 45.455 / 2, yu * 45.455 / 2, p.f_mm).normalized();
  const CameraRay ray = cam.RayFromPixel(uv);
  EXPECT_NEAR((ray.direction_C - dir).norm(), 0.0, 1e-15);
  EXPECT_NEAR(ray.origin_C.x(), 0.0, 0.0);
  EXPECT_NEAR(ray.origin_C.y(), 0.0, 0.0);
  EXPECT_NEAR(ray.origin_C.z(), 1e-3 * (p.S1_mm * r2 + p.S2_mm * r2 * r2), 1e-18);
  EXPECT_LT(ray.origin_C.z(), -1e-3);  // ~ -1.5 mm near the corner: a real effect
  // No pupil shift: central camera.
  CameraOptions o;
  o.pupil_shift = false;
  EXPECT_EQ(MakeCamera(p, o).RayFromPixel(uv).origin_C.norm(), 0.0);
  EXPECT_EQ(MakeCamera(p, o).params().S1_mm, 0.0);
}

// Pixel -> ray -> point at depth -> projection -> pixel, below 1e-6 px, with
// the pupil shift, at depths 0.3 m .. 100 m over the whole image (and a margin
// outside it).
TEST(CookeCamera, RayProjectionRoundTrip) {
  for (const LensParams& p : {S7_32(), Wide()}) {
    const CookeCamera cam = MakeCamera(p);
    double worst = 0;
    int n = 0;
    for (double depth : {0.3, 0.5, 1.0, 3.0, 10.0, 100.0}) {
      for (double v = -40; v <= 1120; v += 23.5) {
        for (double u = -40; u <= 1960; u += 31.25) {
          const CameraRay ray = cam.RayFromPixel({u, v});
          // The point on the ray at C-depth z = depth.
          const double t = (depth - ray.origin_C.z()) / ray.direction_C.z();
          const Eigen::Vector3d p_C = ray.origin_C + t * ray.direction_C;
          Eigen::Vector2d uv;
          ASSERT_TRUE(cam.Project(p_C, &uv)) << u << "," << v << " depth " << depth;
          worst = std::max(worst, (uv - Eigen::Vector2d(u, v)).norm());
          ++n;
        }
      }
    }
    EXPECT_GT(n, 10000);
    EXPECT_LT(worst, 1e-6);
    std::printf("f %.1f mm: ray/projection round trip worst %.3g px over %d points\n", p.f_mm,
                worst, n);
  }
}

// An independent check: the ray of the projected pixel passes through the point.
TEST(CookeCamera, ProjectedPixelRayPassesThroughPoint) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(-0.5, 0.5), uz(0.3, 5.0);
  const CookeCamera cam = MakeCamera(Wide());
  for (int i = 0; i < 2000; ++i) {
    const double z = uz(rng);
    const Eigen::Vector3d p_C(ux(rng) * z, 0.6 * ux(rng) * z, z);
    Eigen::Vector2d uv;
    ASSERT_TRUE(cam.Project(p_C, &uv));
    const CameraRay ray = cam.RayFromPixel(uv);
    const Eigen::Vector3d rel = p_C - ray.origin_C;
    const double dist = (rel - rel.dot(ray.direction_C) * ray.direction_C).norm();
    EXPECT_LT(dist, 1e-12 * z) << i;
    EXPECT_GT(rel.dot(ray.direction_C), 0.0);
  }
}

// The pupil shift matters: close points project differently without it.
TEST(CookeCamera, PupilShiftChangesCloseProjections) {
  CameraOptions off;
  off.pupil_shift = false;
  const CookeCamera with = MakeCamera(S7_32()), without = MakeCamera(S7_32(), off);
  const Eigen::Vector3d p_C(0.2, 0.1, 0.3);  // near the corner, 0.3 m
  Eigen::Vector2d a, b;
  ASSERT_TRUE(with.Project(p_C, &a));
  ASSERT_TRUE(without.Project(p_C, &b));
  const double close = (a - b).norm();
  EXPECT_GT(close, 1.0);  // origin ~2 mm back at r ~ 0.8: several px at 0.3 m
  // The displacement is ~ f_px tan(angle) |z0| / z: 1000 x farther, 1000 x smaller.
  ASSERT_TRUE(with.Project(1000 * p_C, &a));
  ASSERT_TRUE(without.Project(1000 * p_C, &b));
  const double far = (a - b).norm();
  EXPECT_GT(far * 1000, 0.8 * close);
  EXPECT_LT(far * 1000, 1.25 * close);
  std::printf("pupil shift effect: %.4g px at 0.3 m, %.4g px at 300 m\n", close, far);
}

TEST(CookeCamera, ProjectionFailures) {
  const CookeCamera cam = MakeCamera(S7_32());
  Eigen::Vector2d uv;
  EXPECT_FALSE(cam.Project({0.1, 0.1, -1.0}, &uv));  // behind
  EXPECT_FALSE(cam.Project({0.1, 0.1, 0.0}, &uv));   // in the pupil plane
  EXPECT_FALSE(cam.Project({10.0, 0.0, 1.0}, &uv));  // ~84 deg off axis: |d| > 1.5
  EXPECT_FALSE(cam.Project({NAN, 0.0, 1.0}, &uv));
  EXPECT_FALSE(cam.Project({0.0, 0.0, INFINITY}, &uv));
  Eigen::Matrix<double, 2, 3> J;
  EXPECT_TRUE(cam.Project({0.1, 0.1, 1.0}, &uv, &J));
  // Point behind the shifted origin of a lens whose pupil moves forward a lot.
  LensParams p = Wide();
  p.S1_mm = 500.0;  // origin 0.5 m forward at r = 1
  p.S2_mm = 0.0;
  const CookeCamera fwd = MakeCamera(p);
  EXPECT_FALSE(fwd.Project({0.25, 0.0, 0.2}, &uv));
}

// Central differences of the double projection (step 1e-6 m; truncation
// error ~ h^2 |d3 uv / dp3| ~ 1e-12 * 1e5 px/m^3 and rounding ~ 1e-13 px / 1e-6 m
// = 1e-7 px/m; tolerance 1e-4 px/m against entries of 1e3..1e5 px/m).
Eigen::Matrix<double, 2, 3> NumericJacobian(const CookeCamera& cam, const Eigen::Vector3d& p) {
  Eigen::Matrix<double, 2, 3> J;
  const double h = 1e-6;
  for (int j = 0; j < 3; ++j) {
    Eigen::Vector3d a = p, b = p;
    a[j] += h;
    b[j] -= h;
    Eigen::Vector2d ua, ub;
    EXPECT_TRUE(cam.Project(a, &ua) && cam.Project(b, &ub));
    J.col(j) = (ua - ub) / (2 * h);
  }
  return J;
}

TEST(CookeCamera, JacobiansMatchNumericDifferences) {
  using Jet3 = ceres::Jet<double, 3>;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> ux(-0.45, 0.45), uz(0.3, 20.0);
  for (const LensParams& lp : {S7_32(), Wide()}) {
    const CookeCamera cam = MakeCamera(lp);
    for (int i = 0; i < 300; ++i) {
      const double z = uz(rng);
      const Eigen::Vector3d p(ux(rng) * z, 0.5 * ux(rng) * z, z);
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> J;
      ASSERT_TRUE(cam.Project(p, &uv, &J));
      const Eigen::Matrix<double, 2, 3> Jn = NumericJacobian(cam, p);
      EXPECT_LT((J - Jn).norm(), 1e-4) << "analytic vs numeric, z " << z << "\n" << J << "\n" << Jn;
      // Templated projection on Jets.
      const Jet3 pj[3] = {Jet3(p.x(), 0), Jet3(p.y(), 1), Jet3(p.z(), 2)};
      Jet3 uvj[2];
      ASSERT_TRUE(cam.Project(pj, uvj));
      for (int r = 0; r < 2; ++r) {
        EXPECT_NEAR(uvj[r].a, uv[r], 1e-9);
        for (int c = 0; c < 3; ++c) {
          EXPECT_NEAR(uvj[r].v[c], Jn(r, c), 1e-4) << "jet vs numeric";
          EXPECT_NEAR(uvj[r].v[c], J(r, c), 1e-9 * std::max(1.0, std::abs(J(r, c))))
              << "jet vs analytic";
        }
      }
      // The templated projection on double equals the double one.
      const double pd[3] = {p.x(), p.y(), p.z()};
      double uvd[2];
      ASSERT_TRUE(cam.Project(pd, uvd));
      EXPECT_NEAR(uvd[0], uv[0], 1e-9);
      EXPECT_NEAR(uvd[1], uv[1], 1e-9);
    }
  }
}

// Jets through an upstream transform (a pose parameter), as the solver uses it.
TEST(CookeCamera, JetDerivativesThroughPose) {
  using Jet1 = ceres::Jet<double, 1>;
  const CookeCamera cam = MakeCamera(Wide());
  const Eigen::Vector3d p_W(0.3, -0.2, 0.8);
  // p_C = R_z(theta) p_W + (0, 0, s theta): a 1-parameter family.
  auto project = [&](auto theta, auto* uv) {
    using T = std::remove_reference_t<decltype(theta)>;
    const T c = cos(theta), s = sin(theta);
    const T p[3] = {c * p_W.x() - s * p_W.y(), s * p_W.x() + c * p_W.y(), p_W.z() + 0.1 * theta};
    return cam.Project(p, uv);
  };
  const double theta0 = 0.2, h = 1e-6;
  Jet1 uvj[2];
  ASSERT_TRUE(project(Jet1(theta0, 0), uvj));
  double a[2], b[2];
  ASSERT_TRUE(project(theta0 + h, a));
  ASSERT_TRUE(project(theta0 - h, b));
  for (int r = 0; r < 2; ++r) EXPECT_NEAR(uvj[r].v[0], (a[r] - b[r]) / (2 * h), 1e-4);
}

TEST(CookeCamera, BodyToCameraNumbers) {
  // Hand-computed from seed 2.2.2 / ERRATA (digits as printed; tolerance 1e-6
  // covers the printed axis not being exactly unit length).
  const Eigen::Isometry3d T = CameraPoseInBody(0.0, 0.0, 100.0);
  // C origin in FP (0, 0, -0.1); in B: R_FP_B^T (p_FP - t_FP_B).
  const Eigen::Vector3d v(-0.003, 0.034, -0.02);
  const Eigen::Vector3d xb(-0.965558, -0.260188, 0), yb(-0.260188, 0.965558, 0), zb(0, 0, -1);
  const Eigen::Vector3d t_expected(xb.dot(v), yb.dot(v), zb.dot(v));
  EXPECT_NEAR((T.translation() - t_expected).norm(), 0.0, 1e-6);
  EXPECT_NEAR(T.translation().x(), -0.005949718, 1e-6);
  EXPECT_NEAR(T.translation().y(), 0.033609536, 1e-6);
  EXPECT_NEAR(T.translation().z(), 0.02, 1e-12);
  // C axes in B: x_C = x_FP, y_C = -y_FP, z_C = -z_FP.
  Eigen::Matrix3d R_expected;
  R_expected.col(0) = Eigen::Vector3d(xb.x(), yb.x(), zb.x());
  R_expected.col(1) = -Eigen::Vector3d(xb.y(), yb.y(), zb.y());
  R_expected.col(2) = -Eigen::Vector3d(xb.z(), yb.z(), zb.z());
  EXPECT_NEAR((T.linear() - R_expected).norm(), 0.0, 1e-6);
  EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-12);
  // C z (forward) is B z: B z is antiparallel to FP z, which points backwards.
  EXPECT_NEAR((T.linear().col(2) - Eigen::Vector3d(0, 0, 1)).norm(), 0.0, 1e-12);

  // Lens centre offsets: +cx moves C right (FP x), +cy moves it down (FP -y).
  const Eigen::Isometry3d T_FP_C = CameraPoseInFocalPlane(0.5, 0.25, 120.0);
  EXPECT_NEAR((T_FP_C.translation() - Eigen::Vector3d(0.0005, -0.00025, -0.12)).norm(), 0, 1e-15);
  EXPECT_NEAR((T_FP_C.linear() - R_FP_C()).norm(), 0.0, 0.0);
  // The camera's own T_B_C uses its cx, cy and entrance pupil.
  const CookeCamera cam = MakeCamera(S7_32());
  const Eigen::Isometry3d T2 = CameraPoseInBody(S7_32().cx_mm, S7_32().cy_mm, 117.9);
  EXPECT_NEAR((cam.T_B_C().matrix() - T2.matrix()).norm(), 0.0, 1e-15);
}

TEST(CookeCamera, FieldOfViewOfPinhole) {
  LensParams p;
  p.f_mm = 25.0;
  const CookeCamera cam(1920, 1080, 0.0165, 45.0, p, 100.0);
  EXPECT_NEAR(cam.HorizontalFovRad(), 2 * std::atan(1920 * 0.0165 / 2 / 25.0), 1e-12);
  EXPECT_NEAR(cam.VerticalFovRad(), 2 * std::atan(1080 * 0.0165 / 2 / 25.0), 1e-12);
  EXPECT_NEAR(cam.DiagonalFovRad(), 2 * std::atan(std::hypot(1920, 1080) * 0.0165 / 2 / 25.0),
              1e-12);
  // Barrel correction K1 > 0 widens the field (corrected points move out).
  LensParams q = p;
  q.K1 = 0.05;
  EXPECT_GT(CookeCamera(1920, 1080, 0.0165, 45.0, q, 100.0).HorizontalFovRad(),
            cam.HorizontalFovRad());
}

TEST(CookeCamera, PreconditionsThrow) {
  LensParams p = S7_32();
  EXPECT_THROW(CookeCamera(0, 1080, 0.0165, 45.0, p, 100.0), std::invalid_argument);
  EXPECT_THROW(CookeCamera(1920, 1080, -0.0165, 45.0, p, 100.0), std::invalid_argument);
  EXPECT_THROW(CookeCamera(1920, 1080, 0.0165, 0.0, p, 100.0), std::invalid_argument);
  EXPECT_THROW(CookeCamera(1920, 1080, 0.0165, 45.0, p, NAN), std::invalid_argument);
  p.f_mm = -1;
  EXPECT_THROW(CookeCamera(1920, 1080, 0.0165, 45.0, p, 100.0), std::invalid_argument);
  p = S7_32();
  p.K2 = NAN;
  EXPECT_THROW(CookeCamera(1920, 1080, 0.0165, 45.0, p, 100.0), std::invalid_argument);
}

}  // namespace
}  // namespace pt
