// `pupiltrack devignette`: runs the built executable (popen) on flat plates
// made vignetted with the shading model of a sample shot (8-bit RGB PNG,
// 16-bit grey PNG, float EXR); the result must be flat again, depth and format
// kept, clipping reported; and the errors.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "imageio/image_io.h"
#include "lensmodel/shading.h"
#include "lensmodel/shot_lens.h"
#include "tests/cli/cli_test_util.h"

namespace {

namespace fs = std::filesystem;

const std::string kShot = std::string(PT_SHARED_DIR) + "/reference/sample_shots/handheld_48";

std::string Scratch() { return pt::cli_test::Scratch("cli_devignette"); }

using pt::cli_test::Pupiltrack;
using pt::cli_test::RunResult;

// A plate of constant value `level` times v (the shot's vignetting at frame 1001).
pt::Image VignettedPlate(int channels, pt::PixelDepth depth, double level,
                         std::vector<float>* v_out) {
  auto shot = pt::ShotLens::Load(kShot);
  auto params = shot->ParamsAtFrame(1001);
  auto model = pt::LoadShotShading(kShot);
  const pt::VignetteGrid grid{1920, 1080, 0.0165, params->cx_mm, params->cy_mm};
  const auto v = pt::VignettingMap(*model, grid, 2.8, 2);
  pt::Image im = pt::Image::Make(1920, 1080, channels, depth);
  for (size_t p = 0; p < v.size(); ++p) {
    for (int c = 0; c < channels; ++c) {
      const double x = level * v[p];
      if (im.is_float()) {
        im.f32[p * channels + c] = float(x);
      } else {
        im.u16[p * channels + c] = uint16_t(std::lround(x));
      }
    }
  }
  if (v_out) *v_out = v;
  return im;
}

TEST(CliDevignette, FlattensEightBitRgbPng) {
  const std::string in = Scratch() + "/in8.png", out = Scratch() + "/out8.png";
  ASSERT_TRUE(pt::WritePng(in, VignettedPlate(3, pt::PixelDepth::kU8, 200, nullptr)).ok());
  const RunResult r = Pupiltrack("devignette " + kShot + " --frame 1001 " + in + " -o " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("clipped pixels: 0 "), std::string::npos) << r.output;
  auto im = pt::ReadPng(out);
  ASSERT_TRUE(im.ok()) << im.error();
  EXPECT_EQ(im->depth, pt::PixelDepth::kU8);
  EXPECT_EQ(im->channels, 3);
  // Input rounding (<= 0.5) divided by v >= 0.8, then output rounding: |out - 200| <= 1.
  for (uint16_t s : im->u16) ASSERT_LE(std::abs(int(s) - 200), 1);
}

TEST(CliDevignette, FlattensSixteenBitGreyPngAndReportsClipping) {
  std::vector<float> v;
  const std::string in = Scratch() + "/in16.png", out = Scratch() + "/out16.png";
  ASSERT_TRUE(pt::WritePng(in, VignettedPlate(1, pt::PixelDepth::kU16, 50000, &v)).ok());
  RunResult r = Pupiltrack("devignette " + kShot + " --frame 1001 " + in + " -o " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  auto im = pt::ReadPng(out);
  ASSERT_TRUE(im.ok()) << im.error();
  EXPECT_EQ(im->depth, pt::PixelDepth::kU16);
  EXPECT_EQ(im->channels, 1);
  for (uint16_t s : im->u16) ASSERT_LE(std::abs(int(s) - 50000), 1);

  // A saturated 16-bit plate: every pixel whose 65535 / v rounds above 65535
  // is clipped, and the count is reported.
  pt::Image sat = pt::Image::Make(1920, 1080, 1, pt::PixelDepth::kU16);
  for (auto& s : sat.u16) s = 65535;
  ASSERT_TRUE(pt::WritePng(in, sat).ok());
  r = Pupiltrack("devignette " + kShot + " --frame 1001 " + in + " -o " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  long long expected = 0;
  for (float g : v) expected += std::round(65535.0 / g) > 65535 ? 1 : 0;
  EXPECT_GT(expected, 1000000);
  EXPECT_NE(r.output.find("clipped pixels: " + std::to_string(expected) + " "), std::string::npos)
      << r.output;
}

TEST(CliDevignette, FlattensFloatExr) {
  const std::string in = Scratch() + "/in.exr", out = Scratch() + "/out.exr";
  ASSERT_TRUE(pt::WriteExr(in, VignettedPlate(4, pt::PixelDepth::kF32, 0.75, nullptr)).ok());
  const RunResult r = Pupiltrack("devignette " + kShot + " --frame 1001 " + in + " -o " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  auto im = pt::ReadExr(out);
  ASSERT_TRUE(im.ok()) << im.error();
  ASSERT_EQ(im->channels, 4);
  for (size_t p = 0; p < im->pixels(); p += 7) {
    for (int c = 0; c < 3; ++c) ASSERT_NEAR(im->f32[4 * p + c], 0.75f, 2e-7f);
    // Alpha is not a colour: untouched (it was 0.75 v).
  }
  EXPECT_LT(im->f32[3], 0.7f);
}

TEST(CliDevignette, Errors) {
  const std::string in = Scratch() + "/small.png", out = Scratch() + "/o.png";
  ASSERT_TRUE(pt::WritePng(in, pt::Image::Make(10, 10, 1, pt::PixelDepth::kU8)).ok());
  RunResult r = Pupiltrack("devignette " + kShot + " --frame 1001 " + in + " -o " + out);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("small.png: image is 10x10, the shot (shot.json) is 1920x1080"),
            std::string::npos)
      << r.output;
  r = Pupiltrack("devignette " + kShot + " --frame 1001 " + Scratch() + "/none.png -o " + out);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("none.png: cannot open"), std::string::npos) << r.output;
  r = Pupiltrack("devignette " + kShot + " --frame 1001 " + in + " -o " + Scratch() + "/o.exr");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("output format must match"), std::string::npos) << r.output;
  r = Pupiltrack("devignette " + kShot + " --frame 99 " + in + " -o " + out);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("frame 99 not found"), std::string::npos) << r.output;
  r = Pupiltrack("devignette /no/such/shot --frame 1001 " + in + " -o " + out);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("/no/such/shot/"), std::string::npos) << r.output;
  r = Pupiltrack("devignette --help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.output.find("clipped"), std::string::npos);
}

}  // namespace
