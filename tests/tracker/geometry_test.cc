// Unit tests of the tracker's pieces: the epipolar residual with a known
// rotation (against its definition and autodiff-free geometry), the 2-point
// RANSAC for the translation direction, and the template alignment on a
// synthetic shifted image with gain and bias.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "tracker/epipolar.h"
#include "tracker/template_align.h"

namespace pt::tracker {
namespace {

Eigen::Vector3d RandomUnit(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
}

// Two cameras: C2 = C1 rotated by R_C1_C2 and moved by t_C1 (C2's origin in C1).
TEST(Epipolar, StaticPointsHaveZeroResidualOthersDoNot) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  const Eigen::Matrix3d R_C1_C2 =
      Eigen::AngleAxisd(0.2, Eigen::Vector3d(0.3, 1, 0.1).normalized()).toRotationMatrix();
  const Eigen::Vector3d t_C1(0.1, -0.02, 0.05);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p_C1(u(rng), u(rng), 3 + 2 * u(rng));
    const Eigen::Vector3d d1 = p_C1.normalized();
    const Eigen::Vector3d p_C2 = R_C1_C2.transpose() * (p_C1 - t_C1);
    const Eigen::Vector3d e = R_C1_C2 * p_C2.normalized();
    EXPECT_NEAR(EpipolarPlaneResidual<double>(d1, e, t_C1.normalized()), 0.0, 1e-12);
    // Moving the point off the epipolar plane by a known angle: the residual
    // equals that angle.
    const Eigen::Vector3d n = d1.cross(t_C1).normalized();
    const double ang = 1e-3 * (1 + u(rng));
    const Eigen::Vector3d e_off = (e + std::tan(ang) * n).normalized();
    // e is in the plane: e_off leaves it by the angle ang, and the residual
    // is the sine of that angle.
    EXPECT_NEAR(std::abs(EpipolarPlaneResidual<double>(d1, e_off, t_C1.normalized())),
                std::sin(ang), 1e-12);
  }
  // Bound: |r(t)| <= angle(d1, e) for any t.
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d d1 = RandomUnit(rng);
    const Eigen::Vector3d e = (d1 + 0.01 * RandomUnit(rng)).normalized();
    const double angle = std::acos(std::min(1.0, d1.dot(e)));
    EXPECT_LE(std::abs(EpipolarPlaneResidual<double>(d1, e, RandomUnit(rng))), angle + 1e-12);
  }
}

TEST(Epipolar, RansacFindsTheTranslationAndTheOutliers) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const Eigen::Matrix3d R_C1_C2 =
      Eigen::AngleAxisd(0.05, Eigen::Vector3d(0, 1, 0.2).normalized()).toRotationMatrix();
  const Eigen::Vector3d t_C1(0.03, 0.01, 0.02);
  std::vector<Eigen::Vector3d> d1, e;
  std::vector<bool> outlier;
  const double f_px = 1000, noise_px = 0.05, thr = 1.0 / f_px;
  std::normal_distribution<double> g(0, noise_px / f_px);
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d p_C1(u(rng), 0.6 * u(rng), 2 + 6 * (u(rng) + 1));
    const Eigen::Vector3d p_C2 = R_C1_C2.transpose() * (p_C1 - t_C1);
    Eigen::Vector3d e_i = R_C1_C2 * p_C2.normalized();
    e_i = (e_i + Eigen::Vector3d(g(rng), g(rng), g(rng))).normalized();
    const bool out = i % 10 == 0;
    if (out) e_i = (e_i + 0.01 * RandomUnit(rng)).normalized();  // ~10 px jump
    d1.push_back(p_C1.normalized());
    e.push_back(e_i);
    outlier.push_back(out);
  }
  VerifyOptions vo;
  vo.max_residual_rad = thr;
  const RotationVerification v = VerifyWithRotation(d1, e, vo);
  EXPECT_GT(std::abs(v.t.dot(t_C1.normalized())), 0.99);
  int wrong = 0;
  for (size_t i = 0; i < d1.size(); ++i) wrong += (v.inlier[i] != 0) == outlier[i];
  // An outlier jump that happens to lie along its epipolar line passes:
  // the chance is ~thr / 0.01 per outlier (30 outliers).
  EXPECT_LE(wrong, 3);
}

// Pure rotation: every pair but one has no parallax; the lone mover cannot
// vote for a translation of its own and is flagged.
TEST(Epipolar, PureRotationKeepsInliersRejectsJumps) {
  std::mt19937 rng(7);
  std::vector<Eigen::Vector3d> d1, e;
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d d = (Eigen::Vector3d(0, 0, 1) + 0.4 * RandomUnit(rng)).normalized();
    d1.push_back(d);
    e.push_back(i == 7 ? (d + 0.02 * RandomUnit(rng)).normalized() : d);
  }
  VerifyOptions vo;
  vo.max_residual_rad = 1e-3;
  const RotationVerification v = VerifyWithRotation(d1, e, vo);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(v.inlier[size_t(i)] != 0, i != 7) << i;
}

// Pure rotation seen through a gyro rotation that is off by 3 mrad (about
// 2 px at f = 700 px): the rotation correction takes it out, every static
// pair stays an inlier at 0.5 mrad, jumps of 5-8 mrad in random directions
// are flagged, and no translation is claimed.
TEST(Epipolar, PureRotationWithGyroErrorIsCorrected) {
  std::mt19937 rng(11);
  const Eigen::Vector3d err(0.002, -0.0015, 0.0015);  // |err| = 2.9 mrad
  const Eigen::Matrix3d R_err = SO3d::exp(err).matrix();
  std::normal_distribution<double> g(0, 0.05 / 700.0);
  std::vector<Eigen::Vector3d> d1, e;
  std::vector<bool> jump;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d d = (Eigen::Vector3d(0, 0, 1) + 0.4 * RandomUnit(rng)).normalized();
    Eigen::Vector3d ei = R_err.transpose() * d;  // measured with the wrong rotation
    ei = (ei + Eigen::Vector3d(g(rng), g(rng), g(rng))).normalized();
    const bool j = i % 25 == 3;
    if (j) {
      const Eigen::Vector3d n = RandomUnit(rng).cross(ei).normalized();
      ei = (ei + std::uniform_real_distribution<double>(0.005, 0.008)(rng) * n).normalized();
    }
    d1.push_back(d);
    e.push_back(ei);
    jump.push_back(j);
  }
  VerifyOptions vo;
  vo.max_residual_rad = 0.5e-3;
  const RotationVerification v = VerifyWithRotation(d1, e, vo);
  EXPECT_FALSE(v.translation);
  // The correction: Exp(theta) R_err^T = I to the noise (0.05 px / 700 px
  // per pair over ~190 pairs: ~1e-5 rad).
  EXPECT_LT((SO3d::exp(v.theta).matrix() * R_err.transpose() - Eigen::Matrix3d::Identity()).norm(),
            1e-4);
  for (size_t i = 0; i < d1.size(); ++i) EXPECT_EQ(v.inlier[i] != 0, !jump[i]) << i;
}

// A smooth random image, its shifted copy with gain and bias; alignment
// recovers the shift.
std::vector<float> SmoothImage(int w, int h, double dx, double dy, double gain, double bias) {
  std::vector<float> im(size_t(w * h));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double X = x - dx, Y = y - dy;
      const double v = 100 + 40 * std::sin(0.31 * X + 0.2 * Y) +
                       30 * std::cos(0.17 * X - 0.43 * Y) + 20 * std::sin(0.05 * X * 0.7 + 0.6 * Y);
      im[size_t(y * w + x)] = float(gain * v + bias);
    }
  }
  return im;
}

TEST(TemplateAlign, RecoversShiftGainBias) {
  const int w = 80, h = 60;
  const std::vector<float> ref = SmoothImage(w, h, 0, 0, 1, 0);
  const FloatPlane ref_plane{w, h, ref.data()};
  FeatureTemplate tpl;
  const Eigen::Vector2d f(40.3, 30.6);
  ASSERT_TRUE(MakeTemplate(ref_plane, f, 7, &tpl));
  for (double dx : {-1.3, 0.0, 0.45}) {
    for (double dy : {-0.7, 0.25, 1.1}) {
      const std::vector<float> cur = SmoothImage(w, h, dx, dy, 1.2, -8);
      const FloatPlane cur_plane{w, h, cur.data()};
      const AlignResult a = AlignTemplate(tpl, cur_plane, f + Eigen::Vector2d(dx, dy) * 0.3, 20);
      ASSERT_TRUE(a.ok);
      // Bilinear interpolation of a smooth image: the error is the
      // interpolation error of curvature ~0.1 per px^2 on a 60-unit signal.
      EXPECT_NEAR(a.p.x(), f.x() + dx, 0.02) << dx << " " << dy;
      EXPECT_NEAR(a.p.y(), f.y() + dy, 0.02) << dx << " " << dy;
      EXPECT_GT(a.ncc, 0.99);
    }
  }
  // Integer shifts: no interpolation, so gain, bias and position are exact
  // up to the float samples.
  for (const Eigen::Vector2d& s : {Eigen::Vector2d(2, -1), Eigen::Vector2d(-3, 0)}) {
    const std::vector<float> cur = SmoothImage(w, h, s.x(), s.y(), 1.2, -8);
    const FloatPlane cur_plane{w, h, cur.data()};
    const AlignResult a = AlignTemplate(tpl, cur_plane, f + s + Eigen::Vector2d(0.4, -0.3), 20);
    ASSERT_TRUE(a.ok);
    EXPECT_NEAR((a.p - (f + s)).norm(), 0.0, 1e-3);
    EXPECT_NEAR(a.gain, 1.2, 1e-4);
    EXPECT_NEAR(a.bias, -8.0, 1e-2);
    EXPECT_GT(a.ncc, 0.99999);
  }
  // An affine change of the patch about the feature (8% zoom, 4 degrees
  // roll, 3% shear) and a sub-pixel shift: the warp follows it and the
  // feature point lands where it went. Started from A = I.
  {
    Eigen::Matrix2d A;
    A << 1.08 * std::cos(0.07), -1.08 * std::sin(0.07) + 0.03, 1.08 * std::sin(0.07),
        1.08 * std::cos(0.07);
    const Eigen::Vector2d t(0.6, -0.4);
    const Eigen::Matrix2d Ai = A.inverse();
    std::vector<float> cur(size_t(w * h));
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const Eigen::Vector2d q = f + Ai * (Eigen::Vector2d(x, y) - f - t);
        const double X = q.x(), Y = q.y();
        const double v = 100 + 40 * std::sin(0.31 * X + 0.2 * Y) +
                         30 * std::cos(0.17 * X - 0.43 * Y) + 20 * std::sin(0.05 * X * 0.7 + 0.6 * Y);
        cur[size_t(y * w + x)] = float(1.1 * v + 5);
      }
    }
    const FloatPlane cur_plane{w, h, cur.data()};
    const AlignResult a = AlignTemplate(tpl, cur_plane, f + t + Eigen::Vector2d(0.3, 0.2), 30);
    ASSERT_TRUE(a.ok);
    // Bilinear interpolation error as above.
    EXPECT_NEAR((a.p - (f + t)).norm(), 0.0, 0.02);
    EXPECT_NEAR((a.A - A).norm(), 0.0, 0.01);
    EXPECT_GT(a.ncc, 0.99);
  }
  // Outside the image: not ok.
  const AlignResult bad = AlignTemplate(tpl, ref_plane, Eigen::Vector2d(2, 2));
  EXPECT_FALSE(bad.ok);
  EXPECT_FALSE(MakeTemplate(ref_plane, Eigen::Vector2d(3, 30), 7, &tpl));
}


// The minimum-variance point under the shift limit: the predicted variance
// c^T Q c + 2 c^T v + v0 (Q, v from H^-1, template_align.h) at the point
// CentreOnMinimumVariance picks is the least over the box |c_x|, |c_y| <= L
// (checked against a 0.01 px grid search), also when the free minimum lies
// outside the box and Q is not diagonal (where clamping axis by axis is not
// the minimum).
TEST(TemplateAlign, MinimumVariancePointInsideTheShiftBox) {
  const int w = 80, h = 60;
  // Texture in an oblique strip to one side of the feature (rotated 37
  // degrees): the free minimum is far from f and Q is not diagonal.
  std::vector<float> im(size_t(w * h), 50.0f);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double u = 0.8 * (x - 40) + 0.6 * (y - 30), v = -0.6 * (x - 40) + 0.8 * (y - 30);
      if (u > 1 && u < 7 && v > -2) {
        im[size_t(y * w + x)] = float(50 + 40 * std::sin(0.9 * u) * std::cos(0.7 * v) + 30);
      }
    }
  }
  const FloatPlane plane{w, h, im.data()};
  int constrained = 0, clamping_worse = 0;
  for (double L : {0.5, 1.0, 2.0, 3.0}) {
    FeatureTemplate tpl;
    ASSERT_TRUE(MakeTemplate(plane, Eigen::Vector2d(40.2, 29.7), 10, &tpl));
    const Eigen::Matrix<double, 6, 6> S = tpl.H.inverse();
    const Eigen::Matrix2d Q = S.block<2, 2>(0, 0) + S.block<2, 2>(2, 2);
    const Eigen::Vector2d v = S.block<2, 1>(0, 4) + S.block<2, 1>(2, 5);
    const double v0 = S(4, 4) + S(5, 5);
    auto var_at = [&](const Eigen::Vector2d& c) { return v0 + c.dot(Q * c) + 2 * c.dot(v); };
    const Eigen::Vector2d free = -Q.inverse() * v;
    if (free.cwiseAbs().maxCoeff() > L) ++constrained;
    double best = 1e300;
    for (double cx = -L; cx <= L + 1e-9; cx += 0.01) {
      for (double cy = -L; cy <= L + 1e-9; cy += 0.01) {
        best = std::min(best, var_at(Eigen::Vector2d(cx, cy)));
      }
    }
    ASSERT_TRUE(CentreOnMinimumVariance(&tpl, L, 1.0)) << L;
    const Eigen::Vector2d c = tpl.shift;
    EXPECT_LE(c.cwiseAbs().maxCoeff(), L + 1e-12);
    // The grid's spacing bounds how far the grid's best can be above the
    // true minimum; ours must not be above the grid's best.
    EXPECT_LE(var_at(c), best * (1 + 1e-9)) << L;
    // Axis-by-axis clamping of the free minimum, for comparison.
    const Eigen::Vector2d clamped = free.cwiseMax(-L).cwiseMin(L);
    EXPECT_LE(var_at(c), var_at(clamped) + 1e-15) << L;
    std::printf("L %.1f: free minimum (%.2f, %.2f), chosen (%.2f, %.2f) variance %.4g, clamped "
                "%.4g, grid %.4g\n", L, free.x(), free.y(), c.x(), c.y(), var_at(c),
                var_at(clamped), best);
    if (var_at(clamped) > best * (1 + 1e-3)) ++clamping_worse;
  }
  EXPECT_GE(constrained, 2);  // the box is active in the cases checked
  EXPECT_GE(clamping_worse, 1);  // and clamping would not have found its minimum
}

// Near the image edge a template clipped to the image (the pixels without a
// central difference inside the image left out) still recovers the shift,
// gain and bias; unclipped it does not fit there.
TEST(TemplateAlign, ClippedTemplateAtTheEdge) {
  const int w = 80, h = 60;
  const std::vector<float> ref = SmoothImage(w, h, 0, 0, 1, 0);
  const FloatPlane ref_plane{w, h, ref.data()};
  for (const Eigen::Vector2d& f :
       {Eigen::Vector2d(2.3, 30.4), Eigen::Vector2d(40.6, 1.2), Eigen::Vector2d(77.4, 57.6)}) {
    FeatureTemplate tpl;
    EXPECT_FALSE(MakeTemplate(ref_plane, f, 10, &tpl));
    ASSERT_TRUE(MakeTemplate(ref_plane, f, 10, &tpl, true));
    ASSERT_FALSE(tpl.valid.empty());
    EXPECT_LT(tpl.n_valid, 21 * 21);
    EXPECT_GT(tpl.n_valid, 21 * 4);
    ASSERT_TRUE(tpl.h_ok);
    // Integer shifts (toward and away from the edge; pixels that leave the
    // image left out per call): no interpolation, so position, gain and bias
    // are exact up to the float samples and the convergence; then
    // sub-pixel shifts, within the bilinear interpolation error.
    for (const Eigen::Vector2d& t : {Eigen::Vector2d(1, -1), Eigen::Vector2d(-1, 1),
                                     Eigen::Vector2d(0.35, -0.25), Eigen::Vector2d(-0.3, 0.4)}) {
      const bool integer = t.x() == std::round(t.x()) && t.y() == std::round(t.y());
      const std::vector<float> cur = SmoothImage(w, h, t.x(), t.y(), 1.2, -8);
      const FloatPlane cur_plane{w, h, cur.data()};
      // Not clipped per call: the warped box leaves the image.
      EXPECT_FALSE(AlignTemplate(tpl, cur_plane, f + t, 20, 1e-4, Eigen::Matrix2d::Identity(),
                                 false)
                       .ok);
      const AlignResult a = AlignTemplate(tpl, cur_plane, f + t + Eigen::Vector2d(0.3, -0.2), 300,
                                          1e-5, Eigen::Matrix2d::Identity(), true);
      ASSERT_TRUE(a.ok) << f.transpose() << " " << t.transpose();
      std::printf("clipped at (%.1f, %.1f), %d of 441 pixels, shift (%.2f, %.2f): error %.4f px, "
                  "gain %.4f, %d iterations, ncc %.6f\n", f.x(), f.y(), tpl.n_valid, t.x(), t.y(), (a.p - (f + t)).norm(),
                  a.gain, a.iterations, a.ncc);
      if (integer) {
        EXPECT_NEAR((a.p - (f + t)).norm(), 0.0, 1e-3) << f.transpose();
        EXPECT_NEAR(a.gain, 1.2, 1e-3);
        EXPECT_NEAR(a.bias, -8.0, 0.1);
        EXPECT_GT(a.ncc, 0.99999);
      } else {
        // The interpolation error (0.02 px on the full template above) is
        // averaged over fewer pixels, and at the corner (132 pixels of a
        // nearly planar signal) the affine terms, gain and bias are weakly
        // separated (120-140 iterations): measured 0.025-0.030 px at the
        // edges, 0.056 px at the corner.
        EXPECT_NEAR((a.p - (f + t)).norm(), 0.0, tpl.n_valid > 200 ? 0.035 : 0.07)
            << f.transpose();
        EXPECT_GT(a.ncc, 0.99);
      }
    }
  }
  // The point's own pixel outside [1, W-2]: no template.
  FeatureTemplate tpl;
  EXPECT_FALSE(MakeTemplate(ref_plane, Eigen::Vector2d(0.3, 30), 10, &tpl, true));
}

}  // namespace
}  // namespace pt::tracker
