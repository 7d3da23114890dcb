// Flat-field (vignetting) correction of an image: out = in / v per pixel,
// v a row-major width x height gain map (the shading model's v, seed 8).
#pragma once

#include <cstdint>
#include <vector>

#include "core/result.h"
#include "imageio/image_io.h"

namespace pt {

struct FlatFieldOptions {
  // v below this (or not finite) is replaced by it: the largest gain applied
  // is 1 / min_v. Must be > 0.
  double min_v = 0.01;
};

struct FlatFieldStats {
  int64_t pixels = 0;          // pixels corrected
  int64_t guarded_pixels = 0;  // pixels whose v was < min_v or not finite
  int64_t clipped_pixels = 0;  // integer images: pixels with a sample clipped to [0, max]
  double max_gain = 0;         // largest 1 / v applied
};

// Divides every colour sample of `image` by v at its pixel, in place; alpha
// (channel 2 of grey + alpha, channel 4 of RGBA) is left unchanged. Integer
// depths are rounded to nearest and clipped to [0, 255] / [0, 65535]; float
// images are divided without clipping (non-finite inputs stay non-finite).
// Errors: v.size() != width * height, or an invalid image / min_v.
Result<FlatFieldStats> ApplyFlatField(Image* image, const std::vector<float>& v,
                                      const FlatFieldOptions& options = FlatFieldOptions());

}  // namespace pt
