// camera.csv's reader (core/camera_csv.h): the rows as written, and every
// screening failure an error naming the file and the line.
#include "core/camera_csv.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/core/csv_test_util.h"

namespace pt {
namespace {

const std::string kHead = "frame,time_s,tx,ty,tz,qw,qx,qy,qz\n";
const std::string kRow1 = "1001,0.0,0,0,0,1,0,0,0\n";

TEST(CameraCsv, ReadsTheRowsInOrderAndIgnoresFurtherColumns) {
  const std::string dir = testing::ScratchDir("camera_csv_read");
  const std::string p = testing::WriteFile(dir, "camera.csv",
                                           "frame,time_s,tx,ty,tz,qw,qx,qy,qz,note\n"
                                           "1001,0.5,1.25,-2,3,1,0,0,0,a\n"
                                           "\n"
                                           "1003,0.5833,0.1,0.2,0.3,0.707107,0,0.707107,0,b\n");
  auto r = ReadCameraCsv(p);
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_EQ(r->size(), 2u);
  EXPECT_EQ((*r)[0].frame, 1001);
  EXPECT_EQ((*r)[0].time_s, 0.5);
  EXPECT_EQ((*r)[0].t, Eigen::Vector3d(1.25, -2, 3));
  EXPECT_EQ((*r)[1].frame, 1003);
  // Rounded to 6 digits (norm 1 - 3e-7): accepted, normalised.
  EXPECT_NEAR((*r)[1].q.norm(), 1.0, 1e-15);
  EXPECT_NEAR((*r)[1].q.y(), std::sqrt(0.5), 1e-6);
}

TEST(CameraCsv, QuaternionNormToleranceIs1e3) {
  const std::string dir = testing::ScratchDir("camera_csv_norm");
  // |q| = 1 + 0.9e-3 is accepted, 1 + 1.1e-3 is not.
  EXPECT_TRUE(
      ReadCameraCsv(testing::WriteFile(dir, "in.csv", kHead + "1001,0,0,0,0,1.0009,0,0,0\n")).ok());
  auto r = ReadCameraCsv(testing::WriteFile(dir, "out.csv", kHead + "1001,0,0,0,0,1.0011,0,0,0\n"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("out.csv: line 2: quaternion (qw, qx, qy, qz) has norm 1.0011"),
            std::string::npos)
      << r.error();
}

TEST(CameraCsv, BadRowsNameTheFileAndLine) {
  const std::string dir = testing::ScratchDir("camera_csv_bad");
  testing::ExpectErrorsNameFileAndLine(
      dir,
      {
          {"nonfinite", kHead + kRow1 + "1002,0.04,nan,0,0,1,0,0,0\n",
           "line 3, column tx: 'nan' is not finite"},
          {"notanumber", kHead + kRow1 + "1002,0.04,0,0,0,1,x,0,0\n",
           "line 3, column qx: 'x' is not a number"},
          {"frame", kHead + "10a1,0.0,0,0,0,1,0,0,0\n", "line 2, column frame: '10a1'"},
          {"short", kHead + "1001,0.0,0,0,0,1,0,0\n", "line 2: 8 fields, header has 9"},
          {"norm", kHead + kRow1 + "1002,0.04,0,0,0,0.9,0.1,0,0\n", "line 3: quaternion"},
          {"zero", kHead + "1001,0,0,0,0,0,0,0,0\n", "line 2: quaternion"},
          {"repeat", kHead + kRow1 + kRow1, "line 3: frame 1001 repeats the previous row's"},
          {"order", kHead + "1002,0.0,0,0,0,1,0,0,0\n" + kRow1,
           "line 3: frame 1001 comes after frame 1002"},
          // A solve's folder without time_s (the second pass once read those).
          {"no_time", "frame,tx,ty,tz,qw,qx,qy,qz\n1001,0,0,0,1,0,0,0\n",
           "line 1: header lacks required column 'time_s'"},
      },
      [](const std::string& path) { return ReadCameraCsv(path); });
}

TEST(CameraCsv, MissingFileNamesIt) {
  const std::string path = testing::ScratchDir("camera_csv_missing") + "/camera.csv";
  auto r = ReadCameraCsv(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find(path + ": cannot open"), std::string::npos) << r.error();
}

}  // namespace
}  // namespace pt
