// Brown-Conrady correction (seed 15, ERRATA 1), its analytic Jacobian, the
// Newton inverse, the valid region, and OpenCV as an external oracle.
#include "lensmodel/distortion.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <random>
#include <vector>

#include "lensmodel/camera.h"

namespace pt {
namespace {

// Coefficient sets: the two sample lenses at their shot focus (truth/frames_lens.csv
// of ../shared/reference/sample_shots) and a strong barrel/tangential set.
const DistortionCoeffs kS7_32 = {0.0186850801133, -0.00414896671867, 0.000804110874277,
                                 -3.48793450561e-05, -0.00019548665543};
const DistortionCoeffs kS7_25 = {0.0267293383975, -0.00767236379827, 0.00119677474162,
                                 -0.00011148501472, -8.06881383531e-06};
const DistortionCoeffs kStrong = {-0.12, 0.03, -0.004, 0.002, -0.0015};

std::vector<DistortionCoeffs> AllCoeffs() { return {kS7_32, kS7_25, kStrong}; }

TEST(Distortion, CorrectionMatchesSeedFormulaWritten) {
  // The seed formula written out independently (with ERRATA 1: y' uses y).
  const DistortionCoeffs k = kStrong;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-0.9, 0.9);
  for (int i = 0; i < 200; ++i) {
    const double x = u(rng), y = u(rng);
    const double r2 = x * x + y * y;
    const double rad = 1 + k.K1 * r2 + k.K2 * std::pow(r2, 2) + k.K3 * std::pow(r2, 3);
    const double xe = x * rad + k.P1 * (r2 + 2 * x * x) + 2 * k.P2 * x * y;
    const double ye = y * rad + 2 * k.P1 * x * y + k.P2 * (r2 + 2 * y * y);
    double xu, yu;
    CorrectDistortion(x, y, k, &xu, &yu);
    EXPECT_NEAR(xu, xe, 1e-15);
    EXPECT_NEAR(yu, ye, 1e-15);
  }
}

TEST(Distortion, AnalyticJacobianMatchesJets) {
  using J2 = ceres::Jet<double, 2>;
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const auto& k : AllCoeffs()) {
    for (int i = 0; i < 500; ++i) {
      const Eigen::Vector2d d(u(rng), u(rng));
      const J2 x(d.x(), 0), y(d.y(), 1);
      J2 xu, yu;
      CorrectDistortion(x, y, k, &xu, &yu);
      Eigen::Vector2d c;
      const Eigen::Matrix2d J = CorrectDistortionJacobian(d, k, &c);
      EXPECT_NEAR(c.x(), xu.a, 1e-15);
      EXPECT_NEAR(c.y(), yu.a, 1e-15);
      for (int j = 0; j < 2; ++j) {
        EXPECT_NEAR(J(0, j), xu.v[j], 1e-14);
        EXPECT_NEAR(J(1, j), yu.v[j], 1e-14);
      }
    }
  }
}

TEST(Distortion, ValidRadiusOfPureRadialMatchesClosedForm) {
  // K1 only: det J = g (g + 2 r^2 g'), g = 1 + K1 r^2, g' = K1 (d g / d r^2):
  // (1 + K1 s)(1 + 3 K1 s) = kMinJacobianDet, s = r^2, smallest root.
  const double K1 = -0.5;
  const double a = 3 * K1 * K1, b = 4 * K1, c = 1 - kMinJacobianDet;
  const double s = (-b - std::sqrt(b * b - 4 * a * c)) / (2 * a);
  DistortionCoeffs k;
  k.K1 = K1;
  EXPECT_NEAR(ValidRadius(k, 5.0), std::sqrt(s), 1e-9);
  // Identity: capped.
  EXPECT_EQ(ValidRadius(DistortionCoeffs(), 1.5), 1.5);
  // The real lenses are monotone beyond the cap.
  EXPECT_EQ(ValidRadius(kS7_32), kDefaultMaxRadiusD);
}

TEST(Distortion, InverseRoundTripOnDenseDisc) {
  for (const auto& k : AllCoeffs()) {
    const double R = ValidRadius(k);
    double worst = 0;
    int n = 0;
    for (double y = -R; y <= R; y += 0.005) {
      for (double x = -R; x <= R; x += 0.005) {
        const Eigen::Vector2d d(x, y);
        if (d.norm() > R) continue;
        Eigen::Vector2d u, back;
        CorrectDistortion(x, y, k, &u.x(), &u.y());
        ASSERT_TRUE(InvertCorrection(u, k, R, &back)) << x << " " << y;
        worst = std::max(worst, (back - d).norm());
        ++n;
      }
    }
    EXPECT_GT(n, 10000);
    EXPECT_LT(worst, 1e-14);  // D units (x 1400 px per D unit: < 2e-11 px)
  }
}

TEST(Distortion, InverseFailsOutsideValidRegion) {
  DistortionCoeffs k;
  k.K1 = -0.5;
  const double R = ValidRadius(k, 5.0);  // ~0.786
  Eigen::Vector2d d;
  // Inside: fine.
  Eigen::Vector2d u;
  CorrectDistortion(0.7, 0.0, k, &u.x(), &u.y());
  EXPECT_TRUE(InvertCorrection(u, k, R, &d));
  EXPECT_NEAR(d.x(), 0.7, 1e-14);
  // The radial map r (1 - 0.5 r^2) peaks at r = 0.816 (value 0.544): targets
  // beyond have no preimage; targets whose preimage is outside R are rejected.
  EXPECT_FALSE(InvertCorrection(Eigen::Vector2d(0.6, 0.0), k, R, &d));
  CorrectDistortion(0.8, 0.0, k, &u.x(), &u.y());
  EXPECT_FALSE(InvertCorrection(u, k, R, &d));
  EXPECT_FALSE(InvertCorrection(Eigen::Vector2d(NAN, 0.0), k, R, &d));
  EXPECT_FALSE(InvertCorrection(Eigen::Vector2d(1e300, 0.0), kS7_32, 1.5, &d));
}

// Every pixel of a 1920x1080 image: distorted -> corrected -> inverse and
// undistorted -> inverse -> corrected, below 1e-9 px.
TEST(Distortion, PixelRoundTripWholeImage) {
  for (const auto& k : AllCoeffs()) {
    LensParams p;
    p.f_mm = 32.0;
    p.cx_mm = -0.041;
    p.cy_mm = -0.028;
    p.K1 = k.K1;
    p.K2 = k.K2;
    p.K3 = k.K3;
    p.P1 = k.P1;
    p.P2 = k.P2;
    const CookeCamera cam(1920, 1080, 0.0165, 45.455, p, 117.9);
    double worst_a = 0, worst_b = 0;
    for (int v = 0; v < cam.height(); ++v) {
      for (int u = 0; u < cam.width(); ++u) {
        const Eigen::Vector2d uv(u, v);
        Eigen::Vector2d back;
        ASSERT_TRUE(cam.DistortPixel(cam.UndistortPixel(uv), &back)) << u << "," << v;
        worst_a = std::max(worst_a, (back - uv).norm());
        ASSERT_TRUE(cam.DistortPixel(uv, &back)) << u << "," << v;
        worst_b = std::max(worst_b, (cam.UndistortPixel(back) - uv).norm());
      }
    }
    EXPECT_LT(worst_a, 1e-9);
    EXPECT_LT(worst_b, 1e-9);
    std::printf("K1 %g: whole-image round trips, worst %.3g px / %.3g px\n", k.K1, worst_a,
                worst_b);
  }
}

// OpenCV's (k1, k2, p1, p2, k3) model maps UNDISTORTED normalised points to
// DISTORTED ones with the same polynomial form as the seed's correction, with
// the tangential terms swapped. Our CORRECTION (measured -> corrected) is
// therefore exactly cv::projectPoints' distortion step applied to our measured
// D point as its "undistorted normalised" input, with distCoeffs
// [K1, K2, P2, P1, K3] and an identity camera; and cv::undistortPoints (tight
// criterion) applied to our corrected point inverts it, i.e. agrees with our
// Newton inverse.
cv::Mat OpenCvCoeffs(const DistortionCoeffs& k, bool swap = true) {
  return (cv::Mat_<double>(1, 5) << k.K1, k.K2, swap ? k.P2 : k.P1, swap ? k.P1 : k.P2, k.K3);
}

std::vector<Eigen::Vector2d> GridPoints(double R, double step) {
  std::vector<Eigen::Vector2d> pts;
  for (double y = -R; y <= R; y += step) {
    for (double x = -R; x <= R; x += step) {
      if (std::hypot(x, y) <= R) pts.emplace_back(x, y);
    }
  }
  return pts;
}

TEST(DistortionOracle, CorrectionEqualsOpenCvProjectPoints) {
  for (const auto& k : AllCoeffs()) {
    const auto pts = GridPoints(1.0, 0.05);
    std::vector<cv::Point3d> obj;
    for (const auto& d : pts) obj.emplace_back(d.x(), d.y(), 1.0);
    const cv::Mat K = cv::Mat::eye(3, 3, CV_64F), zero = cv::Mat::zeros(3, 1, CV_64F);
    std::vector<cv::Point2d> img, img_unswapped;
    cv::projectPoints(obj, zero, zero, K, OpenCvCoeffs(k), img);
    cv::projectPoints(obj, zero, zero, K, OpenCvCoeffs(k, false), img_unswapped);
    double worst = 0, worst_unswapped = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
      Eigen::Vector2d c;
      CorrectDistortion(pts[i].x(), pts[i].y(), k, &c.x(), &c.y());
      worst = std::max(worst, (c - Eigen::Vector2d(img[i].x, img[i].y)).norm());
      worst_unswapped = std::max(
          worst_unswapped, (c - Eigen::Vector2d(img_unswapped[i].x, img_unswapped[i].y)).norm());
    }
    EXPECT_LT(worst, 1e-14);
    std::printf("K1 %g: correction vs projectPoints %.3g, unswapped %.3g (D units)\n", k.K1, worst,
                worst_unswapped);
    // The unswapped mapping is measurably different (tangential terms ~1e-4).
    EXPECT_GT(worst_unswapped, 1e-6);
  }
}

TEST(DistortionOracle, NewtonInverseEqualsOpenCvUndistortPointsIter) {
  for (const auto& k : AllCoeffs()) {
    const auto pts = GridPoints(1.0, 0.05);
    std::vector<cv::Point2d> corrected;
    for (const auto& d : pts) {
      Eigen::Vector2d c;
      CorrectDistortion(d.x(), d.y(), k, &c.x(), &c.y());
      corrected.emplace_back(c.x(), c.y());
    }
    const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
    std::vector<cv::Point2d> inv;
    cv::undistortPoints(
        corrected, inv, K, OpenCvCoeffs(k), cv::noArray(), cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-14));
    double worst_cv = 0, worst_ours = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
      Eigen::Vector2d ours;
      ASSERT_TRUE(InvertCorrection(Eigen::Vector2d(corrected[i].x, corrected[i].y), k,
                                   ValidRadius(k), &ours));
      worst_cv = std::max(worst_cv, (ours - Eigen::Vector2d(inv[i].x, inv[i].y)).norm());
      worst_ours = std::max(worst_ours, (ours - pts[i]).norm());
    }
    EXPECT_LT(worst_ours, 1e-14);
    // OpenCV's fixed-point iteration stops at an image-space error of 1e-14.
    EXPECT_LT(worst_cv, 1e-12);
    std::printf("K1 %g: Newton vs undistortPointsIter %.3g, round trip %.3g (D units)\n", k.K1,
                worst_cv, worst_ours);
  }
}

TEST(PupilShift, Formula) {
  EXPECT_DOUBLE_EQ(PupilShiftMm(0.25, -2.0, 0.5), -2.0 * 0.25 + 0.5 * 0.0625);
  EXPECT_EQ(PupilShiftMm(0.0, -2.0, 0.5), 0.0);
}

}  // namespace
}  // namespace pt
