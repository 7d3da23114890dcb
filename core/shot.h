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

// Reads SHOT/shot.json. Unknown keys are ignored; a missing or invalid
// required key is an error naming the file and the key.
Result<ShotManifest> ReadShotManifest(const std::string& shot_dir);
Status WriteShotManifest(const std::string& shot_dir, const ShotManifest& m);

// Joins a shot folder and a file name inside it.
std::string ShotPath(const std::string& shot_dir, const std::string& name);

}  // namespace pt
