// Tests of the shading model (lensmodel/shading.h, seed sections 7-10).
//
// Continuity bounds: with |v_o| <= 1 and the geometric bounds of the circle
// intersection area B restricted to the iris disc of radius a (growing any
// circle's radius by dr adds at most 2 pi a dr, because its arc inside the
// iris bounds a convex subset of the iris; translating a circle by dd changes
// the area by at most 4 a dd, two strips of width dd across a chord <= 2a):
//   |dv_o/dx| <= (2 (|a_f'| + |a_r'|) + 4 (|beta1| + |beta2|) / pi) / a
//   |dv_o/da| <= 2 / a        (d(B / pi a^2)/da: two terms in [0, 2/a] of opposite sign)
//   |dv/dx|   <= max|v_n'| + max|v_n| max|dv_o/dx|,  |dv/da| <= max|v_n| 2 / a.
// A jump between neighbouring sweep samples larger than bound * step fails.
#include "lensmodel/shading.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/binary_io.h"

namespace pt {
namespace {

constexpr double kPi = 3.14159265358979323846;
const std::string kShots = std::string(PT_SHARED_DIR) + "/reference/sample_shots/";

ShadingParams SampleLikeSpherical() {
  ShadingParams p;  // the values of the sample shots (truth/params.json)
  p.alpha = {0.28, 0.06, 0.01};
  p.beta = {0.45, 0.35};
  p.mu = {0.78, -0.05, 0.01, 0, 0, 0};
  p.nu = {0.72, -0.04, 0.0, 0, 0, 0};
  p.r0_mm = 22.7;
  return p;
}

// Strong optical vignetting: small elements, large offsets.
ShadingParams StrongSpherical() {
  ShadingParams p;
  p.alpha = {0.1, 0.02, 0.0};
  p.beta = {0.8, 0.6};
  p.mu = {0.55, -0.1, 0.02, 0, 0, 0};
  p.nu = {0.5, -0.08, 0.0, 0, 0, 0};
  p.r0_mm = 21.6;
  return p;
}

ShadingParams SyntheticAnamorphic() {
  ShadingParams p;
  p.type = LensType::kAnamorphic;
  p.alpha = {0.25, 0.05, 0.01};
  p.beta = {0.5, 0.4};
  p.mu = {0.8, -0.05, -0.08, 0.01, 0.0, 0.02};
  p.nu = {0.7, -0.03, -0.06, 0.0, 0.01, 0.0};
  p.w0_mm = 35.0;
  p.h0_mm = 29.0;
  return p;
}

std::string TempPath(const std::string& name) {
  return std::string(PT_BINARY_DIR) + "/shading_test_" + name;
}

// ------------------------------------------------------------- file reading

TEST(ShadingFile, SampleShotsReadAndMatchTheWritersParams) {
  for (const std::string shot : {"cooke_example", "handheld_48"}) {
    SCOPED_TRACE(shot);
    auto model = LoadShotShading(kShots + shot);
    ASSERT_TRUE(model.ok()) << model.error();
    EXPECT_EQ(model->type(), LensType::kSpherical);
    std::ifstream f(kShots + shot + "/truth/params.json");
    const auto j = nlohmann::json::parse(f);
    const std::vector<double> truth = j.at("lens").at("shading").get<std::vector<double>>();
    ASSERT_EQ(truth.size(), 12u);
    const ShadingParams& p = model->params();
    const double got[12] = {p.alpha[0], p.alpha[1], p.alpha[2], p.beta[0], p.beta[1], p.mu[0],
                            p.mu[1],    p.mu[2],    p.nu[0],    p.nu[1],   p.nu[2],   p.r0_mm};
    for (int i = 0; i < 12; ++i) {
      // float32 storage: relative rounding 2^-24.
      EXPECT_NEAR(got[i], truth[i], 6e-8 * std::abs(truth[i]) + 1e-30) << "value " << i + 1;
    }
  }
}

TEST(ShadingFile, AnamorphicRoundTrip) {
  const ShadingModel m(SyntheticAnamorphic());
  const auto values = ShadingModelToValues(m);
  ASSERT_EQ(values.size(), 19u);
  const std::string path = TempPath("anamorphic.bin");
  ASSERT_TRUE(WriteFloat32File(path, values).ok());
  auto back = ReadShadingModel(path, LensType::kAnamorphic);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->type(), LensType::kAnamorphic);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(back->params().mu[i], double(float(m.params().mu[i])));
    EXPECT_EQ(back->params().nu[i], double(float(m.params().nu[i])));
  }
  EXPECT_EQ(back->params().w0_mm, 35.0);
  EXPECT_EQ(back->params().h0_mm, 29.0);
  EXPECT_EQ(back->PositionScaleMm(), 17.5);
  std::remove(path.c_str());
}

TEST(ShadingFile, ErrorsNameTheFileAndTheValue) {
  const std::string path = TempPath("bad.bin");
  auto expect_error = [&](const std::vector<float>& values, LensType type,
                          const std::string& needle) {
    ASSERT_TRUE(WriteFloat32File(path, values).ok());
    auto r = ReadShadingModel(path, type);
    ASSERT_FALSE(r.ok()) << needle;
    EXPECT_NE(r.error().find(path), std::string::npos) << r.error();
    EXPECT_NE(r.error().find(needle), std::string::npos) << r.error();
  };
  std::vector<float> good = ShadingModelToValues(ShadingModel(SampleLikeSpherical()));
  ASSERT_TRUE(ShadingModelFromValues(good, LensType::kSpherical, "x").ok());

  std::vector<float> v = good;
  v.push_back(1.0f);
  expect_error(v, LensType::kSpherical, "52 bytes");  // 13 values
  expect_error(good, LensType::kAnamorphic, "12 values (spherical layout)");
  expect_error(ShadingModelToValues(ShadingModel(SyntheticAnamorphic())), LensType::kSpherical,
               "19 values (anamorphic layout)");
  v = good;
  v[11] = -3.0f;
  expect_error(v, LensType::kSpherical, "value 12 (r0");
  v = good;
  v[5] = 0.0f;
  expect_error(v, LensType::kSpherical, "value 6 (mu1");
  v = good;
  v[8] = -0.1f;
  expect_error(v, LensType::kSpherical, "value 9 (nu1");
  v = good;
  v[2] = std::nanf("");
  expect_error(v, LensType::kSpherical, "value 3");
  std::vector<float> an = ShadingModelToValues(ShadingModel(SyntheticAnamorphic()));
  an[11] = -0.5f;
  expect_error(an, LensType::kAnamorphic, "value 12 (nu1");
  an = ShadingModelToValues(ShadingModel(SyntheticAnamorphic()));
  an[17] = 0.0f;
  expect_error(an, LensType::kAnamorphic, "value 18 (w0");
  an = ShadingModelToValues(ShadingModel(SyntheticAnamorphic()));
  an[18] = -1.0f;
  expect_error(an, LensType::kAnamorphic, "value 19 (h0");
  // Issue 15: values outside the plausible ranges (docs/shading.md "Screening").
  v = good;
  v[0] = 1e30f;
  expect_error(v, LensType::kSpherical, "value 1 (alpha1) is 1e+30, outside the plausible [-10, 10]");
  v = good;
  v[4] = -20.0f;
  expect_error(v, LensType::kSpherical, "value 5 (beta2) is -20, outside the plausible [-10, 10]");
  v = good;
  v[7] = 1e6f;
  expect_error(v, LensType::kSpherical, "value 8 (mu) is 1e+06, outside the plausible [-100, 100]");
  v = good;
  v[11] = 1e4f;
  expect_error(v, LensType::kSpherical, "value 12 (r0, nominal image circle radius) is 10000, "
                                        "outside the plausible [0, 200]");
  an = ShadingModelToValues(ShadingModel(SyntheticAnamorphic()));
  an[16] = -1e3f;
  expect_error(an, LensType::kAnamorphic, "value 17 (nu) is -1000, outside the plausible [-100, 100]");
  an = ShadingModelToValues(ShadingModel(SyntheticAnamorphic()));
  an[18] = 500.0f;
  expect_error(an, LensType::kAnamorphic, "value 19 (h0, nominal image height) is 500");
  std::remove(path.c_str());

  auto missing = ReadShadingModel(TempPath("does_not_exist.bin"), LensType::kSpherical);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("does_not_exist.bin"), std::string::npos);
}

// ----------------------------------------------------------- model values

TEST(Shading, NaturalVignettingByHand) {
  // 1 - (0.28 * 0.25 + 0.06 * 0.0625 + 0.01 * 0.015625) = 0.92609375.
  EXPECT_NEAR(NaturalVignetting(0.5, 0.28, 0.06, 0.01), 0.92609375, 1e-15);
  // With elements far larger than the iris and no offsets, v = v_n.
  ShadingParams p = SampleLikeSpherical();
  p.beta = {0, 0};
  p.mu = {10, 0, 0, 0, 0, 0};
  p.nu = {10, 0, 0, 0, 0, 0};
  EXPECT_NEAR(SphericalVignetting(p, 0.5, 1 / 2.8), 0.92609375, 1e-15);
}

TEST(Shading, OpticalVignettingByHandForEqualCirclesLens) {
  // Rear element huge: the aperture is the lens of two equal circles (radius
  // 0.4) whose centres are beta1 x = 0.4 apart:
  //   A = 2 r^2 acos(d / 2r) - (d / 2) sqrt(4 r^2 - d^2)
  //     = 0.32 pi / 3 - 0.2 sqrt(0.48).
  ShadingParams p;
  p.alpha = {0, 0, 0};
  p.beta = {0.5, 0.0};
  p.mu = {0.4, 0, 0, 0, 0, 0};
  p.nu = {10, 0, 0, 0, 0, 0};
  p.r0_mm = 20;
  const double A = 0.32 * kPi / 3 - 0.2 * std::sqrt(0.48);
  EXPECT_NEAR(SphericalVignetting(p, 0.8, 1 / 2.5), A / (kPi * 0.16), 1e-12);
  // The model in mm: x = 0.8 is 16 mm from the lens centre.
  EXPECT_NEAR(ShadingModel(p).Vignetting(0.6 * 16, -0.8 * 16, 2.5), A / (kPi * 0.16), 1e-12);
}

TEST(Shading, NegativeBetaOrdersTheCirclesAlongTheLine) {
  // beta1 = -beta2: front and rear both shift to +0.3 x. With equal element
  // radii the aperture is A(a, a_f, 0.3 x).
  ShadingParams p;
  p.beta = {-0.3, 0.3};
  p.mu = {0.5, 0, 0, 0, 0, 0};
  p.nu = {0.5, 0, 0, 0, 0, 0};
  p.r0_mm = 20;
  const double a = 0.4, x = 1.0;
  EXPECT_NEAR(SphericalVignetting(p, x, a), TwoCircleArea(0.5, a, 0.3) / (kPi * a * a), 1e-14);
}

TEST(Shading, CentreIsOneWhenStoppedDown) {
  for (const ShadingParams& p : {SampleLikeSpherical(), StrongSpherical(), SyntheticAnamorphic()}) {
    const ShadingModel m(p);
    const double a_max = m.MaxUnvignettedIris();
    EXPECT_EQ(a_max, std::min(p.mu[0], p.nu[0]));
    // From the smallest iris (largest T-stop, T22) up to a_max: exactly 1.
    for (double tstop = 22.0; 1.0 / tstop <= a_max; tstop /= 1.05) {
      EXPECT_EQ(m.Vignetting(0.0, 0.0, tstop), 1.0) << tstop;
    }
    EXPECT_EQ(m.Vignetting(0.0, 0.0, 1.0 / a_max), 1.0);
    // Wider open, the smaller element is the stop on axis: v = (a_max / a)^2.
    for (double a : {1.05 * a_max, 1.3 * a_max, 2.0 * a_max}) {
      EXPECT_NEAR(m.Vignetting(0.0, 0.0, 1.0 / a), (a_max / a) * (a_max / a), 1e-14);
    }
  }
}

struct Bounds {
  double vn_abs, vn_slope, radius_slope, beta_sum;
};

Bounds SphericalBounds(const ShadingParams& p, double X) {
  Bounds b;
  b.vn_abs = 1 + std::abs(p.alpha[0]) * X * X + std::abs(p.alpha[1]) * std::pow(X, 4) +
             std::abs(p.alpha[2]) * std::pow(X, 6);
  b.vn_slope = 2 * std::abs(p.alpha[0]) * X + 4 * std::abs(p.alpha[1]) * std::pow(X, 3) +
               6 * std::abs(p.alpha[2]) * std::pow(X, 5);
  b.radius_slope = 2 * (std::abs(p.mu[1]) + std::abs(p.nu[1])) * X +
                   4 * (std::abs(p.mu[2]) + std::abs(p.nu[2])) * std::pow(X, 3);
  b.beta_sum = std::abs(p.beta[0]) + std::abs(p.beta[1]);
  return b;
}

TEST(Shading, ContinuousInPositionAndIrisOverADenseSweep) {
  const double X = 1.5;  // well past the image corners (x ~ 0.8 on the sample shots)
  const int kX = 15000, kA = 120;
  const double a_min = 1 / 22.0, a_max = 1 / 1.0;
  for (const ShadingParams& p : {SampleLikeSpherical(), StrongSpherical()}) {
    const Bounds b = SphericalBounds(p, X);
    const double hx = X / kX, ha = (a_max - a_min) / kA;
    double max_ratio = 0;
    for (int ia = 0; ia <= kA; ++ia) {
      const double a = a_min + ia * ha;
      const double Lx = b.vn_slope + b.vn_abs * (2 * b.radius_slope + 4 * b.beta_sum / kPi) / a;
      double prev = SphericalVignetting(p, 0.0, a);
      for (int ix = 1; ix <= kX; ++ix) {
        const double v = SphericalVignetting(p, ix * hx, a);
        ASSERT_TRUE(std::isfinite(v));
        ASSERT_LE(std::abs(v - prev), Lx * hx + 1e-13) << "a " << a << " x " << ix * hx;
        max_ratio = std::max(max_ratio, std::abs(v - prev) / (Lx * hx));
        prev = v;
      }
    }
    // In a: for each x, neighbouring irises.
    for (int ix = 0; ix <= 300; ++ix) {
      const double x = ix * X / 300;
      const double ha_fine = (a_max - a_min) / 20000;
      double prev = SphericalVignetting(p, x, a_min);
      for (int ia = 1; ia <= 20000; ++ia) {
        const double a = a_min + ia * ha_fine;
        const double v = SphericalVignetting(p, x, a);
        ASSERT_LE(std::abs(v - prev), b.vn_abs * 2 / (a - ha_fine) * ha_fine + 1e-13)
            << "x " << x << " a " << a;
        prev = v;
      }
    }
    EXPECT_LE(max_ratio, 1.0);
  }
}

TEST(Shading, AnamorphicContinuousOverADenseGrid) {
  const ShadingParams p = SyntheticAnamorphic();
  const double X = 1.2, a = 1 / 2.0;
  const int n = 1200;
  const double h = 2 * X / n;
  // Bounds on the element-radius gradient along x and y, and on v_n (r <= sqrt 2 X).
  const double R = std::sqrt(2.0) * X;
  double radius_slope = 0;
  for (const auto* c : {&p.mu, &p.nu}) {
    radius_slope += 2 * (std::abs((*c)[1]) + std::abs((*c)[2])) * X +
                    4 * (std::abs((*c)[3]) + std::abs((*c)[5])) * X * X * X +
                    2 * std::abs((*c)[4]) * X * X * X;
  }
  const double vn_abs =
      1 + p.alpha[0] * R * R + p.alpha[1] * std::pow(R, 4) + p.alpha[2] * std::pow(R, 6);
  const double vn_slope =
      2 * p.alpha[0] * R + 4 * p.alpha[1] * std::pow(R, 3) + 6 * p.alpha[2] * std::pow(R, 5);
  const double L = vn_slope + vn_abs * (2 * radius_slope + 4 * (p.beta[0] + p.beta[1]) / kPi) / a;
  for (int iy = 0; iy <= n; ++iy) {
    const double y = -X + iy * h;
    for (int ix = 0; ix < n; ++ix) {
      const double x = -X + ix * h;
      const double v = AnamorphicVignetting(p, x, y, a);
      ASSERT_LE(std::abs(AnamorphicVignetting(p, x + h, y, a) - v), L * h + 1e-13);
      ASSERT_LE(std::abs(AnamorphicVignetting(p, x, y + h, a) - v), L * h + 1e-13);
    }
  }
}

TEST(Shading, MonotoneFalloffWhereTheModelImpliesIt) {
  // Premises: alpha >= 0 (v_n non-increasing), beta >= 0 (elements move away
  // from the iris in opposite directions), element radii non-increasing on
  // [0, X] and never smaller than the iris (then the iris' far side never
  // re-enters an element). Checked here, then v must be non-increasing in x.
  const double X = 1.5;
  for (const ShadingParams& p : {SampleLikeSpherical(), StrongSpherical()}) {
    for (double c : {p.alpha[0], p.alpha[1], p.alpha[2], p.beta[0], p.beta[1]}) ASSERT_GE(c, 0);
    double min_radius = 1e9;
    for (int i = 0; i <= 1000; ++i) {
      const double x = X * i / 1000;
      const double slope_f = 2 * p.mu[1] * x + 4 * p.mu[2] * x * x * x;
      const double slope_r = 2 * p.nu[1] * x + 4 * p.nu[2] * x * x * x;
      ASSERT_LE(slope_f, 0);
      ASSERT_LE(slope_r, 0);
      min_radius = std::min({min_radius, SphericalElementRadius(x, p.mu[0], p.mu[1], p.mu[2]),
                             SphericalElementRadius(x, p.nu[0], p.nu[1], p.nu[2])});
    }
    int tested = 0;
    for (double tstop : {22.0, 16.0, 11.0, 8.0, 5.6, 4.0, 2.8, 2.0, 1.4, 1.0}) {
      const double a = 1 / tstop;
      double prev_vn = 1.0, prev = SphericalVignetting(p, 0.0, a);
      for (int i = 1; i <= 20000; ++i) {
        const double x = X * i / 20000;
        const double vn = NaturalVignetting(x, p.alpha[0], p.alpha[1], p.alpha[2]);
        EXPECT_LE(vn, prev_vn);
        prev_vn = vn;
        if (a > min_radius) continue;  // premise not met at this iris
        const double v = SphericalVignetting(p, x, a);
        ASSERT_LE(v, prev + 1e-15) << "T" << tstop << " x " << x;
        prev = v;
      }
      if (a <= min_radius) ++tested;
    }
    EXPECT_GE(tested, 5);
  }
  // Anamorphic, along rays from the centre, with the same premises.
  const ShadingParams p = SyntheticAnamorphic();
  for (double th = 0; th < 2 * kPi; th += kPi / 12) {
    const double c = std::cos(th), s = std::sin(th);
    double prev = AnamorphicVignetting(p, 0.0, 0.0, 1 / 2.8);
    double prev_f = p.mu[0], prev_r = p.nu[0];
    for (int i = 1; i <= 5000; ++i) {
      const double t = 1.2 * i / 5000, x = t * c, y = t * s;
      const double af = AnamorphicElementRadius(x, y, p.mu.data());
      const double ar = AnamorphicElementRadius(x, y, p.nu.data());
      ASSERT_LE(af, prev_f);
      ASSERT_LE(ar, prev_r);
      ASSERT_GE(std::min(af, ar), 1 / 2.8);
      prev_f = af;
      prev_r = ar;
      const double v = AnamorphicVignetting(p, x, y, 1 / 2.8);
      ASSERT_LE(v, prev + 1e-15) << th << " " << t;
      prev = v;
    }
  }
}

TEST(Shading, StrongModelActuallyVignettesOptically) {
  // The sweeps above must exercise optical vignetting, not only v_n: at the
  // edge with the iris open, v_o is well below 1.
  const ShadingParams p = StrongSpherical();
  const double x = 1.0, a = 1 / 1.4;
  const double vn = NaturalVignetting(x, p.alpha[0], p.alpha[1], p.alpha[2]);
  EXPECT_LT(SphericalVignetting(p, x, a) / vn, 0.5);
}

TEST(Shading, AnamorphicSymmetryAndReductionToSpherical) {
  const ShadingParams an = SyntheticAnamorphic();
  for (double x : {0.0, 0.2, 0.55, 0.9}) {
    for (double y : {0.0, 0.3, 0.7}) {
      const double v = AnamorphicVignetting(an, x, y, 0.4);
      EXPECT_EQ(AnamorphicVignetting(an, -x, y, 0.4), v);
      EXPECT_EQ(AnamorphicVignetting(an, x, -y, 0.4), v);
      EXPECT_EQ(AnamorphicVignetting(an, -x, -y, 0.4), v);
    }
  }
  // Radial anamorphic coefficients (mu2 = mu3, mu4 = mu6 = mu5 / 2) make
  // a_f' = mu1 + mu2 r^2 + mu4 r^4: the spherical model at x = r.
  ShadingParams radial = an;
  radial.mu = {0.8, -0.05, -0.05, 0.01, 0.02, 0.01};
  radial.nu = {0.7, -0.03, -0.03, 0.004, 0.008, 0.004};
  ShadingParams sph = an;
  sph.type = LensType::kSpherical;
  sph.mu = {0.8, -0.05, 0.01, 0, 0, 0};
  sph.nu = {0.7, -0.03, 0.004, 0, 0, 0};
  for (double x : {0.0, 0.3, 0.6, 0.9}) {
    for (double y : {0.0, 0.25, 0.5}) {
      const double r = std::hypot(x, y);
      for (double a : {0.1, 0.357, 0.6, 0.9}) {
        EXPECT_NEAR(AnamorphicVignetting(radial, x, y, a), SphericalVignetting(sph, r, a), 1e-14);
      }
    }
  }
  // On the horizontal axis only mu1, mu2, mu4 (nu1, nu2, nu4) matter.
  ShadingParams axis = an;
  axis.mu[2] = 0.3;
  axis.mu[4] = -0.2;
  axis.mu[5] = 0.1;
  for (double x : {0.1, 0.5, 1.0}) {
    EXPECT_EQ(AnamorphicVignetting(axis, x, 0.0, 0.5), AnamorphicVignetting(an, x, 0.0, 0.5));
  }
  // The model in mm normalises x and y by w0 / 2 (17.5 mm).
  const ShadingModel m(an);
  EXPECT_NEAR(m.Vignetting(8.75, -7.0, 2.0), AnamorphicVignetting(an, 0.5, -0.4, 0.5), 1e-15);
}

TEST(Shading, JetDerivativesMatchNumericDifferences) {
  using J = ceres::Jet<double, 2>;
  const ShadingParams p = StrongSpherical();
  for (double x : {0.3, 0.7, 1.1}) {
    for (double a : {0.3, 0.6}) {
      const J v = SphericalVignetting(p, J(x, 0), J(a, 1));
      const double h = 1e-6;
      const double dx =
          (SphericalVignetting(p, x + h, a) - SphericalVignetting(p, x - h, a)) / (2 * h);
      const double da =
          (SphericalVignetting(p, x, a + h) - SphericalVignetting(p, x, a - h)) / (2 * h);
      EXPECT_NEAR(v.a, SphericalVignetting(p, x, a), 1e-15);
      EXPECT_NEAR(v.v[0], dx, 1e-6) << x << " " << a;
      EXPECT_NEAR(v.v[1], da, 1e-6) << x << " " << a;
    }
  }
  using J3 = ceres::Jet<double, 3>;
  const ShadingParams an = SyntheticAnamorphic();
  const J3 va = AnamorphicVignetting(an, J3(0.6, 0), J3(0.4, 1), J3(0.7, 2));
  const double h = 1e-6;
  EXPECT_NEAR(
      va.v[0],
      (AnamorphicVignetting(an, 0.6 + h, 0.4, 0.7) - AnamorphicVignetting(an, 0.6 - h, 0.4, 0.7)) /
          (2 * h),
      1e-6);
  EXPECT_NEAR(
      va.v[1],
      (AnamorphicVignetting(an, 0.6, 0.4 + h, 0.7) - AnamorphicVignetting(an, 0.6, 0.4 - h, 0.7)) /
          (2 * h),
      1e-6);
  // At the centre r = 0 the Jet stays finite.
  const J3 vc = AnamorphicVignetting(an, J3(0.0, 0), J3(0.0, 1), J3(0.3, 2));
  EXPECT_TRUE(std::isfinite(vc.v[0]) && std::isfinite(vc.v[1]) && std::isfinite(vc.v[2]));
}

// ---------------------------------------------------------------- the map

TEST(VignettingMap, PixelPositionsAndLensCentre) {
  const ShadingModel m(SampleLikeSpherical());
  VignetteGrid g;
  g.width = 64;
  g.height = 48;
  g.pixel_pitch_mm = 0.5;
  // Lens centre 3 pixels right and 2 down of the image centre (31.5, 23.5):
  // at pixel (34.5, 25.5)... use whole-pixel offsets from a pixel centre:
  g.cx_mm = 2.5 * 0.5;   // -> lens centre at u = 31.5 + 2.5 = 34
  g.cy_mm = -1.5 * 0.5;  // -> v = 23.5 - 1.5 = 22
  const auto v = VignettingMap(m, g, 2.8, 1);
  ASSERT_EQ(v.size(), 64u * 48u);
  auto at = [&](int u, int vv) { return v[size_t(vv) * 64 + u]; };
  EXPECT_EQ(at(34, 22), 1.0f);
  // Symmetric about the lens centre.
  EXPECT_EQ(at(34 + 7, 22 + 5), at(34 - 7, 22 - 5));
  EXPECT_EQ(at(34 + 9, 22), at(34, 22 + 9));
  // Pixel (0, 0): dx = (0 - 31.5) 0.5 - 1.25 = -17 mm, dy = (0 - 23.5) 0.5 + 0.75 = -11 mm.
  EXPECT_EQ(at(0, 0), float(m.Vignetting(-17.0, -11.0, 2.8)));
  EXPECT_LT(at(0, 0), 0.9f);
  // Two threads give the same map.
  EXPECT_EQ(VignettingMap(m, g, 2.8, 2), v);
  EXPECT_THROW(VignettingMap(m, g, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace pt
