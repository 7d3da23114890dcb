// The plate as the tracker sees it, shared by TrackShot and the second pass
// (tracker.h, second_pass.h): grey frames with the vignetting divided out,
// and the do-not-track masks (static image, rectangles, per-frame sequence).
//
// Devignetting: grey(x) / V(x), V the shading model at the frame's T-stop
// and lens centre (lensmodel/frame_vignetting.h); 1 / V capped at 20 where
// V <= 0.05. Maps cached by (T-stop, lens centre to 5 um).
//
// Masks: non-zero pixels of a mask image are masked (any channel of R, G, B);
// a rectangle x0 <= u < x1, y0 <= v < y1 is masked. A per-frame mask is a
// printf pattern with one integer conversion (%d, %04d, ...) replaced by the
// video frame number; a frame whose mask file is missing is an error naming
// the file.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "core/result.h"
#include "imageio/image_io.h"
#include "lensmodel/shading.h"
#include "lensmodel/shot_lens.h"
#include "tracker/image_sequence.h"
#include "tracker/tracker.h"

namespace pt::tracker {

class PlateReader {
 public:
  // shading: absent = the plate as it is.
  PlateReader(std::string shot_dir, const ShotLens* lens, std::optional<ShadingModel> shading,
              int threads);
  // Frame sf as grey (fraction of full scale, row-major, the shot's size),
  // vignetting divided out. Every frame must have the bit depth of the first
  // one read. Errors name the file.
  Status Read(const SequenceFrame& sf, std::vector<float>* grey);

 private:
  std::string shot_dir_;
  const ShotLens* lens_;
  std::optional<ShadingModel> shading_;
  int threads_;
  std::optional<PixelDepth> depth_;
  std::map<std::tuple<double, long long, long long>, std::vector<float>> inv_maps_;
};

// The shading model PlateReader divides out: the shot's (lens_shading.bin)
// when options.devignette, else none; when it does not load, none and a
// warning "vignetting not removed: ..." appended to *warnings.
std::optional<ShadingModel> PlateShading(const std::string& shot_dir, const TrackOptions& options,
                                         std::vector<std::string>* warnings);

// True if `path` is a per-frame mask pattern (contains one '%...d').
bool IsMaskPattern(const std::string& path);
// The pattern with the frame number substituted; "" if it is not a valid
// pattern (exactly one conversion %d / %0Nd / %Nd, other '%' written "%%").
std::string MaskPathForFrame(const std::string& pattern, long long frame);

// allowed[y * width + x] = 0 where the mask image at `path` is non-zero, 255
// elsewhere. Errors: unreadable file, size other than width x height (naming
// the file and both sizes).
Result<std::vector<uint8_t>> ReadMaskImageAllowed(const std::string& path, int width, int height);

// The do-not-track area of a shot: TrackOptions' mask image, rectangles and
// per-frame pattern.
class TrackMask {
 public:
  static Result<TrackMask> Make(const TrackOptions& options, int width, int height);
  // Loads the per-frame mask of `frame` (no-op without a pattern). Errors
  // name the file.
  Status SetFrame(long long frame);
  // Masked at pixel (u, v) (nearest pixel; outside the image: masked) in the
  // current frame.
  bool Masked(double u, double v) const;
  bool has_static() const { return !static_allowed_.empty() || !rects_.empty(); }
  bool has_sequence() const { return !pattern_.empty(); }
  // The static mask image's allowed map (empty when none).
  const std::vector<uint8_t>& static_allowed() const { return static_allowed_; }
  // The current frame's allowed map of the sequence (empty when none).
  const std::vector<uint8_t>& frame_allowed() const { return frame_allowed_; }

 private:
  int width_ = 0, height_ = 0;
  std::vector<uint8_t> static_allowed_;  // empty: none
  std::vector<MaskRect> rects_;
  std::string pattern_;
  std::vector<uint8_t> frame_allowed_;  // empty: none loaded
};

}  // namespace pt::tracker
