// The `pupiltrack lens` report (lensmodel/lens_report.h) on a sample shot.
#include "lensmodel/lens_report.h"

#include <gtest/gtest.h>

#include <string>

namespace pt {
namespace {

const std::string kShot = std::string(PT_SHARED_DIR) + "/reference/sample_shots/cooke_example";

TEST(LensReport, ContainsTheFrameCamera) {
  auto shot = ShotLens::Load(kShot);
  ASSERT_TRUE(shot.ok()) << shot.error();
  auto report = FormatLensReport(*shot, std::nullopt, kShot);
  ASSERT_TRUE(report.ok()) << report.error();
  const std::string& s = *report;
  // Default frame = first; f and d_n from truth/frames_lens.csv (rounded as printed).
  EXPECT_NE(s.find("frame 1001 (frames.csv line 2)"), std::string::npos) << s;
  EXPECT_NE(s.find("32.039658"), std::string::npos) << s;
  EXPECT_NE(s.find("0.1169221293"), std::string::npos) << s;
  EXPECT_NE(s.find("117.9095 mm"), std::string::npos) << s;
  // f in px = 32.0396581556 / 0.0165.
  EXPECT_NE(s.find("1941.7975"), std::string::npos) << s;
  // C origin in FP: (cx, -cy, -EP) mm.
  EXPECT_NE(s.find("(-0.0000411, +0.0000283, -0.1179095) m"), std::string::npos) << s;
  EXPECT_NE(s.find("field of view    H"), std::string::npos) << s;

  auto other = FormatLensReport(*shot, 1300, kShot);
  ASSERT_TRUE(other.ok());
  EXPECT_NE(other->find("frame 1300 (frames.csv line 301)"), std::string::npos);
  auto missing = FormatLensReport(*shot, 999, kShot);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("frame 999 not found (frames 1001-1300"), std::string::npos)
      << missing.error();
}

}  // namespace
}  // namespace pt
