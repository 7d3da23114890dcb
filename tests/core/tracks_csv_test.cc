// tracks.csv's reader (core/tracks_csv.h): the rows with their lines, and
// every screening failure an error naming the file and the line.
#include "core/tracks_csv.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/core/csv_test_util.h"

namespace pt {
namespace {

const std::string kHead = "frame,track,u,v\n";

TEST(TracksCsv, ReadsTheRowsWithTheirLines) {
  const std::string dir = testing::ScratchDir("tracks_csv_read");
  const std::string p = testing::WriteFile(dir, "tracks.csv",
                                           "frame,track,u,v,extra\n"
                                           "1001,17,812.345,402.118,x\n"
                                           "\n"
                                           "1002,17,813.5,-0.25,y\n"
                                           "1001,18,0,0,z\n");
  auto r = ReadTracksCsv(p);
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_EQ(r->size(), 3u);
  EXPECT_EQ((*r)[0].frame, 1001);
  EXPECT_EQ((*r)[0].track, 17);
  EXPECT_EQ((*r)[0].uv, Eigen::Vector2d(812.345, 402.118));
  EXPECT_EQ((*r)[0].line, 2);
  EXPECT_EQ((*r)[1].uv, Eigen::Vector2d(813.5, -0.25));
  EXPECT_EQ((*r)[1].line, 4);  // the blank line counts
  EXPECT_EQ((*r)[2].track, 18);
  EXPECT_EQ((*r)[2].line, 5);
}

TEST(TracksCsv, BadRowsNameTheFileAndLine) {
  const std::string dir = testing::ScratchDir("tracks_csv_bad");
  testing::ExpectErrorsNameFileAndLine(
      dir,
      {
          {"nonfinite", kHead + "1001,1,inf,2\n", "line 2, column u: 'inf' is not finite"},
          {"notanumber", kHead + "1001,1,1,2\n1001,2,1,v\n",
           "line 3, column v: 'v' is not a number"},
          {"track", kHead + "1001,1.5,1,2\n", "line 2, column track: '1.5' is not an integer"},
          {"short", kHead + "1001,1,1\n", "line 2: 3 fields, header has 4"},
          {"header", "frame,id,u,v\n1001,1,1,2\n", "line 1: header lacks required column 'track'"},
          {"duplicate", kHead + "1001,1,1,2\n1002,1,1,2\n1001,1,3,4\n",
           "line 4: frame 1001, track 1 already given at line 2"},
      },
      [](const std::string& path) { return ReadTracksCsv(path); });
}

TEST(TracksCsv, FarOutsideTheImageIsAnErrorOnlyWithTheImageSize) {
  const std::string dir = testing::ScratchDir("tracks_csv_outside");
  // 100x50 image: u = -0.5 - 101 is more than a width outside, u = 150 (50
  // px beyond the last pixel centre 99) and v = -40 are not.
  const std::string near = testing::WriteFile(dir, "near.csv", kHead + "1,1,150,-40\n");
  const std::string far = testing::WriteFile(dir, "far.csv", kHead + "1,1,5,5\n1,2,-101.6,5\n");
  TracksCsvOptions size;
  size.image_width = 100;
  size.image_height = 50;
  EXPECT_TRUE(ReadTracksCsv(near, size).ok());
  EXPECT_TRUE(ReadTracksCsv(far).ok());  // no size: not checked
  auto r = ReadTracksCsv(far, size);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find(far + ": line 3: (u, v) = (-101.600000, 5.000000) px is far outside "
                                 "the 100x50 image"),
            std::string::npos)
      << r.error();
  const std::string tall = testing::WriteFile(dir, "tall.csv", kHead + "1,1,5,100.6\n");
  EXPECT_FALSE(ReadTracksCsv(tall, size).ok());
}

}  // namespace
}  // namespace pt
