#include "imageio/flat_field.h"

#include <cmath>
#include <string>

namespace pt {

Result<FlatFieldStats> ApplyFlatField(Image* image, const std::vector<float>& v,
                                      const FlatFieldOptions& options) {
  using R = Result<FlatFieldStats>;
  if (image == nullptr) return R::Fail("ApplyFlatField: no image");
  Status st = image->Check();
  if (!st) return R::Fail(st.error());
  if (!(options.min_v > 0) || !std::isfinite(options.min_v)) {
    return R::Fail("flat field: min_v must be a positive number");
  }
  if (v.size() != image->pixels()) {
    return R::Fail("flat field: the map has " + std::to_string(v.size()) + " values, the " +
                   std::to_string(image->width) + "x" + std::to_string(image->height) +
                   " image needs " + std::to_string(image->pixels()));
  }
  const int colour = image->has_alpha() ? image->channels - 1 : image->channels;
  const double max_value = image->max_value();
  FlatFieldStats stats;
  stats.pixels = int64_t(image->pixels());
  for (size_t p = 0; p < image->pixels(); ++p) {
    double g = v[p];
    if (!std::isfinite(g) || g < options.min_v) {
      g = options.min_v;
      ++stats.guarded_pixels;
    }
    const double gain = 1.0 / g;
    if (gain > stats.max_gain) stats.max_gain = gain;
    const size_t base = p * size_t(image->channels);
    if (image->is_float()) {
      for (int c = 0; c < colour; ++c) image->f32[base + c] = float(image->f32[base + c] * gain);
      continue;
    }
    bool clipped = false;
    for (int c = 0; c < colour; ++c) {
      double out = std::round(image->u16[base + c] * gain);
      if (out > max_value) {
        out = max_value;
        clipped = true;
      }
      image->u16[base + c] = uint16_t(out);
    }
    if (clipped) ++stats.clipped_pixels;
  }
  return stats;
}

}  // namespace pt
