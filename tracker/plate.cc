// PlateReader, PlateShading, mask images and patterns, TrackMask (plate.h).
#include "tracker/plate.h"

#include <cmath>
#include <cstdio>
#include <utility>

#include "lensmodel/frame_vignetting.h"

namespace pt::tracker {

PlateReader::PlateReader(std::string shot_dir, const ShotLens* lens,
                         std::optional<ShadingModel> shading, int threads)
    : shot_dir_(std::move(shot_dir)), lens_(lens), shading_(std::move(shading)), threads_(threads) {}

Status PlateReader::Read(const SequenceFrame& sf, std::vector<float>* grey) {
  const ShotManifest& man = lens_->manifest();
  auto img = ReadGreyFrame(sf.path, man.width, man.height, depth_ ? &*depth_ : nullptr);
  if (!img.ok()) return Status::Fail(img.error());
  if (!depth_) depth_ = img->depth;
  *grey = std::move(img->pixels);
  if (!shading_) return Status::Ok();
  const auto row = lens_->LensRowForFrame(sf.frame);
  if (!row.ok()) return Status::Fail(row.error());
  const auto params = lens_->ParamsAtFrame(sf.frame);
  if (!params.ok()) return Status::Fail(params.error());
  const auto key = std::make_tuple(row->tstop, std::llround(params->cx_mm * 200.0),
                                   std::llround(params->cy_mm * 200.0));
  auto it = inv_maps_.find(key);
  if (it == inv_maps_.end()) {
    if (inv_maps_.size() > 16) inv_maps_.clear();
    auto fv = ComputeFrameVignetting(shot_dir_, sf.frame, 0.0, threads_);
    if (!fv.ok()) return Status::Fail(fv.error());
    std::vector<float> inv(fv->v.size());
    for (size_t i = 0; i < inv.size(); ++i) inv[i] = fv->v[i] > 0.05f ? 1.0f / fv->v[i] : 20.0f;
    it = inv_maps_.emplace(key, std::move(inv)).first;
  }
  for (size_t i = 0; i < grey->size(); ++i) (*grey)[i] *= it->second[i];
  return Status::Ok();
}

std::optional<ShadingModel> PlateShading(const std::string& shot_dir, const TrackOptions& options,
                                         std::vector<std::string>* warnings) {
  if (!options.devignette) return std::nullopt;
  auto sh = LoadShotShading(shot_dir);
  if (!sh.ok()) {
    warnings->push_back("vignetting not removed: " + sh.error());
    return std::nullopt;
  }
  return *sh;
}

namespace {

// Position and length of the single integer conversion of a pattern, or
// false (none, several, or an unknown conversion).
bool FindConversion(const std::string& p, size_t* pos, size_t* len) {
  int found = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    if (p[i] != '%') continue;
    if (i + 1 < p.size() && p[i + 1] == '%') {
      ++i;
      continue;
    }
    size_t j = i + 1;
    while (j < p.size() && std::isdigit(static_cast<unsigned char>(p[j]))) ++j;
    if (j >= p.size() || p[j] != 'd' || j - i - 1 > 2) return false;
    *pos = i;
    *len = j + 1 - i;
    ++found;
    i = j;
  }
  return found == 1;
}

}  // namespace

bool IsMaskPattern(const std::string& path) {
  size_t pos = 0, len = 0;
  return FindConversion(path, &pos, &len);
}

std::string MaskPathForFrame(const std::string& pattern, long long frame) {
  size_t pos = 0, len = 0;
  if (!FindConversion(pattern, &pos, &len)) return "";
  const std::string spec = pattern.substr(pos, len - 1) + "lld";
  char buf[64];
  std::snprintf(buf, sizeof buf, spec.c_str(), frame);
  std::string out;
  auto unescape = [&](const std::string& s) {
    for (size_t i = 0; i < s.size(); ++i) {
      out += s[i];
      if (s[i] == '%' && i + 1 < s.size() && s[i + 1] == '%') ++i;
    }
  };
  unescape(pattern.substr(0, pos));
  out += buf;
  unescape(pattern.substr(pos + len));
  return out;
}

Result<std::vector<uint8_t>> ReadMaskImageAllowed(const std::string& path, int width, int height) {
  using R = Result<std::vector<uint8_t>>;
  auto mask = ReadImage(path);
  if (!mask.ok()) return R::Fail(mask.error());
  if (mask->width != width || mask->height != height) {
    return R::Fail(path + ": mask is " + std::to_string(mask->width) + "x" +
                   std::to_string(mask->height) + ", the shot's frames are " +
                   std::to_string(width) + "x" + std::to_string(height));
  }
  std::vector<uint8_t> allowed(mask->pixels(), 255);
  const int colour = mask->channels >= 3 ? 3 : 1;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      for (int c = 0; c < colour; ++c) {
        if (mask->at(x, y, c) != 0) allowed[size_t(y) * size_t(width) + size_t(x)] = 0;
      }
    }
  }
  return allowed;
}

Result<TrackMask> TrackMask::Make(const TrackOptions& options, int width, int height) {
  using R = Result<TrackMask>;
  TrackMask m;
  m.width_ = width;
  m.height_ = height;
  m.rects_ = options.mask_rects;
  m.pattern_ = options.mask_sequence;
  if (!m.pattern_.empty() && !IsMaskPattern(m.pattern_)) {
    return R::Fail(m.pattern_ +
                   ": a per-frame mask needs exactly one frame-number conversion (%d, %04d, ...)");
  }
  if (!options.mask_image.empty()) {
    auto a = ReadMaskImageAllowed(options.mask_image, width, height);
    if (!a.ok()) return R::Fail(a.error());
    m.static_allowed_ = std::move(a.value());
  }
  return m;
}

Status TrackMask::SetFrame(long long frame) {
  if (pattern_.empty()) return Status::Ok();
  const std::string path = MaskPathForFrame(pattern_, frame);
  auto a = ReadMaskImageAllowed(path, width_, height_);
  if (!a.ok()) {
    return Status::Fail("per-frame mask of frame " + std::to_string(frame) + ": " + a.error());
  }
  frame_allowed_ = std::move(a.value());
  return Status::Ok();
}

bool TrackMask::Masked(double u, double v) const {
  const long long x = std::llround(u), y = std::llround(v);
  if (!(x >= 0 && y >= 0 && x < width_ && y < height_)) return true;
  const size_t i = size_t(y) * size_t(width_) + size_t(x);
  if (!static_allowed_.empty() && static_allowed_[i] == 0) return true;
  if (!frame_allowed_.empty() && frame_allowed_[i] == 0) return true;
  for (const auto& r : rects_) {
    if (u >= r.x0 && u < r.x1 && v >= r.y0 && v < r.y1) return true;
  }
  return false;
}

}  // namespace pt::tracker
