// kdi.bin: ParseKdiLog on the raw bytes, then DecodeImu (the whole timing and
// calibration path) with a plausible K61 at 24 fps, and the report.
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "imu/decode.h"
#include "imu/kdi.h"

namespace {

pt::K61Calibration PlausibleK61() {
  pt::K61Calibration k;
  k.acc.leftCols<3>() = Eigen::Matrix3d::Identity() * 1.2e-3;
  k.gyro.leftCols<3>() = Eigen::Matrix3d::Identity() * 3.1e-4;
  k.gyro.middleCols<3>(3).setConstant(1e-11);
  k.mag.leftCols<3>() = Eigen::Matrix3d::Identity() * 1.4e-8;
  return k;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto log = pt::ParseKdiLog(data, size, "kdi.bin");
  if (!log.ok()) {
    if (log.error().rfind("kdi.bin: ", 0) != 0) __builtin_trap();
    return 0;
  }
  static const pt::K61Calibration k61 = PlausibleK61();
  auto imu = pt::DecodeImu(*log, k61, 24.0);
  if (!imu.ok()) return 0;
  for (const auto& s : imu->accel)
    if (!s.value.allFinite()) __builtin_trap();
  for (const auto& s : imu->gyro)
    if (!s.value.allFinite()) __builtin_trap();
  const std::string report = pt::FormatDecodeReport(*imu);
  if (report.empty()) __builtin_trap();
  if (!log->records.empty()) {
    (void)pt::FrameTimeNs(*imu, log->records.front().frame);
    (void)pt::FrameTimeNs(*imu, log->records.back().frame + 1);
  }
  return 0;
}
