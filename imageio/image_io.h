// Image files: 8- and 16-bit PNG (grey, grey + alpha, RGB, RGBA; through
// OpenCV imgcodecs) and 32-bit float OpenEXR (Y, Y + A, RGB, RGBA; through
// OpenEXR). Plates of a shot folder (images/frame_%06d.png or .exr,
// ../shared/spec/FORMATS.md), vignetting maps and ST maps.
//
// No OpenCV or OpenEXR type appears here: an Image holds its pixels in our
// own layout, interleaved, row-major, top row first, channels in R, G, B, A
// order (never OpenCV's BGR); pixel (x, y) of channel c is at
// (y * width + x) * channels + c, in the pixel frame's orientation (x right,
// y down, origin at the top-left pixel).
//
// Errors (Result / Status) name the file and what was wrong:
//   "images/frame_001001.png: cannot open (No such file or directory)"
//   "out.png: a PNG holds 8- or 16-bit samples, this image is float32"
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/result.h"

namespace pt {

enum class PixelDepth {
  kU8,   // 8-bit unsigned, stored in Image::u16 (0..255)
  kU16,  // 16-bit unsigned, in Image::u16 (0..65535)
  kF32,  // 32-bit float, in Image::f32
};
const char* PixelDepthName(PixelDepth depth);  // "8-bit", "16-bit", "float32"

struct Image {
  int width = 0, height = 0;
  int channels = 0;  // 1 grey/Y, 2 grey + alpha, 3 RGB, 4 RGBA
  PixelDepth depth = PixelDepth::kU8;
  std::vector<uint16_t> u16;  // kU8, kU16: width * height * channels samples
  std::vector<float> f32;     // kF32: width * height * channels samples

  // A zero-filled image. Preconditions (throw std::invalid_argument):
  // width, height > 0, 1 <= channels <= 4.
  static Image Make(int width, int height, int channels, PixelDepth depth);

  size_t pixels() const { return size_t(width) * size_t(height); }
  size_t samples() const { return pixels() * size_t(channels); }
  size_t index(int x, int y, int c) const {
    return (size_t(y) * size_t(width) + size_t(x)) * size_t(channels) + size_t(c);
  }
  bool is_float() const { return depth == PixelDepth::kF32; }
  // Largest sample value of an integer depth (255 or 65535); 0 for float.
  int max_value() const;
  bool has_alpha() const { return channels == 2 || channels == 4; }
  // Sample as double, whatever the depth.
  double at(int x, int y, int c) const {
    const size_t i = index(x, y, c);
    return is_float() ? double(f32[i]) : double(u16[i]);
  }
  // Checks the buffer sizes against width, height, channels, depth.
  Status Check() const;
};

enum class ImageFormat { kPng, kExr };

// The largest width or height read (the same bound as shot.json's image size,
// core/shot.h): a larger PNG header or EXR window is an error naming the file
// before any pixel buffer is allocated.
constexpr int64_t kImageSideMax = 32768;

// Format from the file name's extension (.png, .exr; case-insensitive).
Result<ImageFormat> FormatFromExtension(const std::string& path);

// Reads a PNG or an EXR, recognised by its first bytes (PNG signature, EXR
// magic 76 2f 31 01), not by its name.
Result<Image> ReadImage(const std::string& path);
// Writes by extension: .png takes kU8 / kU16 with 1, 3 or 4 channels; .exr
// takes kF32 with 1 to 4 channels (Y; Y, A; R, G, B; R, G, B, A). Other
// combinations are errors (no silent conversion).
Status WriteImage(const std::string& path, const Image& image);

// Format-specific entry points.
Result<Image> ReadPng(const std::string& path);
Status WritePng(const std::string& path, const Image& image);
// EXR channels read: R, G, B (+ A) -> 3 (4) channels; Y (+ A) -> 1 (2);
// any other single channel -> 1. HALF and UINT channels are converted to
// float. The image is the display window; data-window pixels outside it are
// dropped and display-window pixels outside the data window are 0.
Result<Image> ReadExr(const std::string& path);
// FLOAT channels, ZIP compression (lossless), data window = display window.
Status WriteExr(const std::string& path, const Image& image);

// A read-only view of interleaved float32 pixels held elsewhere (same layout
// as Image::f32), for large buffers not worth copying into an Image.
struct FloatImageView {
  int width = 0, height = 0, channels = 0;
  const float* data = nullptr;  // width * height * channels floats
};
Status WriteExr(const std::string& path, const FloatImageView& view);

}  // namespace pt
