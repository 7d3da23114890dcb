// imu.csv (the decoded inertial data): ReadImuCsv.
#include <cstddef>
#include <cstdint>

#include "fuzz/fuzz_util.h"
#include "imu/imu_csv.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = pt::fuzz::WriteInput(data, size, "imu.csv");
  auto d = pt::ReadImuCsv(path);
  pt::fuzz::ExpectNamedError(d, path);
  return 0;
}
