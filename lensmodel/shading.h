// The Cooke shading (vignetting) model, seed sections 7-10 with
// ../shared/spec/ERRATA.md (items 2, 3, 5 and the note on the shading
// position), and the lens_shading.bin reader (../shared/spec/FORMATS.md).
//
// v(x, a) = v_n(x) v_o(x, a): the light reaching a sensor point relative to
// the image centre with the iris stopped down (1 = no falloff).
//
// Inputs:
//   a: iris setting, a = 1 / T-stop (dimensionless; the model parameters
//      absorb the proportionality to the aperture radius). Precondition a > 0.
//   x: shading position. Spherical: distance of the sensor point from the LENS
//      CENTRE (the origin of D, i.e. the optical axis: the image centre
//      shifted by the lens data's cx, cy), in mm, divided by r0 (value 12, the
//      nominal image circle RADIUS, mm). Anamorphic: x horizontal (+ right),
//      y vertical (+ down; the model is even in both), each in mm from the lens
//      centre divided by w0 / 2 (value 18: nominal image width, mm).
//   The sensor point is the measured (distorted) position on the sensor: the
//   vignetting of a plate is a property of its pixels, no distortion
//   correction is involved.
//
// Spherical (12 values, seed 10 order, 1-based index in brackets):
//   [1-3] alpha1..3, [4-5] beta1, beta2, [6-8] mu1..3, [9-11] nu1..3, [12] r0 (mm)
//   v_n(x)  = 1 - (alpha1 x^2 + alpha2 x^4 + alpha3 x^6)               (eq. 1)
//   a_f(x)  = mu1 + mu2 x^2 + mu3 x^4                                  (eq. 3)
//   a_r(x)  = nu1 + nu2 x^2 + nu3 x^4                                  (eq. 4)
//   v_o     = B(a_f(x), a, a_r(x), beta1 x, beta2 x) / (pi a^2)         (eq. 2)
//   v       = v_n v_o                                                  (eq. 5)
// Anamorphic (19 values):
//   [1-3] alpha1..3, [4-5] beta1, beta2, [6-11] mu1..6, [12-17] nu1..6,
//   [18] w0 (mm, nominal image width), [19] h0 (mm, nominal image height;
//   read and validated, not used by the equations)
//   r       = sqrt(x^2 + y^2)                                          (eq. 6)
//   v_n(r)  = 1 - (alpha1 r^2 + alpha2 r^4 + alpha3 r^6)               (eq. 7)
//   a_f'    = mu1 + mu2 x^2 + mu3 y^2 + mu4 x^4 + mu5 x^2 y^2 + mu6 y^4 (eq. 8)
//   a_r'    = nu1 + nu2 x^2 + nu3 y^2 + nu4 x^4 + nu5 x^2 y^2 + nu6 y^4 (eq. 9)
//   v_o     = B(a_f', a, a_r', beta1 r, beta2 r) / (pi a^2)             (eq. 10)
// B is ThreeCircleArea (lensmodel/circle_area.h, seed 9.2): the front element
// (radius a_f) and the rear element (a_r) are circles whose centres shift by
// beta1 x and beta2 x from the iris circle (radius a), in opposite directions.
//
// Settled here (docs/shading.md): the offsets are signed positions along the
// line (front at -beta1 x, iris at 0, rear at +beta2 x); for beta1, beta2 >= 0
// that is exactly the seed's B(a_f, a, a_r, beta1 x, beta2 x); a negative beta
// (not expected from the seed's geometry) puts the circles in another order
// and B is evaluated with the circles sorted along the line. Element radii
// <= 0 pass no light (v_o = 0). v is not clamped: v_n can become negative far
// outside the image circle, and callers that divide by v guard it.
#pragma once

#include <array>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "core/result.h"
#include "lensmodel/circle_area.h"

namespace pt {

// ------------------------------------------------------ the model equations
// Each templated on the scalar (double, ceres::Jet).

// Eqs. 1 and 7: natural vignetting, r = x (spherical) or the radius (anamorphic).
template <typename T>
T NaturalVignetting(const T& r, const T& alpha1, const T& alpha2, const T& alpha3) {
  const T r2 = r * r;
  return T(1) - r2 * (alpha1 + r2 * (alpha2 + r2 * alpha3));
}

// Eqs. 3 and 4: radius of the front (mu) or rear (nu) element, spherical lens:
// c1 + c2 x^2 + c3 x^4 (iris units).
template <typename T>
T SphericalElementRadius(const T& x, const T& c1, const T& c2, const T& c3) {
  const T x2 = x * x;
  return c1 + x2 * (c2 + x2 * c3);
}

// Eqs. 8 and 9: radius of the front (mu) or rear (nu) element, anamorphic
// lens: c[0] + c[1] x^2 + c[2] y^2 + c[3] x^4 + c[4] x^2 y^2 + c[5] y^4.
template <typename T>
T AnamorphicElementRadius(const T& x, const T& y, const T* c) {
  const T x2 = x * x, y2 = y * y;
  return c[0] + c[1] * x2 + c[2] * y2 + c[3] * x2 * x2 + c[4] * x2 * y2 + c[5] * y2 * y2;
}

// Eqs. 2 and 10: optical vignetting, the unobscured fraction of the iris
// circle: B(a_f, a, a_r, off_f, off_r) / (pi a^2), with the front element
// centre at -off_f and the rear element centre at +off_r from the iris centre
// (off_f = beta1 x, off_r = beta2 x). Precondition: a > 0.
template <typename T>
T OpticalVignetting(const T& a_f, const T& a, const T& a_r, const T& off_f, const T& off_r) {
  constexpr double kPi = 3.14159265358979323846;
  T b;
  if (off_f >= T(0) && off_r >= T(0)) {
    b = ThreeCircleArea(a_f, a, a_r, off_f, off_r);  // the seed's configuration
  } else {
    // Sort the three circles along the line (positions -off_f, 0, +off_r).
    T p[3] = {-off_f, T(0), off_r};
    T rad[3] = {a_f, a, a_r};
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < 2 - i; ++j) {
        if (p[j + 1] < p[j]) {
          std::swap(p[j], p[j + 1]);
          std::swap(rad[j], rad[j + 1]);
        }
      }
    }
    b = ThreeCircleArea(rad[0], rad[1], rad[2], p[1] - p[0], p[2] - p[1]);
  }
  return b / (T(kPi) * a * a);
}

// ------------------------------------------------------------- parameters

enum class LensType { kSpherical, kAnamorphic };

// "spherical" / "anamorphic" (shot.json lens.type) -> LensType; error otherwise.
Result<LensType> ParseLensType(const std::string& name);
const char* LensTypeName(LensType type);

// The KKi coefficients (seed section 10), widened to double. For a spherical
// lens only mu[0..2], nu[0..2] are used (mu1..mu3, nu1..nu3) and w0, h0 are 0;
// for an anamorphic lens r0 is 0.
struct ShadingParams {
  LensType type = LensType::kSpherical;
  std::array<double, 3> alpha{};  // natural vignetting
  std::array<double, 2> beta{};   // element centre offsets per unit of x (iris units)
  std::array<double, 6> mu{};     // front element radius polynomial (iris units)
  std::array<double, 6> nu{};     // rear element radius polynomial (iris units)
  double r0_mm = 0;               // spherical: nominal image circle radius
  double w0_mm = 0, h0_mm = 0;    // anamorphic: nominal image width and height
};

// Eq. 5 (spherical): v(x, a) for normalised position x and iris a > 0.
template <typename T>
T SphericalVignetting(const ShadingParams& p, const T& x, const T& a) {
  const T vn = NaturalVignetting(x, T(p.alpha[0]), T(p.alpha[1]), T(p.alpha[2]));
  const T a_f = SphericalElementRadius(x, T(p.mu[0]), T(p.mu[1]), T(p.mu[2]));
  const T a_r = SphericalElementRadius(x, T(p.nu[0]), T(p.nu[1]), T(p.nu[2]));
  const T vo = OpticalVignetting(a_f, a, a_r, T(p.beta[0]) * x, T(p.beta[1]) * x);
  return vn * vo;
}

// Eqs. 6-10 (anamorphic): v(x, y, a) for normalised x, y and iris a > 0.
template <typename T>
T AnamorphicVignetting(const ShadingParams& p, const T& x, const T& y, const T& a) {
  using std::sqrt;
  const T r2 = x * x + y * y;
  // sqrt at 0 has an infinite derivative; r enters only through even powers
  // in v_n and through beta r in B, where r = 0 is the concentric case.
  const T r = r2 > T(0) ? sqrt(r2) : T(0);
  const T vn = NaturalVignetting(r, T(p.alpha[0]), T(p.alpha[1]), T(p.alpha[2]));
  const T mu[6] = {T(p.mu[0]), T(p.mu[1]), T(p.mu[2]), T(p.mu[3]), T(p.mu[4]), T(p.mu[5])};
  const T nu[6] = {T(p.nu[0]), T(p.nu[1]), T(p.nu[2]), T(p.nu[3]), T(p.nu[4]), T(p.nu[5])};
  const T a_f = AnamorphicElementRadius(x, y, mu);
  const T a_r = AnamorphicElementRadius(x, y, nu);
  const T vo = OpticalVignetting(a_f, a, a_r, T(p.beta[0]) * r, T(p.beta[1]) * r);
  return vn * vo;
}

// The model of one lens, evaluated at sensor positions in mm.
class ShadingModel {
 public:
  ShadingModel() = default;
  explicit ShadingModel(const ShadingParams& params) : params_(params) {}

  const ShadingParams& params() const { return params_; }
  LensType type() const { return params_.type; }
  // mm per unit of the shading position: r0 (spherical) or w0 / 2 (anamorphic).
  double PositionScaleMm() const;

  // v at a sensor point (dx_mm, dy_mm) relative to the LENS CENTRE (mm, x
  // right, y down) with the given T-stop (> 0; iris a = 1 / tstop).
  double Vignetting(double dx_mm, double dy_mm, double tstop) const;

  // The largest iris a with v(0, a) = 1: min(mu1, nu1). For a <= this (T-stop
  // >= 1 / this) the iris is the only stop on axis; wider open, the elements
  // clip the aperture even at the centre.
  double MaxUnvignettedIris() const;

 private:
  ShadingParams params_;
};

// Validates the KKi values read from `name` for a lens of `type`: count 12
// (spherical) or 19 (anamorphic) matching the type, all finite, r0 > 0
// (value 12) or w0 > 0, h0 > 0 (values 18, 19), and mu1 > 0, nu1 > 0 (values
// 6 and 9, or 6 and 12: element radii on axis; otherwise no light passes).
// Plausible ranges (docs/shading.md "Screening"; FORMATS.md gives none):
// |alpha_i|, |beta_i| <= 10, |mu_i|, |nu_i| <= 100 (iris units; a = 1 / T-stop
// is at most 2), r0, w0, h0 <= 200 mm.
// Errors name the file and value index:
//   "lens_shading.bin: value 12 (r0) is -3, must be > 0 mm"
//   "lens_shading.bin: value 1 (alpha1) is 1e+30, outside the plausible [-10, 10]"
//   "lens_shading.bin: 19 values (anamorphic layout) but the lens type is spherical"
constexpr double kShadingCoeffMax = 10.0;     // |alpha_i|, |beta_i|
constexpr double kShadingElementMax = 100.0;  // |mu_i|, |nu_i|
constexpr double kShadingSizeMaxMm = 200.0;   // r0, w0, h0
Result<ShadingModel> ShadingModelFromValues(const std::vector<float>& values, LensType type,
                                            const std::string& name);
// Reads and validates lens_shading.bin (12 or 19 little-endian float32).
Result<ShadingModel> ReadShadingModel(const std::string& path, LensType type);
// Reads SHOT/shot.json (for lens.type) and SHOT/lens_shading.bin.
Result<ShadingModel> LoadShotShading(const std::string& shot_dir);
// The inverse, for writers and tests: 12 or 19 float32 values in seed order.
std::vector<float> ShadingModelToValues(const ShadingModel& model);

// A vignetting map over a pixel grid (the pixel frame: origin at the centre
// of the top-left pixel, x right, y down). Pixel (u, v) sits at
//   dx_mm = (u - (W-1)/2) pitch - cx_mm,  dy_mm = (v - (H-1)/2) pitch - cy_mm
// from the lens centre (cx, cy: the lens data's lens centre offset at the
// frame's focus, mm, + right / + down; ERRATA "Pixel to mm").
struct VignetteGrid {
  int width = 0, height = 0;
  double pixel_pitch_mm = 0;
  double cx_mm = 0, cy_mm = 0;
};
// Row-major width x height values of v at the given T-stop. Preconditions
// (throw std::invalid_argument): width, height > 0, pitch > 0, tstop > 0.
// Rows are computed on up to `threads` threads (0: hardware concurrency).
std::vector<float> VignettingMap(const ShadingModel& model, const VignetteGrid& grid, double tstop,
                                 int threads = 0);

}  // namespace pt
