// Tests of imageio (PNG via OpenCV, EXR via OpenEXR) and the flat-field
// correction. OpenCV and OpenEXR are also used directly here as independent
// writers/readers, to check channel order and names on disk.
#include "imageio/image_io.h"

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <string>
#include <vector>

#include "imageio/flat_field.h"

namespace pt {
namespace {

std::string Tmp(const std::string& name) {
  return std::string(PT_BINARY_DIR) + "/imageio_test_" + name;
}

Image RandomImage(int w, int h, int ch, PixelDepth depth, unsigned seed) {
  Image im = Image::Make(w, h, ch, depth);
  std::mt19937 rng(seed);
  if (depth == PixelDepth::kF32) {
    std::uniform_real_distribution<float> u(-1e4f, 1e4f);
    for (float& f : im.f32) f = u(rng);
  } else {
    std::uniform_int_distribution<int> u(0, im.max_value());
    for (uint16_t& s : im.u16) s = uint16_t(u(rng));
  }
  return im;
}

void ExpectSame(const Image& a, const Image& b) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  ASSERT_EQ(a.channels, b.channels);
  ASSERT_EQ(a.depth, b.depth);
  if (a.is_float()) {
    ASSERT_EQ(a.f32.size(), b.f32.size());
    // Bit-exact (ZIP is lossless), NaN and inf included.
    EXPECT_EQ(std::memcmp(a.f32.data(), b.f32.data(), a.f32.size() * sizeof(float)), 0);
  } else {
    EXPECT_EQ(a.u16, b.u16);
  }
}

TEST(Png, RoundTripsPreserveDepthAndChannels) {
  for (PixelDepth depth : {PixelDepth::kU8, PixelDepth::kU16}) {
    for (int ch : {1, 3, 4}) {
      SCOPED_TRACE(std::string(PixelDepthName(depth)) + " x" + std::to_string(ch));
      const Image im = RandomImage(37, 23, ch, depth, 100 + ch);
      const std::string path = Tmp("rt.png");
      ASSERT_TRUE(WritePng(path, im).ok());
      auto back = ReadPng(path);
      ASSERT_TRUE(back.ok()) << back.error();
      ExpectSame(im, *back);
      auto sniffed = ReadImage(path);
      ASSERT_TRUE(sniffed.ok());
      ExpectSame(im, *sniffed);
      std::remove(path.c_str());
    }
  }
}

TEST(Png, SixteenBitKeepsValuesAbove255) {
  Image im = Image::Make(2, 1, 1, PixelDepth::kU16);
  im.u16 = {65535, 4097};
  const std::string path = Tmp("u16.png");
  ASSERT_TRUE(WriteImage(path, im).ok());
  const cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);  // independent decoder
  ASSERT_EQ(m.depth(), CV_16U);
  EXPECT_EQ(m.at<uint16_t>(0, 1), 4097);
  auto back = ReadImage(path);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->depth, PixelDepth::kU16);
  EXPECT_EQ(back->u16, im.u16);
  std::remove(path.c_str());
}

TEST(Png, ChannelOrderIsRgbOnDisk) {
  Image im = Image::Make(1, 1, 3, PixelDepth::kU8);
  im.u16 = {250, 20, 5};  // red
  const std::string path = Tmp("red.png");
  ASSERT_TRUE(WritePng(path, im).ok());
  const cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);  // BGR
  EXPECT_EQ(m.at<cv::Vec3b>(0, 0)[2], 250);
  EXPECT_EQ(m.at<cv::Vec3b>(0, 0)[0], 5);
  // A file written by OpenCV (BGRA in memory) reads back as RGBA.
  cv::Mat bgra(1, 2, CV_8UC4, cv::Scalar(1, 2, 3, 4));
  ASSERT_TRUE(cv::imwrite(path, bgra));
  auto back = ReadPng(path);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->channels, 4);
  EXPECT_EQ(back->u16[0], 3);  // R
  EXPECT_EQ(back->u16[2], 1);  // B
  EXPECT_EQ(back->u16[3], 4);  // A
  std::remove(path.c_str());
}

TEST(Exr, RoundTripsFloatBitExact) {
  for (int ch = 1; ch <= 4; ++ch) {
    SCOPED_TRACE(ch);
    Image im = RandomImage(41, 17, ch, PixelDepth::kF32, 7 + ch);
    im.f32[0] = std::numeric_limits<float>::infinity();
    im.f32[1] = -0.0f;
    im.f32[2] = std::numeric_limits<float>::denorm_min();
    im.f32[3] = std::numeric_limits<float>::quiet_NaN();
    im.f32[4] = 1.0f + std::numeric_limits<float>::epsilon();
    const std::string path = Tmp("rt.exr");
    ASSERT_TRUE(WriteExr(path, im).ok());
    auto back = ReadExr(path);
    ASSERT_TRUE(back.ok()) << back.error();
    ExpectSame(im, *back);
    std::remove(path.c_str());
  }
}

TEST(Exr, ChannelNamesAndTypeOnDisk) {
  const char* expected[4] = {"Y", "AY", "BGR", "ABGR"};  // ChannelList is sorted by name
  for (int ch = 1; ch <= 4; ++ch) {
    const Image im = RandomImage(5, 4, ch, PixelDepth::kF32, ch);
    const std::string path = Tmp("names.exr");
    ASSERT_TRUE(WriteImage(path, im).ok());
    Imf::InputFile f(path.c_str());  // independent reader
    std::string names;
    for (auto it = f.header().channels().begin(); it != f.header().channels().end(); ++it) {
      names += it.name();
      EXPECT_EQ(it.channel().type, Imf::FLOAT);
    }
    EXPECT_EQ(names, expected[ch - 1]);
    EXPECT_EQ(f.header().dataWindow().max.x, 4);
    EXPECT_EQ(f.header().dataWindow().max.y, 3);
    std::remove(path.c_str());
  }
}

TEST(Exr, ReadsHalfChannelsAndAPartialDataWindow) {
  // Written directly with OpenEXR: HALF RGB, display window 6x4, data window
  // x 2..4, y 1..2.
  const std::string path = Tmp("half.exr");
  {
    Imath::Box2i display(Imath::V2i(0, 0), Imath::V2i(5, 3));
    Imath::Box2i data(Imath::V2i(2, 1), Imath::V2i(4, 2));
    Imf::Header h(display, data);
    for (const char* n : {"R", "G", "B"}) h.channels().insert(n, Imf::Channel(Imf::FLOAT));
    std::vector<float> px(3 * 2 * 3);
    for (size_t i = 0; i < px.size(); ++i) px[i] = 0.25f * float(i + 1);
    Imf::FrameBuffer fb;
    for (int c = 0; c < 3; ++c) {
      fb.insert(c == 0   ? "R"
                : c == 1 ? "G"
                         : "B",
                Imf::Slice::Make(Imf::FLOAT, px.data() + c, data, 12, 36));
    }
    Imf::OutputFile out(path.c_str(), h);
    out.setFrameBuffer(fb);
    out.writePixels(2);
  }
  auto im = ReadExr(path);
  ASSERT_TRUE(im.ok()) << im.error();
  EXPECT_EQ(im->width, 6);
  EXPECT_EQ(im->height, 4);
  EXPECT_EQ(im->channels, 3);
  EXPECT_EQ(im->at(0, 0, 0), 0.0);
  EXPECT_EQ(im->at(2, 1, 0), 0.25);  // first data pixel, R
  EXPECT_EQ(im->at(2, 1, 2), 0.75);  // B
  EXPECT_EQ(im->at(4, 2, 2), 4.5);   // last data pixel, B (value 18 * 0.25)
  EXPECT_EQ(im->at(5, 2, 0), 0.0);
  std::remove(path.c_str());

  // HALF channels convert to float.
  {
    Imf::Header h(3, 1);
    h.channels().insert("Y", Imf::Channel(Imf::HALF));
    // Exactly representable in half.
    std::vector<Imath::half> y = {Imath::half(0.5f), Imath::half(-2.0f), Imath::half(1024.0f)};
    Imf::FrameBuffer fb;
    fb.insert("Y", Imf::Slice(Imf::HALF, reinterpret_cast<char*>(y.data()), sizeof(Imath::half),
                              3 * sizeof(Imath::half)));
    Imf::OutputFile out(path.c_str(), h);
    out.setFrameBuffer(fb);
    out.writePixels(1);
  }
  auto half = ReadImage(path);
  ASSERT_TRUE(half.ok()) << half.error();
  EXPECT_EQ(half->channels, 1);
  EXPECT_EQ(half->f32, (std::vector<float>{0.5f, -2.0f, 1024.0f}));
  std::remove(path.c_str());
}

TEST(ImageIo, ErrorsNameTheFile) {
  auto expect_fail = [](const auto& r, const std::string& path, const std::string& what) {
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().find(path), std::string::npos) << r.error();
    EXPECT_NE(r.error().find(what), std::string::npos) << r.error();
  };
  const std::string missing = Tmp("missing.png");
  expect_fail(ReadImage(missing), missing, "cannot open");
  expect_fail(ReadPng(missing), missing, "cannot open");
  expect_fail(ReadExr(Tmp("missing.exr")), Tmp("missing.exr"), "cannot open");

  const std::string text = Tmp("text.png");
  std::ofstream(text) << "hello, not an image\n";
  expect_fail(ReadImage(text), text, "neither a PNG nor an OpenEXR");
  expect_fail(ReadPng(text), text, "not a PNG");
  expect_fail(ReadExr(text), text, "not an OpenEXR");

  // Truncated files: decode errors, never a crash.
  const Image im = RandomImage(64, 64, 3, PixelDepth::kU8, 1);
  const std::string png = Tmp("trunc.png");
  ASSERT_TRUE(WritePng(png, im).ok());
  std::ifstream in(png, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  std::ofstream(png, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  EXPECT_FALSE(ReadImage(png).ok());
  const std::string exr = Tmp("trunc.exr");
  ASSERT_TRUE(WriteExr(exr, RandomImage(64, 64, 3, PixelDepth::kF32, 2)).ok());
  std::ifstream in2(exr, std::ios::binary);
  std::string eb((std::istreambuf_iterator<char>(in2)), std::istreambuf_iterator<char>());
  in2.close();
  std::ofstream(exr, std::ios::binary) << eb.substr(0, eb.size() / 2);
  auto te = ReadImage(exr);
  expect_fail(te, exr, "cannot read EXR");

  // Depth / format mismatches are errors, not conversions.
  const std::string out_png = Tmp("f.png"), out_exr = Tmp("u.exr");
  expect_fail(WriteImage(out_png, RandomImage(4, 4, 3, PixelDepth::kF32, 3)), out_png, "float32");
  expect_fail(WriteImage(out_exr, RandomImage(4, 4, 3, PixelDepth::kU16, 3)), out_exr, "16-bit");
  expect_fail(WriteImage(Tmp("x.tif"), im), "x.tif", "unknown image format");
  expect_fail(WritePng(out_png, RandomImage(4, 4, 2, PixelDepth::kU8, 3)), out_png, "2 channels");
  const std::string nodir = Tmp("no/such/dir/x.png");
  expect_fail(WritePng(nodir, im), nodir, "cannot write");
  const std::string nodir_exr = Tmp("no/such/dir/x.exr");
  expect_fail(WriteExr(nodir_exr, RandomImage(4, 4, 1, PixelDepth::kF32, 3)), nodir_exr,
              "cannot write EXR");
  const std::string empty_view = Tmp("view.exr");
  expect_fail(WriteExr(empty_view, FloatImageView{}), empty_view, "nothing to write");
  Image broken = im;
  broken.u16.pop_back();
  expect_fail(WritePng(out_png, broken), out_png, "samples");
  for (const auto& p : {text, png, exr}) std::remove(p.c_str());
}

TEST(FlatField, DividesRoundsClipsAndGuards) {
  Image im = Image::Make(4, 1, 4, PixelDepth::kU8);  // RGBA
  im.u16 = {100, 50, 0,  200,                        // v = 0.5 -> 200, 100, 0; alpha kept
            100, 90, 10, 77,    // v = 0.3 -> 333 clipped, 300 clipped, 33.3 -> 33
            10,  11, 12, 13,    // v = 1e-6 -> guarded at 0.01: 1000, 1100, 1200 -> clipped
            7,   7,  7,  255};  // v = 1 -> unchanged
  const std::vector<float> v = {0.5f, 0.3f, 1e-6f, 1.0f};
  auto st = ApplyFlatField(&im, v);
  ASSERT_TRUE(st.ok()) << st.error();
  EXPECT_EQ(st->pixels, 4);
  EXPECT_EQ(st->guarded_pixels, 1);
  EXPECT_EQ(st->clipped_pixels, 2);
  EXPECT_NEAR(st->max_gain, 100.0, 1e-12);
  EXPECT_EQ(im.u16, (std::vector<uint16_t>{200, 100, 0, 200, 255, 255, 33, 77, 255, 255, 255, 13, 7,
                                           7, 7, 255}));
  // Rounding to nearest (exact halves away from zero): 101 / 2 = 50.5 -> 51,
  // 16-bit kept above 255: 40000 / 0.5 = 80000 -> 65535 (clipped).
  Image g = Image::Make(2, 1, 1, PixelDepth::kU16);
  g.u16 = {101, 40000};
  auto gs = ApplyFlatField(&g, {2.0f, 0.5f});
  ASSERT_TRUE(gs.ok());
  EXPECT_EQ(g.u16, (std::vector<uint16_t>{51, 65535}));
  EXPECT_EQ(gs->clipped_pixels, 1);
  // Float: divided, no clipping; alpha kept.
  Image f = Image::Make(2, 1, 2, PixelDepth::kF32);
  f.f32 = {3.0f, 0.5f, -1.0f, 1.0f};
  ASSERT_TRUE(ApplyFlatField(&f, {0.25f, 0.5f}).ok());
  EXPECT_EQ(f.f32, (std::vector<float>{12.0f, 0.5f, -2.0f, 1.0f}));
  // A map of the wrong size is an error.
  auto bad = ApplyFlatField(&f, {1.0f});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("needs 2"), std::string::npos);
  FlatFieldOptions o;
  o.min_v = 0;
  EXPECT_FALSE(ApplyFlatField(&f, {1.0f, 1.0f}, o).ok());
}

}  // namespace
}  // namespace pt

namespace pt {
namespace {

// Issue 15: a header asking for a huge image is refused, naming the file and
// the size, before any pixel buffer is allocated (before: OpenCV or our
// Image::Make tried gigabytes; std::bad_alloc or worse).
TEST(ImageIo, HugeHeadersAreRefusedBeforeDecoding) {
  // PNG: a valid signature and IHDR of 40000 x 40000 (8-bit grey), no pixels.
  const std::string png = Tmp("huge.png");
  {
    const unsigned char bytes[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n',  // signature
                                   0, 0, 0, 13, 'I', 'H', 'D', 'R',             // IHDR, 13 bytes
                                   0, 0, 0x9c, 0x40, 0, 0, 0x9c, 0x40,           // 40000 x 40000
                                   8, 0, 0, 0, 0, 0, 0, 0, 0};                   // depth.., CRC
    std::FILE* f = std::fopen(png.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::fwrite(bytes, 1, sizeof bytes, f);
    std::fclose(f);
  }
  auto p = ReadImage(png);
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.error(), png + ": PNG header (IHDR) gives 40000 x 40000 is larger than the supported "
                             "32768 x 32768 pixels (docs/imageio.md)");
  std::remove(png.c_str());

  // EXR: a 100000 x 100000 display window around a 1 x 1 data window.
  const std::string exr = Tmp("huge.exr");
  {
    Imath::Box2i display(Imath::V2i(0, 0), Imath::V2i(99999, 99999));
    Imath::Box2i data(Imath::V2i(0, 0), Imath::V2i(0, 0));
    Imf::Header h(display, data);
    h.channels().insert("Y", Imf::Channel(Imf::FLOAT));
    float y = 1.0f;
    Imf::FrameBuffer fb;
    fb.insert("Y", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(&y), 4, 4));
    Imf::OutputFile out(exr.c_str(), h);
    out.setFrameBuffer(fb);
    out.writePixels(1);
  }
  auto e = ReadImage(exr);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error(), exr + ": EXR display window 100000 x 100000 is larger than the supported "
                             "32768 x 32768 pixels (docs/imageio.md)");
  std::remove(exr.c_str());
}

}  // namespace
}  // namespace pt
