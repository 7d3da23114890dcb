#include "imu/decode.h"

namespace pt {

Result<DecodedImu> DecodeImu(const KdiLog&, const K61Calibration&, double, const DecodeOptions&) {
  return Result<DecodedImu>::Fail("DecodeImu: not implemented yet");
}
Result<DecodedImu> DecodeShotImu(const std::string& shot_dir, const DecodeOptions&) {
  return Result<DecodedImu>::Fail(shot_dir + ": DecodeShotImu not implemented yet");
}
std::optional<int64_t> PollTimeNs(const DecodedImu&, uint32_t) { return std::nullopt; }
std::optional<int64_t> FrameTimeNs(const DecodedImu&, uint32_t) { return std::nullopt; }
std::string FormatDecodeReport(const DecodedImu&) { return {}; }

}  // namespace pt
