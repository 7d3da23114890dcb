// Calibrated inertial samples and the decoded stream of a shot
// (../shared/spec/FORMATS.md, "Decoded inertial data").
//
// Time is int64 nanoseconds on the lens clock, zero at the first Kdi poll
// (samples delivered by the first poll are earlier, so negative). Seconds
// appear only where the maths needs them.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace pt {

// One calibrated sample in the body frame B: accel m/s^2 (specific force),
// gyro rad/s, mag T.
struct ImuSample {
  int64_t t_ns = 0;
  Eigen::Vector3d value = Eigen::Vector3d::Zero();
};

inline double NsToSeconds(int64_t t_ns) { return double(t_ns) * 1e-9; }

}  // namespace pt
