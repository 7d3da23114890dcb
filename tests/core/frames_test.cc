// Fixed frames of the lens (core/frames.h): seed 2.2.2 numbers, ERRATA.
#include "core/frames.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

namespace pt {
namespace {

TEST(Frames, RotationFPFromBIsProperOrthonormal) {
  const Eigen::Matrix3d R = R_FP_B();
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-15);
}

// Columns are the B axes in FP as seed 2.2.2 prints them (to the printed 6
// digits: the printed y axis has norm 1 - 1.1e-7, normalised in code).
TEST(Frames, ColumnsAreTheSeedAxes) {
  const Eigen::Matrix3d R = R_FP_B();
  const Eigen::Vector3d y_seed(-0.260188, 0.965558, 0.0);
  const Eigen::Vector3d x_seed(-0.965558, -0.260188, 0.0);  // ERRATA: y_B x z_B
  const Eigen::Vector3d z_seed(0.0, 0.0, -1.0);
  EXPECT_LT((R.col(0) - x_seed).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((R.col(1) - y_seed).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(R.col(2), z_seed);
  EXPECT_LT((R.col(0) - R.col(1).cross(R.col(2))).norm(), 1e-15);
  // Unit y axis in the seed's direction.
  EXPECT_NEAR(R.col(1).norm(), 1.0, 1e-15);
  EXPECT_NEAR(R.col(1).dot(y_seed.normalized()), 1.0, 1e-15);
}

// Origin: 8 cm in front of the focal plane (FP z points backwards) and
// 3.4 cm below the optical axis (FP y up), 3 mm to the right.
TEST(Frames, BodyOriginInFP) {
  const Eigen::Vector3d t = t_FP_B();
  EXPECT_EQ(t, Eigen::Vector3d(0.003, -0.034, -0.08));
}

TEST(Frames, CameraAxesAndGravity) {
  const Eigen::Matrix3d R = R_FP_C();
  EXPECT_EQ(R, Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix());
  EXPECT_NEAR(R.determinant(), 1.0, 1e-15);
  // C z (forward) is FP -z (FP z points backwards); C y (down) is FP -y.
  EXPECT_EQ(R * Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ());
  EXPECT_EQ(R * Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitY());
  EXPECT_EQ(GravityW(), Eigen::Vector3d(0, 0, -9.80665));
}

// The independent writer of the sample shots states T_FP_B in params.json.
TEST(Frames, AgreesWithIndependentWriter) {
  std::ifstream f(std::string(PT_SHARED_DIR) +
                  "/reference/sample_shots/cooke_example/truth/params.json");
  ASSERT_TRUE(f.good());
  const nlohmann::json p = nlohmann::json::parse(f);
  const Eigen::Matrix3d R = R_FP_B();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(R(r, c), p["T_FP_B"]["R"][size_t(r)][size_t(c)].get<double>(), 1e-12)
          << r << "," << c;
    }
    EXPECT_DOUBLE_EQ(t_FP_B()[r], p["T_FP_B"]["p_m"][size_t(r)].get<double>());
  }
}

}  // namespace
}  // namespace pt
