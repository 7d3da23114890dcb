// The noise estimate and the noise-corrected appearance statistic
// (tracker/noise_estimate.h) on synthetic images of known noise:
//  - the sigma of white Gaussian noise on a textured image with edges is
//    recovered; the operator without the edge exclusion reads high;
//  - on a weak texture (2 grey levels rms in 1.2 levels of noise, as on
//    EuRoC's weakest corners) an unchanged, sub-pixel shifted patch keeps a
//    corrected correlation above 0.85 although the measured one falls under
//    it, while a patch whose left part is replaced (a near edge moving over
//    a far texture: a slide) is still ended: 97% of them at 10 levels rms,
//    90% at the weak 2 levels (the test has less power at 1.7x the noise).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "tracker/noise_estimate.h"
#include "tracker/template_align.h"

namespace pt::tracker {
namespace {

// A smooth random texture: a sum of sinusoids (wavelengths 4-40 px) scaled
// to standard deviation ~1 (deterministic per seed).
struct Texture {
  std::vector<std::array<double, 4>> waves;
  explicit Texture(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < 40; ++i) {
      const double k = 0.15 + 1.4 * u(rng), a = 6.283 * u(rng);
      waves.push_back({k * std::cos(a), k * std::sin(a), 6.283 * u(rng), std::sqrt(2.0 / 40)});
    }
  }
  double At(double x, double y) const {
    double v = 0;
    for (const auto& w : waves) v += w[3] * std::sin(w[0] * x + w[1] * y + w[2]);
    return v;
  }
};

TEST(NoiseEstimate, RecoversSigmaOnATexturedImageWithEdges) {
  const int w = 640, h = 360;
  const Texture tex(5);
  std::mt19937 rng(7);
  for (double sigma : {0.5, 1.2, 3.0}) {
    std::normal_distribution<float> n(0.f, float(sigma));
    std::vector<float> im(size_t(w) * h);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        // Flat areas, a textured band and step edges.
        double v = 100 + (x > 200 ? 60 : 0) + (y > 150 ? -40 : 0);
        if (x > 400) v += 25 * tex.At(x, y);
        im[size_t(y) * w + x] = float(v) + n(rng);
      }
    }
    const FloatPlane p{w, h, im.data()};
    const double est = EstimateNoiseSigma(p);
    const double all = EstimateNoiseSigma(p, 10000, 1.0);
    std::printf("sigma %.2f: estimate %.3f, without the edge exclusion %.3f\n", sigma, est, all);
    EXPECT_NEAR(est, sigma, 0.08 * sigma);
    if (sigma < 1) {
      EXPECT_GT(all, 1.3 * sigma);  // the texture, where the noise is low
    }
  }
  // A noiseless image: 0 (nothing to correct).
  std::vector<float> flat(size_t(w) * h, 50.f);
  EXPECT_EQ(EstimateNoiseSigma(FloatPlane{w, h, flat.data()}), 0.0);
}

struct Frames {
  std::vector<float> ref, cur;
};

// Reference frame: texture of rms `contrast` plus noise; current frame: the
// same texture shifted by (0.3, -0.2) px plus new noise, and with `slide`
// its part left of x < fx - 1 replaced by another texture of the same
// contrast moved by 3 px.
Frames MakeFrames(unsigned seed, double contrast, double sigma, bool slide, double fx,
                  int size) {
  const Texture a(seed), b(seed + 1000);
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.f, float(sigma));
  Frames f;
  f.ref.resize(size_t(size) * size);
  f.cur.resize(f.ref.size());
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      f.ref[size_t(y) * size + x] = float(100 + contrast * a.At(x, y)) + n(rng);
      double v = 100 + contrast * a.At(x - 0.3, y + 0.2);
      if (slide && x < fx - 1) v = 100 + contrast * b.At(x - 3, y);
      f.cur[size_t(y) * size + x] = float(v) + n(rng);
    }
  }
  return f;
}

TEST(NoiseEstimate, CorrectedNccKeepsWeakPatchesAndEndsSlides) {
  const int size = 48;
  const double sigma = 1.2;
  const Eigen::Vector2d f(24.3, 23.6);
  for (double contrast : {2.0, 10.0}) {
    int kept_meas = 0, kept_corr = 0, slid_corr = 0, slid_meas = 0, n = 0, n_slide = 0;
    for (unsigned seed = 1; seed <= 200; ++seed) {
      for (bool slide : {false, true}) {
        const Frames fr = MakeFrames(seed, contrast, sigma, slide, f.x(), size);
        const FloatPlane ref{size, size, fr.ref.data()}, cur{size, size, fr.cur.data()};
        FeatureTemplate tpl;
        ASSERT_TRUE(MakeTemplate(ref, f, 7, &tpl));
        if (!tpl.h_ok) continue;
        const Eigen::Vector2d truth = f + Eigen::Vector2d(0.3, -0.2);
        const AlignResult r = AlignTemplate(tpl, cur, truth, 10, 5e-3);
        if (!r.ok) {
          // Lost: ended either way (counts as ended for a slide, as a loss
          // for an unchanged patch).
          slide ? ++n_slide : ++n;
          continue;
        }
        const Eigen::Vector2d d = r.p - f;
        const double c = BilinearNoiseFactor(d.x() - std::floor(d.x()), d.y() - std::floor(d.y()));
        const double corr =
            NoiseCorrectedNcc(r.ncc, r.template_var, sigma * sigma, r.sample_var, c * sigma * sigma);
        if (slide) {
          ++n_slide;
          slid_corr += corr >= 0.85;
          slid_meas += r.ncc >= 0.85;
        } else {
          ++n;
          kept_meas += r.ncc >= 0.85;
          kept_corr += corr >= 0.85;
        }
      }
    }
    std::printf(
        "contrast %.0f in noise %.1f: unchanged patches kept %d / %d (measured ncc %d), slid "
        "patches kept %d / %d (measured ncc %d)\n",
        contrast, sigma, kept_corr, n, kept_meas, slid_corr, n_slide, slid_meas);
    ASSERT_GE(n, 150);
    EXPECT_GE(kept_corr, int(0.97 * n));
    if (contrast < 5) {
      EXPECT_LT(kept_meas, n / 2);  // what was wrong
      // At 1.7x the noise the test has less power: 90% of the slides end.
      EXPECT_LE(slid_corr, int(0.10 * n_slide));
    } else {
      EXPECT_LE(slid_corr, int(0.03 * n_slide));
    }
  }
}

}  // namespace
}  // namespace pt::tracker
