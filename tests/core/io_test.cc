// Tests of core/: float32 blob files, CSV tables, shot.json.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/binary_io.h"
#include "core/csv.h"
#include "core/shot.h"

namespace fs = std::filesystem;

namespace {

std::string TempDir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("pt_core_test_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

TEST(BinaryIo, LittleEndianRoundTrip) {
  std::vector<uint8_t> b;
  pt::AppendU16(b, 0xBEEF);
  pt::AppendI16(b, -12345);
  pt::AppendU32(b, 0xDEADBEEFu);
  pt::AppendF32(b, 3.25f);
  ASSERT_EQ(b.size(), 12u);
  EXPECT_EQ(b[0], 0xEF);  // least significant byte first
  EXPECT_EQ(b[1], 0xBE);
  EXPECT_EQ(pt::LoadU16(b.data()), 0xBEEF);
  EXPECT_EQ(pt::LoadI16(b.data() + 2), -12345);
  EXPECT_EQ(pt::LoadU32(b.data() + 4), 0xDEADBEEFu);
  EXPECT_EQ(pt::LoadF32(b.data() + 8), 3.25f);
}

TEST(BinaryIo, Float32FileSizeAndFiniteChecks) {
  const std::string dir = TempDir("f32");
  const std::string path = dir + "/lens_k61.bin";
  std::vector<float> v(45);
  for (int i = 0; i < 45; ++i) v[i] = 0.5f * float(i);
  ASSERT_TRUE(pt::WriteFloat32File(path, v).ok());
  auto r = pt::ReadFloat32File(path, {45});
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(*r, v);

  auto wrong = pt::ReadFloat32File(path, {12, 19});
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.error().find("lens_k61.bin"), std::string::npos);
  EXPECT_NE(wrong.error().find("180 bytes"), std::string::npos);

  v[6] = std::numeric_limits<float>::quiet_NaN();
  ASSERT_TRUE(pt::WriteFloat32File(path, v).ok());
  auto nan = pt::ReadFloat32File(path, {45});
  ASSERT_FALSE(nan.ok());
  EXPECT_NE(nan.error().find("value 7 (byte 24)"), std::string::npos) << nan.error();

  auto missing = pt::ReadFloat32File(dir + "/nope.bin", {45});
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("nope.bin"), std::string::npos);
}

TEST(Csv, ReadsColumnsAndNamesErrors) {
  const std::string dir = TempDir("csv");
  const std::string path = dir + "/frames.csv";
  WriteText(path,
            "frame,focus_mm,tstop,entrance_pupil_mm,zoom\n"
            "1001,3000.0,2.8,112.50,32\n"
            "\n"
            "1002,inf,2.8,abc,32\n");
  auto t = pt::CsvTable::Read(path, {"frame", "focus_mm", "tstop", "entrance_pupil_mm"});
  ASSERT_TRUE(t.ok()) << t.error();
  ASSERT_EQ(t->rows(), 2u);
  EXPECT_EQ(t->line(1), 4);  // the blank line is skipped but counted
  EXPECT_EQ(*t->GetInt(0, "frame"), 1001);
  EXPECT_DOUBLE_EQ(*t->GetDouble(0, "entrance_pupil_mm"), 112.5);
  EXPECT_FALSE(t->GetDouble(1, "focus_mm").ok());  // inf needs allow_inf
  EXPECT_TRUE(std::isinf(*t->GetDouble(1, "focus_mm", true)));
  auto bad = t->GetDouble(1, "entrance_pupil_mm");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("line 4, column entrance_pupil_mm"), std::string::npos)
      << bad.error();
  auto missing = pt::CsvTable::Read(path, {"frame", "iris"});
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("'iris'"), std::string::npos);

  WriteText(path, "frame,focus_mm\n1001\n");
  auto short_row = pt::CsvTable::Read(path);
  ASSERT_FALSE(short_row.ok());
  EXPECT_NE(short_row.error().find("line 2"), std::string::npos);
}

TEST(Shot, ManifestRoundTripAndErrors) {
  const std::string dir = TempDir("shot");
  pt::ShotManifest m;
  m.fps = 23.976;
  m.width = 1920;
  m.height = 1080;
  m.pixel_pitch_mm = 0.0165;
  m.lens_type = "spherical";
  m.lens_name = "S7/i 32mm";
  m.lens_serial = "SYN-0001";
  ASSERT_TRUE(pt::WriteShotManifest(dir, m).ok());
  auto r = pt::ReadShotManifest(dir);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_DOUBLE_EQ(r->fps, 23.976);
  EXPECT_EQ(r->width, 1920);
  EXPECT_EQ(r->lens_name, "S7/i 32mm");

  WriteText(dir + "/shot.json",
            R"({"format": "pupiltrack-shot/1", "fps": 24, "image": {"width": 1920,
                "pixel_pitch_mm": 0.0165}, "lens": {"type": "spherical"}, "extra": 1})");
  auto no_height = pt::ReadShotManifest(dir);
  ASSERT_FALSE(no_height.ok());
  EXPECT_NE(no_height.error().find("image.height"), std::string::npos) << no_height.error();

  WriteText(dir + "/shot.json", "{not json");
  EXPECT_FALSE(pt::ReadShotManifest(dir).ok());
}

// Issue 15: numbers outside the physical ranges are refused at the reader with
// the file, the key and the range (before: a width of 3e9 overflowed into
// "must be > 0" later, a pitch of 1e300 was accepted and a 2e9 x 2e9 image
// surfaced as std::bad_alloc in the solve).
TEST(Shot, ImplausibleNumbersNameTheFileKeyAndRange) {
  const std::string dir = TempDir("shot_ranges");
  const std::string path = dir + "/shot.json";
  auto manifest = [](const std::string& fps, const std::string& w, const std::string& h,
                     const std::string& pitch) {
    return R"({"format": "pupiltrack-shot/1", "fps": )" + fps + R"(, "image": {"width": )" + w +
           R"(, "height": )" + h + R"(, "pixel_pitch_mm": )" + pitch +
           R"(}, "lens": {"type": "spherical"}})";
  };
  WriteText(path, manifest("24", "1920", "1080", "0.0165"));
  ASSERT_TRUE(pt::ReadShotManifest(dir).ok());
  struct Case {
    std::string fps, w, h, pitch, key, range;
  };
  const Case cases[] = {
      {"24", "3000000000", "1080", "0.0165", "'image.width' is 3000000000", "[1, 32768]"},
      {"24", "2000000000", "2000000000", "0.0165", "'image.width' is 2000000000", "[1, 32768]"},
      {"24", "1920", "32769", "0.0165", "'image.height' is 32769", "[1, 32768]"},
      {"24", "1920", "18446744073709551615", "0.0165", "'image.height' is 18446744073709551615",
       "[1, 32768]"},
      {"24", "1920", "-5", "0.0165", "'image.height' is -5", "[1, 32768]"},
      {"24", "1920", "1080", "1e300", "'image.pixel_pitch_mm' is 1e+300", "[0.0001, 1]"},
      {"24", "1920", "1080", "1e-9", "'image.pixel_pitch_mm' is 1e-09", "[0.0001, 1]"},
      {"1e6", "1920", "1080", "0.0165", "'fps' is 1000000", "[1, 1000]"},
      {"0.001", "1920", "1080", "0.0165", "'fps' is 0.001", "[1, 1000]"},
  };
  for (const Case& c : cases) {
    WriteText(path, manifest(c.fps, c.w, c.h, c.pitch));
    auto r = pt::ReadShotManifest(dir);
    ASSERT_FALSE(r.ok()) << c.key;
    EXPECT_EQ(r.error().rfind(path + ": key " + c.key, 0), 0u) << r.error();
    EXPECT_NE(r.error().find(c.range), std::string::npos) << r.error();
  }
  // The limits themselves are accepted.
  WriteText(path, manifest("1000", "32768", "1", "1"));
  auto edge = pt::ReadShotManifest(dir);
  ASSERT_TRUE(edge.ok()) << edge.error();
  EXPECT_EQ(edge->width, 32768);
}

TEST(Shot, ReadsTheIndependentSampleShots) {
  for (const char* name : {"cooke_example", "handheld_48"}) {
    auto r = pt::ReadShotManifest(std::string(PT_SHARED_DIR) + "/reference/sample_shots/" + name);
    ASSERT_TRUE(r.ok()) << r.error();
    EXPECT_EQ(r->width, 1920);
    EXPECT_EQ(r->height, 1080);
    EXPECT_DOUBLE_EQ(r->fps, 24.0);
    EXPECT_EQ(r->lens_type, "spherical");
  }
}

}  // namespace
