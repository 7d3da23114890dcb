// `pupiltrack vignette`: runs the built executable (popen) on a sample shot;
// checks the EXR it writes against the shading model and a value by hand,
// and the errors (frame not in frames.csv, bad paths).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "imageio/image_io.h"
#include "lensmodel/shading.h"
#include "lensmodel/shot_lens.h"
#include "tests/cli/cli_test_util.h"

namespace {

namespace fs = std::filesystem;

const std::string kShot = std::string(PT_SHARED_DIR) + "/reference/sample_shots/handheld_48";

std::string Scratch() { return pt::cli_test::Scratch("cli_vignette"); }

using pt::cli_test::Pupiltrack;
using pt::cli_test::RunResult;

TEST(CliVignette, WritesTheModelsMapForTheFrame) {
  const std::string out = Scratch() + "/v.exr";
  fs::remove(out);
  const RunResult r = Pupiltrack("vignette " + kShot + " --frame 1010 -o " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("T2.8"), std::string::npos) << r.output;
  auto im = pt::ReadExr(out);
  ASSERT_TRUE(im.ok()) << im.error();
  ASSERT_EQ(im->width, 1920);
  ASSERT_EQ(im->height, 1080);
  ASSERT_EQ(im->channels, 3);

  // The same map through the library, at the frame's focus and T-stop.
  auto shot = pt::ShotLens::Load(kShot);
  ASSERT_TRUE(shot.ok());
  auto params = shot->ParamsAtFrame(1010);
  auto model = pt::LoadShotShading(kShot);
  ASSERT_TRUE(params.ok() && model.ok());
  const pt::VignetteGrid grid{1920, 1080, 0.0165, params->cx_mm, params->cy_mm};
  const auto v = pt::VignettingMap(*model, grid, 2.8, 1);
  for (size_t p = 0; p < v.size(); p += 997) {
    for (int c = 0; c < 3; ++c) ASSERT_EQ(im->f32[3 * p + c], v[p]) << p;
  }
  // Corner pixel (0, 0) by hand: at T2.8 (a = 0.357) and x ~ 0.79 the iris
  // lies inside both elements (a <= a_f - beta1 x and a <= a_r - beta2 x), so
  // v = v_n(x) = 1 - (alpha1 x^2 + alpha2 x^4 + alpha3 x^6).
  const double dx = (0 - 959.5) * 0.0165 - params->cx_mm;
  const double dy = (0 - 539.5) * 0.0165 - params->cy_mm;
  const double x = std::hypot(dx, dy) / model->params().r0_mm;
  const double x2 = x * x;
  const double vn = 1 - (0.28 * x2 + 0.06 * x2 * x2 + 0.01 * x2 * x2 * x2);
  ASSERT_LE(1 / 2.8, 0.78 - 0.05 * x2 + 0.01 * x2 * x2 - 0.45 * x);
  ASSERT_LE(1 / 2.8, 0.72 - 0.04 * x2 - 0.35 * x);
  EXPECT_NEAR(im->f32[0], vn, 1e-6);  // float32 values and float32 coefficients
  // Largest value next to the lens centre (957.3, 540.2 px): v = 1 there.
  EXPECT_FLOAT_EQ(im->f32[3 * (540 * 1920 + 957)], 1.0f);
}

TEST(CliVignette, TstopOverrideShowsOpticalVignetting) {
  const std::string a = Scratch() + "/t28.exr", b = Scratch() + "/t1.exr";
  ASSERT_EQ(Pupiltrack("vignette " + kShot + " --frame 1001 -o " + a).code, 0);
  ASSERT_EQ(Pupiltrack("vignette " + kShot + " --frame 1001 --tstop 1.0 -o " + b).code, 0);
  auto ia = pt::ReadExr(a), ib = pt::ReadExr(b);
  ASSERT_TRUE(ia.ok() && ib.ok());
  // Wide open the elements clip the iris off axis: darker corners.
  EXPECT_LT(ib->f32[0], ia->f32[0] - 0.05f);
}

TEST(CliVignette, Errors) {
  const std::string out = Scratch() + "/e.exr";
  RunResult r = Pupiltrack("vignette " + kShot + " --frame 5 -o " + out);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("frames.csv: frame 5 not found"), std::string::npos) << r.output;
  r = Pupiltrack("vignette /no/such/shot --frame 1001 -o " + out);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("/no/such/shot/shot.json"), std::string::npos) << r.output;
  r = Pupiltrack("vignette " + kShot + " --frame 1001 -o " + Scratch() + "/v.png");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("v.png"), std::string::npos) << r.output;
  r = Pupiltrack("vignette " + kShot + " --frame 1001 -o /no/such/dir/v.exr");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("/no/such/dir/v.exr"), std::string::npos) << r.output;
  r = Pupiltrack("vignette " + kShot + " -o " + out);  // --frame missing
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("--frame"), std::string::npos) << r.output;
  // A shot without lens_shading.bin: the error names the file.
  const std::string shot = Scratch() + "/noshading";
  fs::create_directories(shot);
  for (const char* f : {"shot.json", "frames.csv", "lens_distortion.bin"}) {
    fs::copy_file(kShot + "/" + f, shot + "/" + f, fs::copy_options::overwrite_existing);
  }
  fs::remove(shot + "/lens_shading.bin");
  r = Pupiltrack("vignette " + shot + " --frame 1001 -o " + out);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("lens_shading.bin: cannot open"), std::string::npos) << r.output;
  r = Pupiltrack("vignette --help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.output.find("docs/shading.md"), std::string::npos);
}

}  // namespace
