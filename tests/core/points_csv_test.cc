// points.csv's reader (core/points_csv.h).
#include "core/points_csv.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/core/csv_test_util.h"

namespace pt {
namespace {

TEST(PointsCsv, ReadsTheRows) {
  const std::string dir = testing::ScratchDir("points_csv_read");
  auto r = ReadPointsCsv(
      testing::WriteFile(dir, "points.csv", "point,x,y,z\n17,0.5,-3.25,1e-3\n4,1,2,3\n"));
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_EQ(r->size(), 2u);
  EXPECT_EQ((*r)[0].point, 17);
  EXPECT_EQ((*r)[0].p_W, Eigen::Vector3d(0.5, -3.25, 1e-3));
  EXPECT_EQ((*r)[1].point, 4);
}

TEST(PointsCsv, BadRowsNameTheFileAndLine) {
  const std::string dir = testing::ScratchDir("points_csv_bad");
  testing::ExpectErrorsNameFileAndLine(
      dir,
      {
          {"nonfinite", "point,x,y,z\n1,0,nan,0\n", "line 2, column y: 'nan' is not finite"},
          {"id", "point,x,y,z\n1,0,0,0\nx,0,0,0\n", "line 3, column point: 'x' is not an integer"},
          {"twice", "point,x,y,z\n1,0,0,0\n2,0,0,0\n1,1,1,1\n", "line 4: point 1 appears twice"},
          {"header", "point,x,y\n1,0,0\n", "line 1: header lacks required column 'z'"},
      },
      [](const std::string& path) { return ReadPointsCsv(path); });
}

}  // namespace
}  // namespace pt
