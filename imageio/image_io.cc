#include "imageio/image_io.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfCompression.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

namespace pt {

const char* PixelDepthName(PixelDepth depth) {
  switch (depth) {
    case PixelDepth::kU8:
      return "8-bit";
    case PixelDepth::kU16:
      return "16-bit";
    case PixelDepth::kF32:
      return "float32";
  }
  return "?";
}

Image Image::Make(int width, int height, int channels, PixelDepth depth) {
  if (width <= 0 || height <= 0 || channels < 1 || channels > 4) {
    throw std::invalid_argument("Image::Make: need width, height > 0 and 1-4 channels");
  }
  Image im;
  im.width = width;
  im.height = height;
  im.channels = channels;
  im.depth = depth;
  if (depth == PixelDepth::kF32) {
    im.f32.assign(im.samples(), 0.0f);
  } else {
    im.u16.assign(im.samples(), 0);
  }
  return im;
}

int Image::max_value() const {
  switch (depth) {
    case PixelDepth::kU8:
      return 255;
    case PixelDepth::kU16:
      return 65535;
    case PixelDepth::kF32:
      return 0;
  }
  return 0;
}

Status Image::Check() const {
  if (width <= 0 || height <= 0) return Status::Fail("image has no pixels");
  if (channels < 1 || channels > 4) {
    return Status::Fail("image has " + std::to_string(channels) + " channels (1-4 allowed)");
  }
  const size_t want = samples();
  const size_t have = is_float() ? f32.size() : u16.size();
  if (have != want) {
    return Status::Fail("image buffer holds " + std::to_string(have) + " samples, " +
                        std::to_string(width) + "x" + std::to_string(height) + "x" +
                        std::to_string(channels) + " needs " + std::to_string(want));
  }
  if (depth == PixelDepth::kU8) {
    for (uint16_t v : u16) {
      if (v > 255) return Status::Fail("8-bit image holds a sample > 255");
    }
  }
  return Status::Ok();
}

namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Opens the file to give a precise reason before a library reports a vaguer
// one; returns its first bytes.
Result<std::vector<unsigned char>> FirstBytes(const std::string& path, size_t n) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    return Result<std::vector<unsigned char>>::Fail(path + ": cannot open (" +
                                                    std::strerror(errno) + ")");
  }
  std::vector<unsigned char> b(n, 0);
  f.read(reinterpret_cast<char*>(b.data()), std::streamsize(n));
  b.resize(size_t(f.gcount()));
  return b;
}

const unsigned char kPngMagic[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

// "PATH: W x H image is larger than the supported 32768 x 32768 (docs/imageio.md)",
// or empty when the size is within kImageSideMax.
std::string SizeError(const std::string& path, int64_t w, int64_t h, const char* what) {
  if (w <= kImageSideMax && h <= kImageSideMax) return std::string();
  return path + ": " + what + " " + std::to_string(w) + " x " + std::to_string(h) +
         " is larger than the supported " + std::to_string(kImageSideMax) + " x " +
         std::to_string(kImageSideMax) + " pixels (docs/imageio.md)";
}
const unsigned char kExrMagic[4] = {0x76, 0x2f, 0x31, 0x01};

}  // namespace

Result<ImageFormat> FormatFromExtension(const std::string& path) {
  const std::string l = Lower(path);
  if (EndsWith(l, ".png")) return ImageFormat::kPng;
  if (EndsWith(l, ".exr")) return ImageFormat::kExr;
  return Result<ImageFormat>::Fail(path + ": unknown image format (use .png or .exr)");
}

Result<Image> ReadImage(const std::string& path) {
  auto head = FirstBytes(path, 8);
  if (!head) return Result<Image>::Fail(head.error());
  const auto& b = *head;
  if (b.size() >= 8 && std::equal(kPngMagic, kPngMagic + 8, b.begin())) return ReadPng(path);
  if (b.size() >= 4 && std::equal(kExrMagic, kExrMagic + 4, b.begin())) return ReadExr(path);
  return Result<Image>::Fail(path + ": neither a PNG nor an OpenEXR file (first " +
                             std::to_string(b.size()) + " bytes do not match either signature)");
}

Status WriteImage(const std::string& path, const Image& image) {
  auto fmt = FormatFromExtension(path);
  if (!fmt) return Status::Fail(fmt.error());
  return *fmt == ImageFormat::kPng ? WritePng(path, image) : WriteExr(path, image);
}

// ------------------------------------------------------------------- PNG

Result<Image> ReadPng(const std::string& path) {
  auto head = FirstBytes(path, 8);
  if (!head) return Result<Image>::Fail(head.error());
  if (head->size() < 8 || !std::equal(kPngMagic, kPngMagic + 8, head->begin())) {
    return Result<Image>::Fail(path + ": not a PNG file (bad signature at byte 0)");
  }
  // The size from IHDR (bytes 16-23, big-endian) before any decoding, so that
  // a damaged or hostile header never asks for gigabytes.
  auto ihdr = FirstBytes(path, 24);
  if (!ihdr) return Result<Image>::Fail(ihdr.error());
  if (ihdr->size() == 24) {
    auto be32 = [&](size_t o) {
      return (int64_t((*ihdr)[o]) << 24) | (int64_t((*ihdr)[o + 1]) << 16) |
             (int64_t((*ihdr)[o + 2]) << 8) | int64_t((*ihdr)[o + 3]);
    };
    const std::string e = SizeError(path, be32(16), be32(20), "PNG header (IHDR) gives");
    if (!e.empty()) return Result<Image>::Fail(e);
  }
  cv::Mat m;
  try {
    m = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const std::exception& e) {
    return Result<Image>::Fail(path + ": cannot decode PNG (" + e.what() + ")");
  }
  if (m.empty()) return Result<Image>::Fail(path + ": cannot decode PNG (damaged or truncated)");
  if (m.depth() != CV_8U && m.depth() != CV_16U) {
    return Result<Image>::Fail(path + ": unsupported PNG sample depth");
  }
  const int ch = m.channels();
  if (ch < 1 || ch > 4) {
    return Result<Image>::Fail(path + ": unsupported PNG channel count " + std::to_string(ch));
  }
  Image im =
      Image::Make(m.cols, m.rows, ch, m.depth() == CV_8U ? PixelDepth::kU8 : PixelDepth::kU16);
  // OpenCV order is B, G, R (, A); ours is R, G, B (, A).
  auto src_channel = [ch](int c) { return (ch >= 3 && c < 3) ? 2 - c : c; };
  for (int y = 0; y < m.rows; ++y) {
    for (int x = 0; x < m.cols; ++x) {
      for (int c = 0; c < ch; ++c) {
        const int s = x * ch + src_channel(c);
        im.u16[im.index(x, y, c)] =
            m.depth() == CV_8U ? uint16_t(m.ptr<uint8_t>(y)[s]) : m.ptr<uint16_t>(y)[s];
      }
    }
  }
  return im;
}

Status WritePng(const std::string& path, const Image& image) {
  Status st = image.Check();
  if (!st) return Status::Fail(path + ": " + st.error());
  if (image.is_float()) {
    return Status::Fail(path + ": a PNG holds 8- or 16-bit samples, this image is float32");
  }
  const int ch = image.channels;
  if (ch == 2) {
    return Status::Fail(path + ": grey + alpha (2 channels) is not written as PNG; use 1, 3 or 4");
  }
  const bool u8 = image.depth == PixelDepth::kU8;
  cv::Mat m(image.height, image.width, u8 ? CV_8UC(ch) : CV_16UC(ch));
  auto dst_channel = [ch](int c) { return (ch >= 3 && c < 3) ? 2 - c : c; };
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      for (int c = 0; c < ch; ++c) {
        const uint16_t v = image.u16[image.index(x, y, c)];
        const int d = x * ch + dst_channel(c);
        if (u8) {
          m.ptr<uint8_t>(y)[d] = uint8_t(v);
        } else {
          m.ptr<uint16_t>(y)[d] = v;
        }
      }
    }
  }
  try {
    if (!cv::imwrite(path, m, {cv::IMWRITE_PNG_COMPRESSION, 3})) {
      std::ofstream probe(path, std::ios::binary | std::ios::app);
      if (!probe) return Status::Fail(path + ": cannot write (" + std::strerror(errno) + ")");
      return Status::Fail(path + ": cannot write PNG");
    }
  } catch (const std::exception& e) {
    return Status::Fail(path + ": cannot write PNG (" + e.what() + ")");
  }
  return Status::Ok();
}

// ------------------------------------------------------------------- EXR

Result<Image> ReadExr(const std::string& path) {
  auto head = FirstBytes(path, 4);
  if (!head) return Result<Image>::Fail(head.error());
  if (head->size() < 4 || !std::equal(kExrMagic, kExrMagic + 4, head->begin())) {
    return Result<Image>::Fail(path + ": not an OpenEXR file (bad magic number at byte 0)");
  }
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& h = file.header();
    const Imath::Box2i dw = h.dataWindow();
    const Imath::Box2i disp = h.displayWindow();
    const Imf::ChannelList& cl = h.channels();
    std::vector<std::string> names;
    for (auto it = cl.begin(); it != cl.end(); ++it) names.push_back(it.name());
    auto has = [&](const char* n) { return cl.findChannel(n) != nullptr; };
    std::vector<std::string> use;
    if (has("R") && has("G") && has("B")) {
      use = {"R", "G", "B"};
      if (has("A")) use.push_back("A");
    } else if (has("Y")) {
      use = {"Y"};
      if (has("A")) use.push_back("A");
    } else if (names.size() == 1) {
      use = names;
    } else {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      return Result<Image>::Fail(path + ": EXR channels {" + list +
                                 "} are none of R,G,B[,A], Y[,A] or a single channel");
    }
    // Sizes in 64 bits: a damaged header's corners must not overflow int.
    const int64_t W64 = int64_t(disp.max.x) - disp.min.x + 1, H64 = int64_t(disp.max.y) - disp.min.y + 1;
    const int64_t dW64 = int64_t(dw.max.x) - dw.min.x + 1, dH64 = int64_t(dw.max.y) - dw.min.y + 1;
    if (W64 <= 0 || H64 <= 0 || dW64 <= 0 || dH64 <= 0) {
      return Result<Image>::Fail(path + ": EXR has an empty display or data window");
    }
    for (const std::string& e : {SizeError(path, W64, H64, "EXR display window"),
                                 SizeError(path, dW64, dH64, "EXR data window")}) {
      if (!e.empty()) return Result<Image>::Fail(e);
    }
    const int W = int(W64), H = int(H64), dW = int(dW64), dH = int(dH64);
    const int ch = int(use.size());
    std::vector<float> buf(size_t(dW) * size_t(dH) * size_t(ch), 0.0f);
    Imf::FrameBuffer fb;
    const size_t xs = sizeof(float) * size_t(ch), ys = xs * size_t(dW);
    for (int c = 0; c < ch; ++c) {
      fb.insert(use[c], Imf::Slice::Make(Imf::FLOAT, buf.data() + c, dw, xs, ys, 1, 1, 0.0));
    }
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    Image im = Image::Make(W, H, ch, PixelDepth::kF32);
    for (int y = std::max(dw.min.y, disp.min.y); y <= std::min(dw.max.y, disp.max.y); ++y) {
      for (int x = std::max(dw.min.x, disp.min.x); x <= std::min(dw.max.x, disp.max.x); ++x) {
        const float* s = buf.data() + (size_t(y - dw.min.y) * dW + size_t(x - dw.min.x)) * ch;
        std::copy(s, s + ch, im.f32.begin() + im.index(x - disp.min.x, y - disp.min.y, 0));
      }
    }
    return im;
  } catch (const std::exception& e) {
    return Result<Image>::Fail(path + ": cannot read EXR (" + e.what() + ")");
  }
}

Status WriteExr(const std::string& path, const Image& image) {
  Status st = image.Check();
  if (!st) return Status::Fail(path + ": " + st.error());
  if (!image.is_float()) {
    return Status::Fail(path + ": EXR output here is float32; this image is " +
                        std::string(PixelDepthName(image.depth)));
  }
  return WriteExr(path,
                  FloatImageView{image.width, image.height, image.channels, image.f32.data()});
}

Status WriteExr(const std::string& path, const FloatImageView& view) {
  if (view.width <= 0 || view.height <= 0 || view.channels < 1 || view.channels > 4 ||
      view.data == nullptr) {
    return Status::Fail(path + ": nothing to write (need width, height > 0, 1-4 channels, data)");
  }
  const float* const pixels = view.data;
  const int width = view.width, height = view.height;
  static const char* const kNames[4][4] = {
      {"Y"}, {"Y", "A"}, {"R", "G", "B"}, {"R", "G", "B", "A"}};
  const int ch = view.channels;
  try {
    Imf::Header header(width, height);
    header.compression() = Imf::ZIP_COMPRESSION;
    for (int c = 0; c < ch; ++c)
      header.channels().insert(kNames[ch - 1][c], Imf::Channel(Imf::FLOAT));
    Imf::OutputFile file(path.c_str(), header);
    Imf::FrameBuffer fb;
    const size_t xs = sizeof(float) * size_t(ch), ys = xs * size_t(width);
    for (int c = 0; c < ch; ++c) {
      // OpenEXR's slices take a non-const pointer; writing only reads it.
      char* base = reinterpret_cast<char*>(const_cast<float*>(pixels + c));
      fb.insert(kNames[ch - 1][c], Imf::Slice(Imf::FLOAT, base, xs, ys));
    }
    file.setFrameBuffer(fb);
    file.writePixels(height);
  } catch (const std::exception& e) {
    return Status::Fail(path + ": cannot write EXR (" + e.what() + ")");
  }
  return Status::Ok();
}

}  // namespace pt
