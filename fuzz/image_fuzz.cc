// PNG and OpenEXR plates: ReadImage (recognises the format by its first
// bytes; PNG through OpenCV imgcodecs, EXR through OpenEXR). A decoded image
// must be consistent (Image::Check).
#include <cstddef>
#include <cstdint>

#include "fuzz/fuzz_util.h"
#include "imageio/image_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = pt::fuzz::WriteInput(data, size, "frame_001001.img");
  auto im = pt::ReadImage(path);
  pt::fuzz::ExpectNamedError(im, path);
  if (im.ok() && !im->Check().ok()) __builtin_trap();
  return 0;
}
