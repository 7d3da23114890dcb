#include "lensmodel/shading.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "core/binary_io.h"
#include "core/shot.h"
#include "lensmodel/parallel_rows.h"

namespace pt {

Result<LensType> ParseLensType(const std::string& name) {
  if (name == "spherical") return LensType::kSpherical;
  if (name == "anamorphic") return LensType::kAnamorphic;
  return Result<LensType>::Fail("lens type '" + name + "' is neither 'spherical' nor 'anamorphic'");
}

const char* LensTypeName(LensType type) {
  return type == LensType::kSpherical ? "spherical" : "anamorphic";
}

double ShadingModel::PositionScaleMm() const {
  return params_.type == LensType::kSpherical ? params_.r0_mm : 0.5 * params_.w0_mm;
}

double ShadingModel::Vignetting(double dx_mm, double dy_mm, double tstop) const {
  const double a = 1.0 / tstop;
  const double scale = PositionScaleMm();
  if (params_.type == LensType::kSpherical) {
    return SphericalVignetting(params_, std::hypot(dx_mm, dy_mm) / scale, a);
  }
  return AnamorphicVignetting(params_, dx_mm / scale, dy_mm / scale, a);
}

double ShadingModel::MaxUnvignettedIris() const { return std::min(params_.mu[0], params_.nu[0]); }

namespace {

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

Result<ShadingModel> ShadingModelFromValues(const std::vector<float>& values, LensType type,
                                            const std::string& name) {
  using R = Result<ShadingModel>;
  const size_t n = values.size();
  const size_t expected = type == LensType::kSpherical ? 12 : 19;
  if (n != expected) {
    if (n == 12 || n == 19) {
      return R::Fail(name + ": " + std::to_string(n) + " values (" +
                     (n == 12 ? "spherical" : "anamorphic") + " layout) but the lens type is " +
                     LensTypeName(type) + " (shot.json lens.type), which needs " +
                     std::to_string(expected));
    }
    return R::Fail(name + ": " + std::to_string(n) + " values, expected " +
                   std::to_string(expected) + " for a " + LensTypeName(type) + " lens");
  }
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(values[i])) {
      return R::Fail(name + ": value " + std::to_string(i + 1) + " is not finite (" +
                     Num(values[i]) + ")");
    }
  }
  ShadingParams p;
  p.type = type;
  for (int i = 0; i < 3; ++i) p.alpha[i] = values[i];
  for (int i = 0; i < 2; ++i) p.beta[i] = values[3 + i];
  const int nc = type == LensType::kSpherical ? 3 : 6;  // coefficients per element
  for (int i = 0; i < nc; ++i) {
    p.mu[i] = values[5 + i];
    p.nu[i] = values[5 + nc + i];
  }
  // Value `index` (1-based) must be > 0.
  auto check_positive = [&](int index, const char* what, const char* unit) -> Status {
    if (values[index - 1] > 0.0f) return Status::Ok();
    return Status::Fail(name + ": value " + std::to_string(index) + " (" + what + ") is " +
                        Num(values[index - 1]) + ", must be > 0" + unit);
  };
  std::vector<Status> checks = {check_positive(6, "mu1, front element radius on axis", ""),
                                check_positive(6 + nc, "nu1, rear element radius on axis", "")};
  if (type == LensType::kSpherical) {
    checks.push_back(check_positive(12, "r0, nominal image circle radius", " mm"));
  } else {
    checks.push_back(check_positive(18, "w0, nominal image width", " mm"));
    checks.push_back(check_positive(19, "h0, nominal image height", " mm"));
  }
  // Plausible ranges (docs/shading.md "Screening"; FORMATS.md gives none).
  auto check_range = [&](int index, const char* what, double lo, double hi) -> Status {
    const double v = values[size_t(index - 1)];
    if (v >= lo && v <= hi) return Status::Ok();
    return Status::Fail(name + ": value " + std::to_string(index) + " (" + what + ") is " +
                        Num(v) + ", outside the plausible [" + Num(lo) + ", " + Num(hi) +
                        "] (docs/shading.md)");
  };
  const char* kAlpha[3] = {"alpha1", "alpha2", "alpha3"};
  for (int i = 0; i < 3; ++i) {
    checks.push_back(check_range(1 + i, kAlpha[i], -kShadingCoeffMax, kShadingCoeffMax));
  }
  checks.push_back(check_range(4, "beta1", -kShadingCoeffMax, kShadingCoeffMax));
  checks.push_back(check_range(5, "beta2", -kShadingCoeffMax, kShadingCoeffMax));
  for (int i = 0; i < 2 * nc; ++i) {
    checks.push_back(check_range(6 + i, i < nc ? "mu" : "nu", -kShadingElementMax,
                                 kShadingElementMax));
  }
  if (type == LensType::kSpherical) {
    checks.push_back(check_range(12, "r0, nominal image circle radius", 0, kShadingSizeMaxMm));
  } else {
    checks.push_back(check_range(18, "w0, nominal image width", 0, kShadingSizeMaxMm));
    checks.push_back(check_range(19, "h0, nominal image height", 0, kShadingSizeMaxMm));
  }
  for (const Status& st : checks) {
    if (!st) return R::Fail(st.error());
  }
  if (type == LensType::kSpherical) {
    p.r0_mm = values[11];
  } else {
    p.w0_mm = values[17];
    p.h0_mm = values[18];
  }
  return ShadingModel(p);
}

Result<ShadingModel> ReadShadingModel(const std::string& path, LensType type) {
  auto values = ReadFloat32File(path, {12, 19});
  if (!values) return Result<ShadingModel>::Fail(values.error());
  return ShadingModelFromValues(*values, type, path);
}

Result<ShadingModel> LoadShotShading(const std::string& shot_dir) {
  auto manifest = ReadShotManifest(shot_dir);
  if (!manifest) return Result<ShadingModel>::Fail(manifest.error());
  auto type = ParseLensType(manifest->lens_type);
  if (!type) {
    return Result<ShadingModel>::Fail(ShotPath(shot_dir, "shot.json") +
                                      ": lens.type: " + type.error());
  }
  return ReadShadingModel(ShotPath(shot_dir, "lens_shading.bin"), *type);
}

std::vector<float> ShadingModelToValues(const ShadingModel& model) {
  const ShadingParams& p = model.params();
  std::vector<float> v;
  for (double a : p.alpha) v.push_back(float(a));
  for (double b : p.beta) v.push_back(float(b));
  const int nc = p.type == LensType::kSpherical ? 3 : 6;
  for (int i = 0; i < nc; ++i) v.push_back(float(p.mu[i]));
  for (int i = 0; i < nc; ++i) v.push_back(float(p.nu[i]));
  if (p.type == LensType::kSpherical) {
    v.push_back(float(p.r0_mm));
  } else {
    v.push_back(float(p.w0_mm));
    v.push_back(float(p.h0_mm));
  }
  return v;
}

std::vector<float> VignettingMap(const ShadingModel& model, const VignetteGrid& grid, double tstop,
                                 int threads) {
  if (grid.width <= 0 || grid.height <= 0 || !(grid.pixel_pitch_mm > 0) || !(tstop > 0) ||
      !std::isfinite(grid.cx_mm) || !std::isfinite(grid.cy_mm) || !std::isfinite(tstop)) {
    throw std::invalid_argument("VignettingMap: need width, height > 0, pitch > 0, tstop > 0");
  }
  const int W = grid.width, H = grid.height;
  std::vector<float> v(size_t(W) * size_t(H));
  ParallelRows(H, threads, [&](int row_begin, int row_end) {
    for (int row = row_begin; row < row_end; ++row) {
      const double dy = (row - 0.5 * (H - 1)) * grid.pixel_pitch_mm - grid.cy_mm;
      float* out = v.data() + size_t(row) * W;
      for (int col = 0; col < W; ++col) {
        const double dx = (col - 0.5 * (W - 1)) * grid.pixel_pitch_mm - grid.cx_mm;
        out[col] = float(model.Vignetting(dx, dy, tstop));
      }
    }
  });
  return v;
}

}  // namespace pt
