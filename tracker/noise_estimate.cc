#include "tracker/noise_estimate.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace pt::tracker {

double EstimateNoiseSigma(const FloatPlane& image, int max_samples, double keep_fraction) {
  const int w = image.width, h = image.height;
  if (w < 8 || h < 8 || max_samples < 1 || !(keep_fraction > 0 && keep_fraction <= 1)) return 0;
  // A grid of interior pixels with one stride for both axes.
  const double interior = double(w - 2) * double(h - 2);
  const int stride = std::max(1, int(std::ceil(std::sqrt(interior / double(max_samples)))));
  std::vector<float> grad, resp;
  grad.reserve(size_t(max_samples) + size_t(w + h));
  resp.reserve(grad.capacity());
  for (int y = 1; y < h - 1; y += stride) {
    const float* r0 = image.data + size_t(y - 1) * size_t(w);
    const float* r1 = r0 + w;
    const float* r2 = r1 + w;
    for (int x = 1; x < w - 1; x += stride) {
      const float a = r0[x - 1], b = r0[x], c = r0[x + 1];
      const float d = r1[x - 1], e = r1[x], f = r1[x + 1];
      const float g = r2[x - 1], hh = r2[x], i = r2[x + 1];
      const float gx = (c + 2 * f + i) - (a + 2 * d + g);
      const float gy = (g + 2 * hh + i) - (a + 2 * b + c);
      grad.push_back(std::abs(gx) + std::abs(gy));
      resp.push_back(std::abs((a + c + g + i) - 2 * (b + d + f + hh) + 4 * e));
    }
  }
  if (grad.empty()) return 0;
  const size_t keep = std::max<size_t>(1, size_t(keep_fraction * double(grad.size())));
  double sum = 0;
  if (keep >= grad.size()) {
    for (float r : resp) sum += r;
  } else {
    std::vector<float> sorted = grad;
    std::nth_element(sorted.begin(), sorted.begin() + long(keep - 1), sorted.end());
    const float limit = sorted[keep - 1];
    // Ties at the limit: take them in order until `keep` are counted.
    size_t n = 0;
    for (size_t k = 0; k < grad.size() && n < keep; ++k) {
      if (grad[k] < limit) {
        sum += resp[k];
        ++n;
      }
    }
    for (size_t k = 0; k < grad.size() && n < keep; ++k) {
      if (grad[k] == limit) {
        sum += resp[k];
        ++n;
      }
    }
  }
  return std::sqrt(M_PI / 2) / 6.0 * sum / double(keep);
}

double BilinearNoiseFactor(double fx, double fy) {
  return ((1 - fx) * (1 - fx) + fx * fx) * ((1 - fy) * (1 - fy) + fy * fy);
}

double NoiseCorrectedNcc(double ncc, double var_t, double noise_var_t, double var_i,
                         double noise_var_i, double min_reliability) {
  if (!(var_t > 0 && var_i > 0)) return ncc;
  const double rel_t = 1 - noise_var_t / var_t, rel_i = 1 - noise_var_i / var_i;
  if (!(rel_t >= min_reliability && rel_i >= min_reliability)) return ncc;
  return std::min(1.0, ncc / std::sqrt(rel_t * rel_i));
}

}  // namespace pt::tracker
