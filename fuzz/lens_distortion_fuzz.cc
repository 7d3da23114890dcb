// lens_distortion.bin: ReadLensData and, when accepted, the camera of a
// 1920 x 1080 shot at three focus distances: a pixel's ray and a round trip
// through Project (finite where it succeeds).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "fuzz/fuzz_util.h"
#include "lensmodel/camera.h"
#include "lensmodel/lens_data.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = pt::fuzz::WriteInput(data, size, "lens_distortion.bin");
  auto lens = pt::ReadLensData(path);
  pt::fuzz::ExpectNamedError(lens, path);
  if (!lens.ok()) return 0;
  // Focus distances from infinity to S_min only (d_n in [0, 1], where the
  // reader guarantees the plausible ranges; closer focus is ShotLens's check).
  for (double focus : {std::numeric_limits<double>::infinity(), std::max(3000.0, lens->S_min_mm),
                       lens->S_min_mm}) {
    const pt::LensParams p = pt::EvaluateLensParams(*lens, focus);
    if (!pt::CheckLensParamsPlausible(*lens, p, "fuzz").ok()) __builtin_trap();
    const pt::CookeCamera cam(1920, 1080, 0.0165, lens->a_nom_mm, p, 110.0);
    for (const Eigen::Vector2d& uv : {Eigen::Vector2d(959.5, 539.5), Eigen::Vector2d(100, 900)}) {
      const pt::CameraRay ray = cam.RayFromPixel(uv);
      Eigen::Vector2d back;
      if (cam.Project(ray.origin_C + 2.0 * ray.direction_C.normalized(), &back) && !back.allFinite())
        __builtin_trap();
    }
  }
  return 0;
}
