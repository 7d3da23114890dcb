// lens_k61.bin: ReadK61 (size, finiteness, plausibility) and, when accepted,
// the seed 4 conversions of extreme raw values (must stay finite).
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fuzz/fuzz_util.h"
#include "imu/k61.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = pt::fuzz::WriteInput(data, size, "lens_k61.bin");
  auto k = pt::ReadK61(path);
  pt::fuzz::ExpectNamedError(k, path);
  if (!k.ok()) return 0;
  for (int16_t r : {int16_t(-32768), int16_t(0), int16_t(32767)}) {
    const std::array<int16_t, 3> raw = {r, r, r};
    if (!k->Accel(raw).allFinite() || !k->Gyro(raw).allFinite() || !k->Mag(raw).allFinite())
      __builtin_trap();
  }
  return 0;
}
