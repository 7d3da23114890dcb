#include "imu/imu_csv.h"

namespace pt {

Status WriteImuCsv(const std::string& path, const std::vector<ImuSample>&,
                   const std::vector<ImuSample>&, const std::vector<ImuSample>&) {
  return Status::Fail(path + ": WriteImuCsv not implemented yet");
}
std::string FormatImuCsv(const std::vector<ImuSample>&, const std::vector<ImuSample>&,
                         const std::vector<ImuSample>&) {
  return {};
}
Result<ImuCsvData> ReadImuCsv(const std::string& path) {
  return Result<ImuCsvData>::Fail(path + ": ReadImuCsv not implemented yet");
}

}  // namespace pt
