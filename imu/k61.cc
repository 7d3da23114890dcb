#include "imu/k61.h"

#include <cmath>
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

Result<K61Calibration> ReadK61(const std::string& path) {
  // ReadFloat32File names the file, the byte count, and a non-finite value's
  // index and byte offset.
  auto values = ReadFloat32File(path, {kK61FloatCount});
  if (!values.ok()) return Result<K61Calibration>::Fail(values.error());
  return K61Calibration::FromFloats(values.value(), path);
}

Status WriteK61(const std::string& path, const K61Calibration& k61) {
  return WriteFloat32File(path, k61.ToFloats());
}

}  // namespace pt
