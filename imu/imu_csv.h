// imu.csv, the decoded inertial data of a shot (../shared/spec/FORMATS.md,
// "Decoded inertial data"): header `sensor,t_s,x,y,z`, then the accel rows
// (m/s^2), the gyro rows (rad/s) and the mag rows (T), each sensor in time
// order. t_s: seconds on the lens clock, zero at the first poll, printed to
// 1e-9 s; values with 10 significant digits.
#pragma once

#include <string>
#include <vector>

#include "core/result.h"
#include "imu/imu_types.h"

namespace pt {

struct ImuCsvData {
  std::vector<ImuSample> accel, gyro, mag;
};

Status WriteImuCsv(const std::string& path, const std::vector<ImuSample>& accel,
                   const std::vector<ImuSample>& gyro, const std::vector<ImuSample>& mag);
// Formats the same text in memory.
std::string FormatImuCsv(const std::vector<ImuSample>& accel, const std::vector<ImuSample>& gyro,
                         const std::vector<ImuSample>& mag);
// Reads imu.csv back. Errors name the file, line and column; an unknown sensor
// name or rows out of time order within a sensor are errors.
Result<ImuCsvData> ReadImuCsv(const std::string& path);

}  // namespace pt
