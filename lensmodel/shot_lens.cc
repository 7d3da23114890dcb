#include "lensmodel/shot_lens.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "core/csv.h"

namespace pt {

Result<ShotLens> ShotLens::Load(const std::string& shot_dir, const ShotLensOptions& options) {
  using R = Result<ShotLens>;
  auto manifest = ReadShotManifest(shot_dir);
  if (!manifest) return R::Fail(manifest.error());
  auto lens = ReadLensData(ShotPath(shot_dir, "lens_distortion.bin"));
  if (!lens) return R::Fail(lens.error());
  const std::string frames_path = ShotPath(shot_dir, "frames.csv");
  auto frames = ReadFramesCsv(frames_path);
  if (!frames) return R::Fail(frames.error());
  return FromParts(*manifest, *lens, *frames, options, frames_path);
}

Result<ShotLens> ShotLens::FromParts(const ShotManifest& manifest, const LensData& lens,
                                     const std::vector<FrameLensRow>& frames,
                                     const ShotLensOptions& options,
                                     const std::string& frames_name) {
  using R = Result<ShotLens>;
  if (manifest.width <= 0 || manifest.height <= 0 || !(manifest.pixel_pitch_mm > 0.0)) {
    return R::Fail("shot.json: image width, height and pixel_pitch_mm must be > 0");
  }
  if (manifest.width > kShotImageSideMax || manifest.height > kShotImageSideMax ||
      !(manifest.pixel_pitch_mm >= kShotPixelPitchMinMm &&
        manifest.pixel_pitch_mm <= kShotPixelPitchMaxMm)) {
    return R::Fail("shot.json: image " + std::to_string(manifest.width) + " x " +
                   std::to_string(manifest.height) + ", pixel pitch " +
                   FormatDouble(manifest.pixel_pitch_mm) +
                   " mm: outside the plausible ranges (docs/shot_screening.md)");
  }
  if (frames.empty()) return R::Fail(frames_name + ": no frame rows");
  ShotLens s;
  s.manifest_ = manifest;
  s.lens_ = lens;
  s.frames_ = frames;
  s.options_ = options;
  s.frames_name_ = frames_name;
  int n_close = 0;
  for (const FrameLensRow& row : frames) {
    if (!(row.focus_mm > 0.0)) {
      return R::Fail(frames_name + ": line " + std::to_string(row.line) +
                     ", column focus_mm: must be > 0 mm (or inf)");
    }
    const LensParams p = EvaluateLensParams(lens, row.focus_mm);
    if (!(p.f_mm > 0.0)) {
      std::ostringstream m;
      m << frames_name << ": line " << row.line << ", column focus_mm: at focus " << row.focus_mm
        << " mm (d_n = " << p.d_n << ") the lens data give f = " << p.f_mm << " mm, must be > 0";
      return R::Fail(m.str());
    }
    if (p.d_n > 1.0) {
      ++n_close;
      // Extrapolated cubics: the same plausible ranges as within [0, 1].
      std::ostringstream where;
      where << frames_name << ": line " << row.line << ", column focus_mm: at focus "
            << row.focus_mm << " mm";
      if (Status st = CheckLensParamsPlausible(lens, p, where.str()); !st) {
        return R::Fail(st.error());
      }
    }
  }
  if (n_close > 0) {
    std::ostringstream m;
    m << frames_name << ": " << n_close << " frame(s) focus closer than S_min = " << lens.S_min_mm
      << " mm (d_n > 1): the lens cubics are extrapolated there";
    s.warnings_.push_back(m.str());
  }
  return s;
}

int ShotLens::FrameIndex(long long frame) const {
  auto it = std::lower_bound(frames_.begin(), frames_.end(), frame,
                             [](const FrameLensRow& r, long long f) { return r.frame < f; });
  if (it == frames_.end() || it->frame != frame) return -1;
  return int(it - frames_.begin());
}

Result<FrameLensRow> ShotLens::LensRowForFrame(long long frame) const {
  const int i = FrameIndex(frame);
  if (i < 0) {
    return Result<FrameLensRow>::Fail(
        frames_name_ + ": frame " + std::to_string(frame) + " not found (frames " +
        std::to_string(frames_.front().frame) + "-" + std::to_string(frames_.back().frame) + ", " +
        std::to_string(frames_.size()) + " rows)");
  }
  return options_.fixed_focus ? frames_.front() : frames_[size_t(i)];
}

Result<LensParams> ShotLens::ParamsAtFrame(long long frame) const {
  auto row = LensRowForFrame(frame);
  if (!row) return Result<LensParams>::Fail(row.error());
  return EvaluateLensParams(lens_, row->focus_mm);
}

Result<CookeCamera> ShotLens::CameraAtFrame(long long frame) const {
  const int i = FrameIndex(frame);
  if (i < 0) {
    auto row = LensRowForFrame(frame);  // for its message
    return Result<CookeCamera>::Fail(row.error());
  }
  return CameraAtIndex(size_t(i));
}

CookeCamera ShotLens::CameraAtIndex(size_t i) const {
  if (i >= frames_.size()) throw std::out_of_range("ShotLens::CameraAtIndex");
  const FrameLensRow& row = options_.fixed_focus ? frames_.front() : frames_[i];
  return CookeCamera(manifest_.width, manifest_.height, manifest_.pixel_pitch_mm, lens_.a_nom_mm,
                     EvaluateLensParams(lens_, row.focus_mm), row.entrance_pupil_mm,
                     options_.camera);
}

}  // namespace pt
