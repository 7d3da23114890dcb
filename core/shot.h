// The shot folder's manifest, shot.json (format "pupiltrack-shot/1",
// ../shared/spec/FORMATS.md), and the names of the files in a shot folder.
#pragma once

#include <string>

#include "core/result.h"

namespace pt {

struct ShotManifest {
  double fps = 0;                 // video frame rate, frames per second
  int width = 0, height = 0;      // image size, pixels
  double pixel_pitch_mm = 0;      // square pixels, mm
  std::string lens_type;          // "spherical" or "anamorphic"
  std::string lens_name, lens_serial;
};

// Plausible ranges of shot.json's numbers (FORMATS.md says only "positive";
// docs/shot_screening.md gives the reasons). A value outside is refused with
// the file, the key, the value and the range.
constexpr double kShotFpsMin = 1.0, kShotFpsMax = 1000.0;  // frames per second
constexpr long long kShotImageSideMax = 32768;            // pixels, width and height
constexpr double kShotPixelPitchMinMm = 1e-4;             // 0.1 micrometre
constexpr double kShotPixelPitchMaxMm = 1.0;              // 1 mm (scaled-down test plates)

// Reads SHOT/shot.json. Unknown keys are ignored; a missing or invalid
// required key is an error naming the file and the key; a number outside its
// plausible range is an error naming the file, key, value and range:
//   "shot.json: key 'image.width' is 3000000000, must be an integer in [1, 32768] ..."
Result<ShotManifest> ReadShotManifest(const std::string& shot_dir);
Status WriteShotManifest(const std::string& shot_dir, const ShotManifest& m);

// Joins a shot folder and a file name inside it.
std::string ShotPath(const std::string& shot_dir, const std::string& name);

}  // namespace pt
