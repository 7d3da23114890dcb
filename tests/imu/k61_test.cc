// K61 calibration: column-major layout, file errors (short, non-finite),
// conversions (seed 4) for double and ceres::Jet.
#include "imu/k61.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/binary_io.h"
#include "imu_test_util.h"

namespace pt {
namespace {

std::vector<float> Counting() {
  std::vector<float> v(45);
  for (int i = 0; i < 45; ++i) v[size_t(i)] = float(i);
  return v;
}

TEST(K61, ColumnMajorLayout) {
  auto k = K61Calibration::FromFloats(Counting(), "k.bin");
  ASSERT_TRUE(k.ok()) << k.error();
  // The first three numbers form the first column (seed 3.2).
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) EXPECT_EQ(k->acc(r, c), 3 * c + r);
    for (int c = 0; c < 7; ++c) EXPECT_EQ(k->gyro(r, c), 12 + 3 * c + r);
    for (int c = 0; c < 4; ++c) EXPECT_EQ(k->mag(r, c), 33 + 3 * c + r);
  }
  EXPECT_EQ(k->ToFloats(), Counting());
}

// The 45 values of the independent sample shot's calibration (plausible).
std::vector<float> SampleValues() {
  auto v = ReadFloat32File(testing::SampleShot("handheld_48") + "/lens_k61.bin", {45});
  EXPECT_TRUE(v.ok()) << v.error();
  return v.ok() ? *v : std::vector<float>(45, 0.0f);
}

TEST(K61, FileRoundTrip) {
  const std::string dir = testing::ScratchDir("imudec_k61");
  auto k = K61Calibration::FromFloats(SampleValues(), "k.bin");
  ASSERT_TRUE(k.ok());
  ASSERT_TRUE(WriteK61(dir + "/lens_k61.bin", k.value()).ok());
  auto bytes = ReadFileBytes(dir + "/lens_k61.bin");
  ASSERT_TRUE(bytes.ok());
  ASSERT_EQ(bytes->size(), 180u);
  // Little-endian float32 in file order.
  EXPECT_EQ(LoadF32(bytes->data() + 4 * 13), SampleValues()[13]);
  auto back = ReadK61(dir + "/lens_k61.bin");
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->gyro, k->gyro);
}

// Issue 15: an implausible calibration is refused at load with the file and
// the block (before: an all-zero lens_k61.bin decoded to accelerations of
// 0 m/s^2 without a word, a singular one was accepted).
TEST(K61, ImplausibleCalibrationNamesFileAndBlock) {
  const std::string dir = testing::ScratchDir("imudec_k61_implausible");
  const std::string path = dir + "/lens_k61.bin";
  const std::vector<float> good = SampleValues();
  ASSERT_TRUE(WriteFloat32File(path, good).ok());
  ASSERT_TRUE(ReadK61(path).ok());
  struct Case {
    std::string what;
    std::vector<float> values;
    std::string needle;
  };
  std::vector<Case> cases;
  cases.push_back({"all zeros", std::vector<float>(45, 0.0f),
                   "accelerometer matrix (values 1-9) is all zeros"});
  {
    auto v = good;  // accelerometer column 2 = column 1: singular
    for (int r = 0; r < 3; ++r) v[size_t(3 + r)] = v[size_t(r)];
    cases.push_back({"singular accel", v, "accelerometer matrix (values 1-9) is singular"});
  }
  {
    auto v = good;  // gyro x axis dead
    for (int r = 0; r < 3; ++r) v[size_t(12 + r)] = 0.0f;
    cases.push_back({"singular gyro", v, "gyro matrix (values 13-21) is singular"});
  }
  {
    auto v = good;  // gyro scale x 1e6: full scale 1e7 rad/s
    for (int i = 12; i < 21; ++i) v[size_t(i)] *= 1e6f;
    cases.push_back({"gyro scale", v, "gyro matrix (values 13-21): full scale"});
  }
  {
    auto v = good;  // accelerometer 1000x too fine: 0.04 m/s^2 full scale
    for (int i = 0; i < 9; ++i) v[size_t(i)] *= 1e-3f;
    cases.push_back({"accel scale", v, "accelerometer matrix (values 1-9): full scale"});
  }
  {
    auto v = good;
    v[10] = 1e4f;  // accelerometer offset y
    cases.push_back({"accel offset", v, "accelerometer offset (values 10-12) reaches 10000"});
  }
  {
    auto v = good;
    v[21] = 1e-3f;  // gyro x^2 term: 1e6 rad/s at full scale
    cases.push_back({"gyro quadratic", v, "gyro quadratic terms (values 22-30)"});
  }
  {
    auto v = good;
    for (int i = 33; i < 45; ++i) v[size_t(i)] = 0.0f;
    cases.push_back({"no magnetometer", v, "magnetometer matrix (values 34-42) is all zeros"});
  }
  for (const Case& c : cases) {
    ASSERT_TRUE(WriteFloat32File(path, c.values).ok());
    auto k = ReadK61(path);
    ASSERT_FALSE(k.ok()) << c.what;
    EXPECT_EQ(k.error().rfind(path + ": " + c.needle, 0), 0u) << c.what << ": " << k.error();
  }
}

TEST(K61, ShortOrLongFileNamesFileAndSize) {
  const std::string dir = testing::ScratchDir("imudec_k61_short");
  for (size_t n : {size_t(0), size_t(4), size_t(176), size_t(179), size_t(184)}) {
    const std::string path = dir + "/lens_k61.bin";
    ASSERT_TRUE(WriteFileBytes(path, std::vector<uint8_t>(n, 0)).ok());
    auto k = ReadK61(path);
    ASSERT_FALSE(k.ok()) << n;
    EXPECT_EQ(k.error().rfind(path + ": ", 0), 0u) << k.error();
    EXPECT_NE(k.error().find(std::to_string(n) + " bytes"), std::string::npos) << k.error();
  }
  auto missing = ReadK61(dir + "/nope.bin");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find(dir + "/nope.bin"), std::string::npos);
}

TEST(K61, NonFiniteValueNamesIndexAndByte) {
  const std::string dir = testing::ScratchDir("imudec_k61_nan");
  const std::string path = dir + "/lens_k61.bin";
  struct Case {
    int index;
    float value;
  };
  for (const Case c : {Case{7, std::numeric_limits<float>::quiet_NaN()},
                       Case{0, std::numeric_limits<float>::infinity()},
                       Case{44, -std::numeric_limits<float>::infinity()}}) {
    auto v = Counting();
    v[size_t(c.index)] = c.value;
    ASSERT_TRUE(WriteFloat32File(path, v).ok());
    auto k = ReadK61(path);
    ASSERT_FALSE(k.ok());
    EXPECT_EQ(k.error().rfind(path + ": ", 0), 0u) << k.error();
    const std::string where =
        "value " + std::to_string(c.index + 1) + " (byte " + std::to_string(4 * c.index) + ")";
    EXPECT_NE(k.error().find(where), std::string::npos) << k.error();
    // FromFloats reports the same.
    auto f = K61Calibration::FromFloats(v, "x.bin");
    ASSERT_FALSE(f.ok());
    EXPECT_NE(f.error().find("x.bin: " + where), std::string::npos) << f.error();
  }
  auto f = K61Calibration::FromFloats(std::vector<float>(44, 1.0f), "x.bin");
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.error().find("x.bin: 44 values"), std::string::npos) << f.error();
}

// Seed 4 written out component by component (independent of the Eigen
// block expressions in k61.h).
TEST(K61, ConversionsMatchTheFormulas) {
  std::vector<float> v(45);
  for (int i = 0; i < 45; ++i) v[size_t(i)] = float(0.37 * i - 3.1 + 0.01 * i * i);
  auto k = K61Calibration::FromFloats(v, "k.bin");
  ASSERT_TRUE(k.ok());
  const std::array<int16_t, 3> raw = {int16_t(-1234), int16_t(567), int16_t(32767)};
  const double g[7] = {-1234.0,           567.0, 32767.0, 1234.0 * 1234.0, 567.0 * 567.0,
                       32767.0 * 32767.0, 1.0};
  const double a4[4] = {-1234.0, 567.0, 32767.0, 1.0};
  const Eigen::Vector3d acc = k->Accel(raw), gyro = k->Gyro(raw), mag = k->Mag(raw);
  for (int r = 0; r < 3; ++r) {
    double ea = 0, eg = 0, em = 0;
    for (int c = 0; c < 4; ++c) ea += double(v[size_t(3 * c + r)]) * a4[c];
    for (int c = 0; c < 7; ++c) eg += double(v[size_t(12 + 3 * c + r)]) * g[c];
    for (int c = 0; c < 4; ++c) em += double(v[size_t(33 + 3 * c + r)]) * a4[c];
    EXPECT_NEAR(acc[r], ea, 1e-12 * std::abs(ea) + 1e-12);
    EXPECT_NEAR(gyro[r], eg, 1e-12 * std::abs(eg) + 1e-12);
    EXPECT_NEAR(mag[r], em, 1e-12 * std::abs(em) + 1e-12);
  }
}

// The templated conversions work on Jets: derivative with respect to the raw
// input is the linear part (accel) and L + 2 Q diag(g) (gyro); with respect to
// a matrix entry it is the matching input component.
TEST(K61, TemplatedOnJets) {
  using J = ceres::Jet<double, 3>;
  Eigen::Matrix<double, 3, 7> G;
  G << 1, 2, 3, 0.1, 0.2, 0.3, 7,  //
      4, 5, 6, 0.4, 0.5, 0.6, 8,   //
      7, 8, 9, 0.7, 0.8, 0.9, 9;
  const Eigen::Vector3d raw(2.0, -3.0, 5.0);
  Eigen::Matrix<J, 3, 1> x;
  for (int i = 0; i < 3; ++i) x[i] = J(raw[i], i);
  const Eigen::Matrix<J, 3, 1> w = GyroFromRaw<J>(G.cast<J>(), x);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(w[r].v[c], G(r, c) + 2.0 * G(r, 3 + c) * raw[c], 1e-12);
  const Eigen::Matrix<double, 3, 4> A = G.leftCols<4>();
  const Eigen::Matrix<J, 3, 1> a = AccelFromRaw<J>(A.cast<J>(), x);
  const Eigen::Matrix<J, 3, 1> b = MagFromRaw<J>(A.cast<J>(), x);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      EXPECT_DOUBLE_EQ(a[r].v[c], A(r, c));
      EXPECT_DOUBLE_EQ(b[r].v[c], A(r, c));
    }
  // d a_r / d M(r, 3) = 1 (the offset column).
  Eigen::Matrix<J, 3, 4> Aj = A.cast<J>();
  Aj(1, 3).v[0] = 1.0;
  const Eigen::Matrix<J, 3, 1> a2 = AccelFromRaw<J>(Aj, raw.cast<J>());
  EXPECT_DOUBLE_EQ(a2[1].v[0], 1.0);
  EXPECT_DOUBLE_EQ(a2[0].v[0], 0.0);
}

}  // namespace
}  // namespace pt
