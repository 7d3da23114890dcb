// K61 inertial calibration of a Cooke /i lens (seed sections 3.2 and 4).
//
// lens_k61.bin holds the K61 response: 45 float32, little-endian
// (../shared/spec/FORMATS.md): the accelerometer matrix M_acc (3x4, 12
// values), the gyro matrix M_gyro (3x7, 21 values), the magnetometer matrix
// M_mag (3x4, 12 values), each COLUMN-MAJOR (the first three numbers are the
// first column). Conversion to physical units in the body frame B (seed 4):
//
//   a     = M_acc  [aRaw_x, aRaw_y, aRaw_z, 1]^T                    m/s^2
//   omega = M_gyro [g_x, g_y, g_z, g_x^2, g_y^2, g_z^2, 1]^T        rad/s
//   b     = M_mag  [bRaw_x, bRaw_y, bRaw_z, 1]^T                    T
//
// with the raw ADC integers (int16) as inputs.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/result.h"

namespace pt {

// Number of float32 values in a K61 response and where each matrix starts.
constexpr int kK61FloatCount = 45;
constexpr int kK61AccOffset = 0;    // 12 values, 3x4 column-major
constexpr int kK61GyroOffset = 12;  // 21 values, 3x7 column-major
constexpr int kK61MagOffset = 33;   // 12 values, 3x4 column-major

// seed 4, accelerometer: a = M_acc [raw; 1], specific force in B, m/s^2.
// Templated on the scalar (double or ceres::Jet) of both inputs.
template <class T>
Eigen::Matrix<T, 3, 1> AccelFromRaw(const Eigen::Matrix<T, 3, 4>& M_acc,
                                    const Eigen::Matrix<T, 3, 1>& raw) {
  return M_acc.template leftCols<3>() * raw + M_acc.col(3);
}

// seed 4, gyro: omega = M_gyro [g; g.^2; 1], angular rate in B, rad/s.
template <class T>
Eigen::Matrix<T, 3, 1> GyroFromRaw(const Eigen::Matrix<T, 3, 7>& M_gyro,
                                   const Eigen::Matrix<T, 3, 1>& raw) {
  const Eigen::Matrix<T, 3, 1> sq = raw.cwiseProduct(raw);
  return M_gyro.template leftCols<3>() * raw + M_gyro.template middleCols<3>(3) * sq +
         M_gyro.col(6);
}

// seed 4, magnetometer: b = M_mag [raw; 1], magnetic field in B, T.
template <class T>
Eigen::Matrix<T, 3, 1> MagFromRaw(const Eigen::Matrix<T, 3, 4>& M_mag,
                                  const Eigen::Matrix<T, 3, 1>& raw) {
  return M_mag.template leftCols<3>() * raw + M_mag.col(3);
}

struct K61Calibration {
  Eigen::Matrix<double, 3, 4> acc = Eigen::Matrix<double, 3, 4>::Zero();
  Eigen::Matrix<double, 3, 7> gyro = Eigen::Matrix<double, 3, 7>::Zero();
  Eigen::Matrix<double, 3, 4> mag = Eigen::Matrix<double, 3, 4>::Zero();

  // From the 45 values in file order. Errors name `path` and, for a
  // non-finite value, its 1-based index and byte offset:
  //   "lens_k61.bin: 44 values, expected 45 float32 (180 bytes)"
  //   "lens_k61.bin: value 7 (byte 24) is not finite (nan)"
  static Result<K61Calibration> FromFloats(const std::vector<float>& values,
                                           const std::string& path);
  // The 45 values in file order (inverse of FromFloats, rounded to float32).
  std::vector<float> ToFloats() const;

  // Conversions of raw int16 ADC triples (seed 4), doubles.
  Eigen::Vector3d Accel(const std::array<int16_t, 3>& raw) const;
  Eigen::Vector3d Gyro(const std::array<int16_t, 3>& raw) const;
  Eigen::Vector3d Mag(const std::array<int16_t, 3>& raw) const;
};

// Plausibility of a K61 calibration (docs/imu_decoding.md "Screening
// lens_k61.bin"; FORMATS.md gives no range). With the singular values s of a
// sensor's linear 3x3 block and the int16 full scale F = 32767 (raw units):
//   accelerometer: s_min F >= 9.80665 m/s^2 (every axis can read 1 g),
//                  s_max F <= 2000 m/s^2 (~200 g), |offset| <= 100 m/s^2;
//   gyro:          s_min F >= 0.1 rad/s, s_max F <= 200 rad/s,
//                  |offset| <= 10 rad/s, each quadratic term at full scale
//                  (|M_gyro(r, 3 + c)| F^2) <= 0.5 s_min F;
//   magnetometer:  s_min F >= 1e-5 T, s_max F <= 1 T, |offset| <= 0.01 T.
// An all-zero block or s_min < 1e-6 s_max (singular) is named as such.
// Errors name `path` and the block's values:
//   "lens_k61.bin: accelerometer matrix (values 1-9) is all zeros ..."
//   "lens_k61.bin: gyro matrix (values 13-21) is singular (singular values ...)"
Status CheckK61Plausible(const K61Calibration& k61, const std::string& path);

// Reads lens_k61.bin (exactly 180 bytes, 45 finite float32) and checks it
// with CheckK61Plausible. Errors name the file and the byte count, the
// offending value and its byte offset, or the implausible block.
Result<K61Calibration> ReadK61(const std::string& path);
Status WriteK61(const std::string& path, const K61Calibration& k61);

}  // namespace pt
