// shot.json: ReadShotManifest (JSON parse, keys, plausible ranges).
#include <cstddef>
#include <cstdint>

#include "core/shot.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  pt::fuzz::WriteInput(data, size, "shot.json");
  auto m = pt::ReadShotManifest(pt::fuzz::ScratchDir());
  pt::fuzz::ExpectNamedError(m, "shot.json");
  if (m.ok() && (m->width < 1 || m->width > pt::kShotImageSideMax || m->height < 1 ||
                 m->height > pt::kShotImageSideMax))
    __builtin_trap();
  return 0;
}
