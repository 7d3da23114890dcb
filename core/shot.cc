#include "core/shot.h"

#include <cerrno>
#include <cstring>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <nlohmann/json.hpp>

namespace pt {

std::string ShotPath(const std::string& shot_dir, const std::string& name) {
  if (shot_dir.empty()) return name;
  if (shot_dir.back() == '/') return shot_dir + name;
  return shot_dir + "/" + name;
}

Result<ShotManifest> ReadShotManifest(const std::string& shot_dir) {
  const std::string path = ShotPath(shot_dir, "shot.json");
  using R = Result<ShotManifest>;
  std::ifstream in(path);
  if (!in) return R::Fail(path + ": cannot open (" + std::strerror(errno) + ")");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    return R::Fail(path + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object()) return R::Fail(path + ": top level is not an object");
  if (!j.contains("format") || j["format"] != "pupiltrack-shot/1") {
    return R::Fail(path + ": key 'format' missing or not \"pupiltrack-shot/1\"");
  }
  ShotManifest m;
  auto fmt = [](double v) {
    std::ostringstream o;
    o << std::setprecision(12) << v;
    return o.str();
  };
  // A required number in [lo, hi]; `what` names the key in errors.
  auto number = [&](const nlohmann::json& obj, const char* key, const std::string& what,
                    double lo, double hi, double& out) -> Status {
    if (!obj.contains(key) || !obj[key].is_number()) {
      return Status::Fail(path + ": key '" + what + "' missing or not a positive number");
    }
    out = obj[key].get<double>();
    if (!(out > 0) || !std::isfinite(out)) {
      return Status::Fail(path + ": key '" + what + "' is " + fmt(out) +
                          ", not a positive number");
    }
    if (out < lo || out > hi) {
      return Status::Fail(path + ": key '" + what + "' is " + fmt(out) + ", outside the plausible [" +
                          fmt(lo) + ", " + fmt(hi) + "] (docs/shot_screening.md)");
    }
    return Status::Ok();
  };
  if (Status st = number(j, "fps", "fps", kShotFpsMin, kShotFpsMax, m.fps); !st) {
    return R::Fail(st.error());
  }
  if (!j.contains("image") || !j["image"].is_object()) {
    return R::Fail(path + ": key 'image' missing or not an object");
  }
  const auto& img = j["image"];
  for (const char* k : {"width", "height"}) {
    if (!img.contains(k) || !img[k].is_number_integer()) {
      return R::Fail(path + ": key 'image." + k + "' missing or not a positive integer");
    }
    // Compared as a double: a u64 or i64 beyond int never reaches get<int>.
    const double v = img[k].get<double>();
    if (!(v >= 1 && v <= double(kShotImageSideMax))) {
      return R::Fail(path + ": key 'image." + k + "' is " + img[k].dump() +
                     ", must be an integer in [1, " + std::to_string(kShotImageSideMax) +
                     "] pixels (docs/shot_screening.md)");
    }
  }
  m.width = img["width"].get<int>();
  m.height = img["height"].get<int>();
  if (Status st = number(img, "pixel_pitch_mm", "image.pixel_pitch_mm", kShotPixelPitchMinMm,
                         kShotPixelPitchMaxMm, m.pixel_pitch_mm);
      !st) {
    return R::Fail(st.error());
  }
  if (!j.contains("lens") || !j["lens"].is_object() || !j["lens"].contains("type") ||
      !j["lens"]["type"].is_string()) {
    return R::Fail(path + ": key 'lens.type' missing");
  }
  m.lens_type = j["lens"]["type"].get<std::string>();
  if (m.lens_type != "spherical" && m.lens_type != "anamorphic") {
    return R::Fail(path + ": key 'lens.type' is \"" + m.lens_type +
                   "\", expected \"spherical\" or \"anamorphic\"");
  }
  if (j["lens"].contains("name") && j["lens"]["name"].is_string())
    m.lens_name = j["lens"]["name"].get<std::string>();
  if (j["lens"].contains("serial") && j["lens"]["serial"].is_string())
    m.lens_serial = j["lens"]["serial"].get<std::string>();
  return m;
}

Status WriteShotManifest(const std::string& shot_dir, const ShotManifest& m) {
  nlohmann::json j;
  j["format"] = "pupiltrack-shot/1";
  j["fps"] = m.fps;
  j["image"] = {{"width", m.width}, {"height", m.height}, {"pixel_pitch_mm", m.pixel_pitch_mm}};
  j["lens"] = {{"type", m.lens_type}, {"name", m.lens_name}, {"serial", m.lens_serial}};
  const std::string path = ShotPath(shot_dir, "shot.json");
  std::ofstream out(path);
  if (!out) return Status::Fail(path + ": cannot write (" + std::strerror(errno) + ")");
  out << j.dump(2) << "\n";
  return out ? Status::Ok() : Status::Fail(path + ": write error");
}

}  // namespace pt
