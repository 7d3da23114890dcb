// lens_distortion.bin and frames.csv readers (FORMATS.md, seed 17-18): focus
// dependence, validation and clear errors on bad input; ShotLens per frame.
#include "lensmodel/lens_data.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/binary_io.h"
#include "lensmodel/shot_lens.h"

namespace pt {
namespace {

namespace fs = std::filesystem;

// 42 plausible values: S_min 350 mm, a_nom 45.455 mm, f = 32 + 1.2 d_n + ...
std::vector<float> GoodValues() {
  std::vector<float> v = {350.0f, 45.455f};
  const float poly[10][4] = {{32.0f, 1.25f, 0.38f, -0.13f},
                             {-0.04f, -0.0014f, -0.0046f, 0},
                             {-0.028f, 0.0036f, 0.0019f, 0.0014f},
                             {0.0187f, -1.6e-4f, 8.6e-4f, 0},
                             {-0.0042f, 4.9e-4f, 0, 0},
                             {8.2e-4f, -1.7e-4f, 0, 0},
                             {-3.6e-5f, 1.1e-5f, 0, 0},
                             {-1.97e-4f, 1.1e-5f, 0, 0},
                             {-2.36f, 0.3f, -0.1f, 0.02f},
                             {-0.937f, 0.1f, 0, 0}};
  for (const auto& p : poly) v.insert(v.end(), p, p + 4);
  return v;
}

class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(PT_BINARY_DIR) / "tmp_lens_data_test" /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  void WriteText(const std::string& name, const std::string& text) const {
    std::ofstream(Path(name)) << text;
  }
  fs::path dir_;
};

TEST(LensData, CubicAndFocusNormalisation) {
  auto lens = LensDataFromValues(GoodValues(), "x.bin");
  ASSERT_TRUE(lens.ok()) << lens.error();
  EXPECT_EQ(NormalizedFocus(*lens, 3500.0), 0.1);
  EXPECT_EQ(NormalizedFocus(*lens, std::numeric_limits<double>::infinity()), 0.0);
  EXPECT_THROW(NormalizedFocus(*lens, 0.0), std::invalid_argument);
  EXPECT_THROW(NormalizedFocus(*lens, -5.0), std::invalid_argument);
  EXPECT_THROW(NormalizedFocus(*lens, NAN), std::invalid_argument);
  // Every parameter: p0 + p1 d + p2 d^2 + p3 d^3, with the float32 coefficients.
  const std::vector<float> v = GoodValues();
  for (double focus : {350.0, 600.0, 1234.5, 1e6}) {
    const double d = 350.0 / focus;
    const LensParams p = EvaluateLensParams(*lens, focus);
    EXPECT_EQ(p.d_n, d);
    const double got[10] = {p.f_mm, p.cx_mm, p.cy_mm, p.K1,    p.K2,
                            p.K3,   p.P1,    p.P2,    p.S1_mm, p.S2_mm};
    for (int i = 0; i < 10; ++i) {
      double c[4];
      for (int k = 0; k < 4; ++k) c[k] = double(v[2 + 4 * i + k]);
      const double expect = c[0] + c[1] * d + c[2] * d * d + c[3] * d * d * d;
      EXPECT_NEAR(got[i], expect, 1e-15 * std::max(1.0, std::abs(expect))) << LensParamName(i);
    }
  }
  const LensParams inf = EvaluateLensParams(*lens, std::numeric_limits<double>::infinity());
  EXPECT_EQ(inf.f_mm, 32.0);
  EXPECT_EQ(inf.d_n, 0.0);
  // Round trip to float32 values.
  EXPECT_EQ(LensDataToValues(*lens), v);
}

TEST(LensData, RejectsBadValues) {
  auto v = GoodValues();
  v[0] = -350.0f;
  auto r = LensDataFromValues(v, "lens_distortion.bin");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("lens_distortion.bin: value 1 (S_min)"), std::string::npos) << r.error();
  v = GoodValues();
  v[1] = 0.0f;
  r = LensDataFromValues(v, "lens_distortion.bin");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("value 2 (a_nom)"), std::string::npos) << r.error();
  // f = 10 - 30 d_n: f <= 0 from d_n = 1/3 (focus 1050 mm) to S_min.
  v = GoodValues();
  v[2] = 10.0f;
  v[3] = -30.0f;
  v[4] = v[5] = 0.0f;
  r = LensDataFromValues(v, "lens_distortion.bin");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("f (values 3-6)"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("d_n = 1"), std::string::npos) << r.error();
  // f with an interior minimum below zero (positive at both ends):
  // 1 - 8 d + 8 d^2 has its minimum -1 at d = 0.5.
  v = GoodValues();
  v[2] = 1.0f;
  v[3] = -8.0f;
  v[4] = 8.0f;
  v[5] = 0.0f;
  r = LensDataFromValues(v, "lens_distortion.bin");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("d_n = 0.5"), std::string::npos) << r.error();
  v = GoodValues();
  v[20] = std::numeric_limits<float>::quiet_NaN();
  r = LensDataFromValues(v, "lens_distortion.bin");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("value 21 (byte 80)"), std::string::npos) << r.error();
  v.resize(41);
  EXPECT_FALSE(LensDataFromValues(v, "lens_distortion.bin").ok());
}

TEST_F(TempDir, LensFileErrors) {
  ASSERT_TRUE(WriteFloat32File(Path("good.bin"), GoodValues()).ok());
  auto good = ReadLensData(Path("good.bin"));
  ASSERT_TRUE(good.ok()) << good.error();
  EXPECT_EQ(good->a_nom_mm, double(45.455f));

  auto v = GoodValues();
  v.push_back(1.0f);
  ASSERT_TRUE(WriteFloat32File(Path("long.bin"), v).ok());
  auto r = ReadLensData(Path("long.bin"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("long.bin: 172 bytes, expected 168"), std::string::npos) << r.error();

  v = GoodValues();
  v[7] = std::numeric_limits<float>::infinity();
  ASSERT_TRUE(WriteFloat32File(Path("inf.bin"), v).ok());
  r = ReadLensData(Path("inf.bin"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("inf.bin: value 8 (byte 28) is not finite"), std::string::npos)
      << r.error();

  r = ReadLensData(Path("missing.bin"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("missing.bin: cannot open"), std::string::npos) << r.error();
  WriteText("empty.bin", "");
  EXPECT_FALSE(ReadLensData(Path("empty.bin")).ok());
}

TEST_F(TempDir, FramesCsv) {
  WriteText("frames.csv",
            "frame,focus_mm,tstop,entrance_pupil_mm,zoom,timecode\n"
            "1001,3000.0,2.8,112.5,0,01:00:00:00\n"
            "\n"
            "1002,inf,4.0,110.25,0,01:00:00:01\n"
            "1005,350,2.8,-3.5,0,01:00:00:04\n");
  auto rows = ReadFramesCsv(Path("frames.csv"));
  ASSERT_TRUE(rows.ok()) << rows.error();
  ASSERT_EQ(rows->size(), 3u);
  EXPECT_EQ((*rows)[0].frame, 1001);
  EXPECT_EQ((*rows)[0].focus_mm, 3000.0);
  EXPECT_EQ((*rows)[0].tstop, 2.8);
  EXPECT_EQ((*rows)[0].entrance_pupil_mm, 112.5);
  EXPECT_TRUE(std::isinf((*rows)[1].focus_mm));
  EXPECT_EQ((*rows)[1].line, 4);
  EXPECT_EQ((*rows)[2].entrance_pupil_mm, -3.5);
  // Columns in another order.
  WriteText("reordered.csv", "tstop,entrance_pupil_mm,frame,focus_mm\n2.8,100,7,500\n");
  rows = ReadFramesCsv(Path("reordered.csv"));
  ASSERT_TRUE(rows.ok()) << rows.error();
  EXPECT_EQ((*rows)[0].frame, 7);
  EXPECT_EQ((*rows)[0].focus_mm, 500.0);
}

TEST_F(TempDir, FramesCsvErrors) {
  struct Case {
    std::string text, expect;
  };
  const std::vector<Case> cases = {
      {"frame,focus_mm,tstop,entrance_pupil_mm\n1,-3000,2.8,100\n",
       "bad.csv: line 2, column focus_mm: -3000 must be > 0"},
      {"frame,focus_mm,tstop,entrance_pupil_mm\n1,0,2.8,100\n",
       "line 2, column focus_mm: 0 must be > 0"},
      {"frame,focus_mm,tstop,entrance_pupil_mm\n1,-inf,2.8,100\n", "line 2, column focus_mm"},
      {"frame,focus_mm,tstop,entrance_pupil_mm\n1,nan,2.8,100\n", "line 2, column focus_mm"},
      {"frame,focus_mm,tstop,entrance_pupil_mm\n1,3000,0,100\n",
       "line 2, column tstop: 0 must be > 0"},
      {"frame,focus_mm,tstop,entrance_pupil_mm\n1,3000,2.8,abc\n",
       "line 2, column entrance_pupil_mm: 'abc' is not a number"},
      {"frame,focus_mm,tstop,entrance_pupil_mm\n1,3000,2.8,inf\n",
       "line 2, column entrance_pupil_mm"},
      {"frame,focus_mm,tstop,entrance_pupil_mm\n1.5,3000,2.8,100\n",
       "line 2, column frame: '1.5' is not an integer"},
      {"frame,focus_mm,tstop,entrance_pupil_mm\n5,3000,2.8,100\n5,3000,2.8,100\n",
       "line 3, column frame: frame 5 does not increase"},
      {"frame,focus_mm,tstop,entrance_pupil_mm\n5,3000,2.8,100\n4,3000,2.8,100\n",
       "line 3, column frame: frame 4 does not increase"},
      {"frame,focus_mm,tstop\n5,3000,2.8\n", "lacks required column 'entrance_pupil_mm'"},
      {"frame,focus_mm,tstop,entrance_pupil_mm\n5,3000,2.8\n", "line 2: 3 fields"},
      {"frame,focus_mm,tstop,entrance_pupil_mm\n", "no frame rows"},
      {"", "empty file"},
  };
  for (const auto& c : cases) {
    WriteText("bad.csv", c.text);
    auto r = ReadFramesCsv(Path("bad.csv"));
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_NE(r.error().find(c.expect), std::string::npos)
        << r.error() << "\nexpected: " << c.expect;
  }
  EXPECT_FALSE(ReadFramesCsv(Path("nope.csv")).ok());
}

// A shot folder with a focus pull: per-frame cameras, fixed focus, no pupil
// shift, frame not found.
class ShotLensTest : public TempDir {
 protected:
  void SetUp() override {
    TempDir::SetUp();
    ShotManifest m;
    m.fps = 24;
    m.width = 1920;
    m.height = 1080;
    m.pixel_pitch_mm = 0.0165;
    m.lens_type = "spherical";
    m.lens_name = "test";
    m.lens_serial = "T-1";
    ASSERT_TRUE(WriteShotManifest(dir_.string(), m).ok());
    ASSERT_TRUE(WriteFloat32File(Path("lens_distortion.bin"), GoodValues()).ok());
    WriteText("frames.csv",
              "frame,focus_mm,tstop,entrance_pupil_mm\n"
              "10,3500,2.8,120\n11,1750,2.8,121\n12,inf,2.8,119\n");
  }
};

TEST_F(ShotLensTest, PerFrameCameras) {
  auto shot = ShotLens::Load(dir_.string());
  ASSERT_TRUE(shot.ok()) << shot.error();
  EXPECT_TRUE(shot->warnings().empty());
  auto c10 = shot->CameraAtFrame(10), c11 = shot->CameraAtFrame(11), c12 = shot->CameraAtFrame(12);
  ASSERT_TRUE(c10.ok() && c11.ok() && c12.ok());
  EXPECT_EQ(c10->params().d_n, 0.1);
  EXPECT_EQ(c11->params().d_n, 0.2);
  EXPECT_EQ(c12->params().d_n, 0.0);
  EXPECT_EQ(c11->entrance_pupil_mm(), 121.0);
  EXPECT_NEAR(c11->T_B_C().translation().z() - c10->T_B_C().translation().z(), 0.001, 1e-15);
  EXPECT_EQ(c12->params().f_mm, double(32.0f));
  EXPECT_EQ(c10->width(), 1920);

  auto missing = shot->CameraAtFrame(13);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("frames.csv: frame 13 not found (frames 10-12"), std::string::npos)
      << missing.error();
  EXPECT_FALSE(shot->ParamsAtFrame(9).ok());
  EXPECT_THROW(shot->CameraAtIndex(3), std::out_of_range);

  ShotLensOptions fixed;
  fixed.fixed_focus = true;
  fixed.camera.pupil_shift = false;
  auto shot_fixed = ShotLens::Load(dir_.string(), fixed);
  ASSERT_TRUE(shot_fixed.ok()) << shot_fixed.error();
  auto f11 = shot_fixed->CameraAtFrame(11);
  ASSERT_TRUE(f11.ok());
  EXPECT_EQ(f11->params().d_n, 0.1);
  EXPECT_EQ(f11->entrance_pupil_mm(), 120.0);
  EXPECT_EQ(f11->params().S1_mm, 0.0);
  EXPECT_EQ(f11->params().S2_mm, 0.0);
  EXPECT_FALSE(shot_fixed->CameraAtFrame(13).ok());
}

TEST_F(ShotLensTest, CloseFocusWarnsAndBadPartsFail) {
  WriteText("frames.csv", "frame,focus_mm,tstop,entrance_pupil_mm\n1,300,2.8,120\n");
  auto shot = ShotLens::Load(dir_.string());
  ASSERT_TRUE(shot.ok()) << shot.error();
  ASSERT_EQ(shot->warnings().size(), 1u);
  EXPECT_NE(shot->warnings()[0].find("closer than S_min"), std::string::npos);

  // f(d_n) = 32 - 20 d_n: positive on [0, 1], negative at focus 200 mm (d_n 1.75).
  auto v = GoodValues();
  v[3] = -20.0f;
  v[4] = v[5] = 0.0f;
  ASSERT_TRUE(WriteFloat32File(Path("lens_distortion.bin"), v).ok());
  WriteText("frames.csv", "frame,focus_mm,tstop,entrance_pupil_mm\n1,3000,2.8,120\n2,200,2.8,1\n");
  shot = ShotLens::Load(dir_.string());
  ASSERT_FALSE(shot.ok());
  EXPECT_NE(shot.error().find("line 3, column focus_mm"), std::string::npos) << shot.error();

  // A damaged lens file surfaces its own error.
  std::ofstream(Path("lens_distortion.bin"), std::ios::binary) << "short";
  shot = ShotLens::Load(dir_.string());
  ASSERT_FALSE(shot.ok());
  EXPECT_NE(shot.error().find("lens_distortion.bin: 5 bytes"), std::string::npos) << shot.error();
  fs::remove(Path("shot.json"));
  EXPECT_FALSE(ShotLens::Load(dir_.string()).ok());
}

// Issue 15: lens data outside the physical ranges is refused at load with the
// file and the value range (before: K1 = 1e30 loaded, and the solve exited 0
// with 0 of 24 frames solved).
TEST(LensData, RejectsImplausibleValues) {
  struct Case {
    int value;  // 0-based index into the 42 values
    float v;
    std::string needle;
  };
  const Case cases[] = {
      {14, 1e30f, "lens_distortion.bin: K1 (values 15-18) reaches 1e+30 at d_n = 0, outside the "
                  "plausible [-10, 10]"},
      {15, -50.0f, "K1 (values 15-18) reaches -49.9"},  // at d_n = 1: 0.0187 - 50 + 8.6e-4
      {18, 11.0f, "K2 (values 19-22) reaches 11.0005 at d_n = 1"},
      {26, 2.0f, "P1 (values 27-30) reaches 2.00001 at d_n = 1"},
      {34, -1e4f, "S1 (values 35-38) reaches -10000 at d_n = 0"},
      {6, 30.0f, "cx (values 7-10) reaches 30 at d_n = 0, outside the plausible [-22.7275, 22.7275]"},
      {2, 5000.0f, "f (values 3-6) reaches 5001.5 at d_n = 1"},
      {0, 1e7f, "value 1 (S_min) is 1e+07 mm, outside the plausible (0, 100000] mm"},
      {1, 1e4f, "value 2 (a_nom) is 10000 mm, outside the plausible (0, 200] mm"},
  };
  for (const Case& c : cases) {
    auto v = GoodValues();
    v[size_t(c.value)] = c.v;
    auto r = LensDataFromValues(v, "lens_distortion.bin");
    ASSERT_FALSE(r.ok()) << c.needle;
    EXPECT_NE(r.error().find(c.needle), std::string::npos) << r.error() << "\nexpected: " << c.needle;
  }
  // At the bounds: accepted.
  auto v = GoodValues();
  v[14] = 10.0f;
  v[15] = v[16] = v[17] = 0.0f;
  EXPECT_TRUE(LensDataFromValues(v, "lens_distortion.bin").ok());
}

// Issue 15: frames.csv values outside the physical ranges, with file, line and column.
TEST_F(TempDir, FramesCsvImplausibleValues) {
  const std::string h = "frame,focus_mm,tstop,entrance_pupil_mm\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {h + "1,1e-300,2.8,100\n", "line 2, column focus_mm: 1e-300 mm is closer than the plausible 10 mm"},
      {h + "1,3000,1e300,100\n", "line 2, column tstop: 1e300 is outside the plausible [0.5, 128]"},
      {h + "1,3000,0.1,100\n", "line 2, column tstop: 0.1 is outside the plausible [0.5, 128]"},
      {h + "1,3000,2.8,1e300\n",
       "line 2, column entrance_pupil_mm: 1e300 mm is outside the plausible [-2000, 2000] mm"},
      {h + "-1,3000,2.8,100\n", "line 2, column frame: -1 is outside [0, 4294967295]"},
      {h + "4294967296,3000,2.8,100\n", "line 2, column frame: 4294967296 is outside [0, 4294967295]"},
  };
  for (const auto& c : cases) {
    WriteText("bad.csv", c.first);
    auto r = ReadFramesCsv(Path("bad.csv"));
    ASSERT_FALSE(r.ok()) << c.first;
    EXPECT_NE(r.error().find(Path("bad.csv") + ": " + c.second), std::string::npos)
        << r.error() << "\nexpected: " << c.second;
  }
  WriteText("ok.csv", h + "0,10,0.5,-2000\n4294967295,inf,128,2000\n");
  auto ok = ReadFramesCsv(Path("ok.csv"));
  ASSERT_TRUE(ok.ok()) << ok.error();
}

// Issue 15: focus closer than S_min extrapolates the cubics; where that leaves
// the plausible ranges the frame is refused, naming its line.
TEST_F(ShotLensTest, ExtrapolatedCloseFocusOutsideTheRangesFails) {
  // K1 = 0.0187 - 1.6e-4 d_n + 8.6e-4 d_n^2 + 0.1 d_n^3: 0.12 at S_min, 12.5 at
  // focus 70 mm (d_n 5, where f = 31.5 mm is still fine).
  auto v = GoodValues();
  v[17] = 0.1f;
  ASSERT_TRUE(WriteFloat32File(Path("lens_distortion.bin"), v).ok());
  WriteText("frames.csv", "frame,focus_mm,tstop,entrance_pupil_mm\n1,3000,2.8,120\n2,70,2.8,120\n");
  auto shot = ShotLens::Load(dir_.string());
  ASSERT_FALSE(shot.ok());
  EXPECT_NE(shot.error().find("frames.csv: line 3, column focus_mm: at focus 70 mm: the lens data "
                              "give K1 = 12.5"),
            std::string::npos)
      << shot.error();
  WriteText("frames.csv", "frame,focus_mm,tstop,entrance_pupil_mm\n1,3000,2.8,120\n2,300,2.8,120\n");
  shot = ShotLens::Load(dir_.string());
  ASSERT_TRUE(shot.ok()) << shot.error();
}

}  // namespace
}  // namespace pt
