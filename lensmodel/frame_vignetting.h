// The vignetting map of one frame of a shot: what `pupiltrack vignette` writes
// and `pupiltrack devignette` divides by. Reads shot.json, lens_shading.bin,
// lens_distortion.bin and frames.csv; the frame's focus gives the lens centre
// (cx, cy), its T-stop (or an override) the iris a = 1 / T (seed 8-10).
#pragma once

#include <string>
#include <vector>

#include "core/result.h"
#include "core/shot.h"
#include "lensmodel/lens_data.h"
#include "lensmodel/shading.h"

namespace pt {

struct FrameVignetting {
  ShotManifest manifest;
  LensType type = LensType::kSpherical;
  FrameLensRow row;      // the frame's frames.csv row
  LensParams params;     // lens parameters at the frame's focus
  double tstop = 0;      // the T-stop used
  std::vector<float> v;  // row-major, manifest.width x manifest.height
};

// tstop_override > 0 replaces the frame's T-stop. Errors name the file (and
// the frame when it is not in frames.csv).
Result<FrameVignetting> ComputeFrameVignetting(const std::string& shot_dir, long long frame,
                                               double tstop_override, int threads);

}  // namespace pt
