// camera.csv (a solve's output, truth/camera.csv): ReadCameraCsv (core/camera_csv.h).
#include <cstddef>
#include <cstdint>

#include "fuzz/fuzz_util.h"
#include "core/camera_csv.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = pt::fuzz::WriteInput(data, size, "camera.csv");
  auto rows = pt::ReadCameraCsv(path);
  pt::fuzz::ExpectNamedError(rows, path);
  if (rows.ok()) {
    for (const auto& r : *rows)
      if (!r.t.allFinite() || !r.q.coeffs().allFinite()) __builtin_trap();
  }
  return 0;
}
