// A shot's lens: shot.json (image size, pixel pitch) + lens_distortion.bin +
// frames.csv, and the per-frame CookeCamera built from them
// (../shared/spec/FORMATS.md, seed sections 13-18, ERRATA).
#pragma once

#include <string>
#include <vector>

#include "core/result.h"
#include "core/shot.h"
#include "lensmodel/camera.h"
#include "lensmodel/lens_data.h"

namespace pt {

struct ShotLensOptions {
  CameraOptions camera;  // camera.pupil_shift = false: --no-pupil-shift
  // true (--fixed-focus ablation): every frame uses the FIRST frame's row of
  // frames.csv (its focus and entrance pupil), ignoring focus pulls.
  bool fixed_focus = false;
};

class ShotLens {
 public:
  // Loads SHOT/shot.json, SHOT/lens_distortion.bin, SHOT/frames.csv. Errors
  // name the file and position (see ReadLensData, ReadFramesCsv). Frames whose
  // focus is closer than S_min (d_n > 1, an extrapolation of the cubics) are
  // accepted and listed in warnings(); f must stay > 0 at every frame's focus.
  static Result<ShotLens> Load(const std::string& shot_dir,
                               const ShotLensOptions& options = ShotLensOptions());
  // The same from parts already in memory (tests, the synthetic writer).
  static Result<ShotLens> FromParts(const ShotManifest& manifest, const LensData& lens,
                                    const std::vector<FrameLensRow>& frames,
                                    const ShotLensOptions& options = ShotLensOptions(),
                                    const std::string& frames_name = "frames.csv");

  const ShotManifest& manifest() const { return manifest_; }
  const LensData& lens_data() const { return lens_; }
  const std::vector<FrameLensRow>& frames() const { return frames_; }
  const ShotLensOptions& options() const { return options_; }
  const std::vector<std::string>& warnings() const { return warnings_; }

  // Index of `frame` in frames(), or -1.
  int FrameIndex(long long frame) const;
  bool HasFrame(long long frame) const { return FrameIndex(frame) >= 0; }
  // The row used for `frame` (the first row under fixed_focus). Error when
  // the frame is not in frames.csv: "frames.csv: frame 17 not found (frames 1001-1300)".
  Result<FrameLensRow> LensRowForFrame(long long frame) const;
  // The lens parameters / camera at `frame`.
  Result<LensParams> ParamsAtFrame(long long frame) const;
  Result<CookeCamera> CameraAtFrame(long long frame) const;
  // The camera of row index i of frames() (0 <= i < frames().size(); throws otherwise).
  CookeCamera CameraAtIndex(size_t i) const;

 private:
  ShotManifest manifest_;
  LensData lens_;
  std::vector<FrameLensRow> frames_;
  ShotLensOptions options_;
  std::vector<std::string> warnings_;
  std::string frames_name_;
};

}  // namespace pt
