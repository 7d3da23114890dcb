// lens_shading.bin: ReadShadingModel for both lens types and, when accepted,
// the vignetting at a few positions and T-stops.
#include <cstddef>
#include <cstdint>

#include "fuzz/fuzz_util.h"
#include "lensmodel/shading.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = pt::fuzz::WriteInput(data, size, "lens_shading.bin");
  for (pt::LensType type : {pt::LensType::kSpherical, pt::LensType::kAnamorphic}) {
    auto m = pt::ReadShadingModel(path, type);
    pt::fuzz::ExpectNamedError(m, path);
    if (!m.ok()) continue;
    for (double tstop : {1.0, 2.8, 22.0}) {
      for (double x : {0.0, 5.0, 15.0}) (void)m->Vignetting(x, -0.5 * x, tstop);
    }
    (void)m->MaxUnvignettedIris();
  }
  return 0;
}
