// frames.csv: ReadFramesCsv (CSV, numbers, ranges, increasing frames).
#include <cstddef>
#include <cstdint>

#include "fuzz/fuzz_util.h"
#include "lensmodel/lens_data.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = pt::fuzz::WriteInput(data, size, "frames.csv");
  auto rows = pt::ReadFramesCsv(path);
  pt::fuzz::ExpectNamedError(rows, path);
  return 0;
}
