#include "imu/k61.h"

#include <Eigen/SVD>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "core/binary_io.h"

namespace pt {

Result<K61Calibration> K61Calibration::FromFloats(const std::vector<float>& values,
                                                  const std::string& path) {
  if (values.size() != size_t(kK61FloatCount)) {
    std::ostringstream s;
    s << path << ": " << values.size() << " values, expected " << kK61FloatCount << " float32 ("
      << 4 * kK61FloatCount << " bytes)";
    return Result<K61Calibration>::Fail(s.str());
  }
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      std::ostringstream s;
      s << path << ": value " << i + 1 << " (byte " << 4 * i << ") is not finite (" << values[i]
        << ")";
      return Result<K61Calibration>::Fail(s.str());
    }
  }
  K61Calibration k;
  // Column-major: value (offset + 3 c + r) is row r, column c.
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 3; ++r) k.acc(r, c) = values[kK61AccOffset + 3 * c + r];
  for (int c = 0; c < 7; ++c)
    for (int r = 0; r < 3; ++r) k.gyro(r, c) = values[kK61GyroOffset + 3 * c + r];
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 3; ++r) k.mag(r, c) = values[kK61MagOffset + 3 * c + r];
  return k;
}

std::vector<float> K61Calibration::ToFloats() const {
  std::vector<float> v(kK61FloatCount);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 3; ++r) v[kK61AccOffset + 3 * c + r] = float(acc(r, c));
  for (int c = 0; c < 7; ++c)
    for (int r = 0; r < 3; ++r) v[kK61GyroOffset + 3 * c + r] = float(gyro(r, c));
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 3; ++r) v[kK61MagOffset + 3 * c + r] = float(mag(r, c));
  return v;
}

namespace {
Eigen::Vector3d ToVec(const std::array<int16_t, 3>& raw) {
  return Eigen::Vector3d(double(raw[0]), double(raw[1]), double(raw[2]));
}
}  // namespace

Eigen::Vector3d K61Calibration::Accel(const std::array<int16_t, 3>& raw) const {
  return AccelFromRaw<double>(acc, ToVec(raw));
}
Eigen::Vector3d K61Calibration::Gyro(const std::array<int16_t, 3>& raw) const {
  return GyroFromRaw<double>(gyro, ToVec(raw));
}
Eigen::Vector3d K61Calibration::Mag(const std::array<int16_t, 3>& raw) const {
  return MagFromRaw<double>(mag, ToVec(raw));
}

namespace {

struct SensorLimits {
  const char* name;   // "accelerometer"
  const char* unit;   // "m/s^2"
  int first_value;    // 1-based index of the block's first value in the file
  double min_full_scale, max_full_scale, max_offset;
};

std::string Num(double v) {
  std::ostringstream s;
  s << std::setprecision(6) << v;
  return s.str();
}

// The linear 3x3 block `L` (values first_value .. first_value + 8) and the
// offset column (values `offset_value` .. + 2) of one sensor.
Status CheckLinearBlock(const Eigen::Matrix3d& L, const Eigen::Vector3d& offset, int offset_value,
                        const SensorLimits& lim, const std::string& path, double* s_min_out) {
  constexpr double kFullScale = 32767.0;
  const std::string block = std::string(lim.name) + " matrix (values " +
                            std::to_string(lim.first_value) + "-" +
                            std::to_string(lim.first_value + 8) + ")";
  if (L.isZero(0.0)) {
    return Status::Fail(path + ": " + block +
                        " is all zeros: every raw reading would convert to 0 " + lim.unit +
                        " (not a K61 calibration)");
  }
  const Eigen::Vector3d s = Eigen::JacobiSVD<Eigen::Matrix3d>(L).singularValues();
  const std::string sv = "singular values " + Num(s[0]) + ", " + Num(s[1]) + ", " + Num(s[2]);
  if (!(s[2] >= 1e-6 * s[0])) {
    return Status::Fail(path + ": " + block + " is singular (" + sv +
                        "): raw readings cannot be told apart along some axis");
  }
  const double lo = s[2] * kFullScale, hi = s[0] * kFullScale;
  if (lo < lim.min_full_scale || hi > lim.max_full_scale) {
    return Status::Fail(path + ": " + block + ": full scale " + Num(lo) + " to " + Num(hi) + " " +
                        lim.unit + " (" + sv + " x 32767), outside the plausible [" +
                        Num(lim.min_full_scale) + ", " + Num(lim.max_full_scale) + "] " +
                        lim.unit + " (docs/imu_decoding.md)");
  }
  const double off = offset.cwiseAbs().maxCoeff();
  if (!(off <= lim.max_offset)) {
    return Status::Fail(path + ": " + lim.name + " offset (values " +
                        std::to_string(offset_value) + "-" + std::to_string(offset_value + 2) +
                        ") reaches " + Num(off) + " " + lim.unit + ", beyond the plausible " +
                        Num(lim.max_offset) + " " + lim.unit + " (docs/imu_decoding.md)");
  }
  *s_min_out = s[2];
  return Status::Ok();
}

}  // namespace

Status CheckK61Plausible(const K61Calibration& k, const std::string& path) {
  double s_acc = 0, s_gyro = 0, s_mag = 0;
  if (Status st = CheckLinearBlock(k.acc.leftCols<3>(), k.acc.col(3), kK61AccOffset + 10,
                                   {"accelerometer", "m/s^2", kK61AccOffset + 1, 9.80665, 2000.0,
                                    100.0},
                                   path, &s_acc);
      !st) {
    return st;
  }
  if (Status st = CheckLinearBlock(k.gyro.leftCols<3>(), k.gyro.col(6), kK61GyroOffset + 19,
                                   {"gyro", "rad/s", kK61GyroOffset + 1, 0.1, 200.0, 10.0}, path,
                                   &s_gyro);
      !st) {
    return st;
  }
  // Quadratic gyro terms: at full scale each adds at most half the smallest
  // linear full scale.
  constexpr double kFullScale = 32767.0;
  const double quad = k.gyro.middleCols<3>(3).cwiseAbs().maxCoeff() * kFullScale * kFullScale;
  if (!(quad <= 0.5 * s_gyro * kFullScale)) {
    return Status::Fail(path + ": gyro quadratic terms (values " +
                        std::to_string(kK61GyroOffset + 10) + "-" +
                        std::to_string(kK61GyroOffset + 18) + ") add up to " + Num(quad) +
                        " rad/s at full scale, more than half the linear full scale " +
                        Num(s_gyro * kFullScale) + " rad/s (docs/imu_decoding.md)");
  }
  if (Status st = CheckLinearBlock(k.mag.leftCols<3>(), k.mag.col(3), kK61MagOffset + 10,
                                   {"magnetometer", "T", kK61MagOffset + 1, 1e-5, 1.0, 0.01}, path,
                                   &s_mag);
      !st) {
    return st;
  }
  return Status::Ok();
}

Result<K61Calibration> ReadK61(const std::string& path) {
  // ReadFloat32File names the file, the byte count, and a non-finite value's
  // index and byte offset.
  auto values = ReadFloat32File(path, {kK61FloatCount});
  if (!values.ok()) return Result<K61Calibration>::Fail(values.error());
  auto k = K61Calibration::FromFloats(values.value(), path);
  if (!k.ok()) return k;
  if (Status st = CheckK61Plausible(*k, path); !st) return Result<K61Calibration>::Fail(st.error());
  return k;
}

Status WriteK61(const std::string& path, const K61Calibration& k61) {
  return WriteFloat32File(path, k61.ToFloats());
}

}  // namespace pt
