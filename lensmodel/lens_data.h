// Cooke /i lens data (lens_distortion.bin) and per-frame lens metadata
// (frames.csv), and the focus dependence of the optical parameters.
//
// Seed sections 17-18 with ../shared/spec/ERRATA.md; byte layout and CSV
// columns in ../shared/spec/FORMATS.md.
//
// lens_distortion.bin: 42 little-endian float32, in this order (1-based
// value index in brackets):
//   [1] S_min (mm, minimum focus distance), [2] a_nom (mm, nominal image
//   circle DIAMETER), then 4 cubic coefficients (c0..c3, in d_n) for each of
//   f [3-6] (mm), cx [7-10] (mm), cy [11-14] (mm), K1 [15-18], K2 [19-22],
//   K3 [23-26], P1 [27-30], P2 [31-34], S1 [35-38] (mm), S2 [39-42] (mm).
//
// Focus dependence (seed 17):
//   d_n = S_min / S        (S: focus distance in mm; S = inf -> d_n = 0)
//   p(d_n) = p0 + p1 d_n + p2 d_n^2 + p3 d_n^3   for every parameter p.
// The float32 coefficients are widened to double and evaluated in double.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/result.h"

namespace pt {

// Index of each focus-dependent parameter in LensData::poly (seed 18 order).
enum LensParamIndex : int {
  kLensF = 0,
  kLensCx,
  kLensCy,
  kLensK1,
  kLensK2,
  kLensK3,
  kLensP1,
  kLensP2,
  kLensS1,
  kLensS2,
  kLensNumParams
};
// Names in seed 18 order: "f", "cx", "cy", "K1", ..., "S2".
const char* LensParamName(int index);

// The 42 values of lens_distortion.bin, widened to double.
struct LensData {
  double S_min_mm = 0;  // minimum focus distance, mm (value 1)
  double a_nom_mm = 0;  // nominal image circle DIAMETER, mm (value 2)
  // poly[p][k]: coefficient of d_n^k of parameter p (values 3 + 4 p + k).
  std::array<std::array<double, 4>, kLensNumParams> poly{};
};

// The optical parameters evaluated at one focus distance.
struct LensParams {
  double d_n = 0;                 // normalised focus S_min / S (0: infinity)
  double f_mm = 0;                // principal distance, mm
  double cx_mm = 0;               // lens centre offset from the PL mount centre, mm (+ right)
  double cy_mm = 0;               // mm (+ down)
  double K1 = 0, K2 = 0, K3 = 0;  // radial correction coefficients (D units)
  double P1 = 0, P2 = 0;          // decentering correction coefficients (D units)
  double S1_mm = 0, S2_mm = 0;    // entrance pupil off-axis shift, mm
};

// Seed 17: p(d_n) = c0 + c1 d_n + c2 d_n^2 + c3 d_n^3 (Horner). Works for
// double and ceres::Jet.
template <typename T>
T EvalLensCubic(const std::array<double, 4>& c, const T& d_n) {
  return T(c[0]) + d_n * (T(c[1]) + d_n * (T(c[2]) + d_n * T(c[3])));
}

// d_n = S_min / S; `focus_mm` = +inf gives 0. Precondition (throws
// std::invalid_argument): focus_mm > 0 (not NaN).
double NormalizedFocus(const LensData& lens, double focus_mm);

// All parameters at normalised focus d_n / at focus distance S (mm, may be inf).
LensParams EvaluateLensParamsAtDn(const LensData& lens, double d_n);
LensParams EvaluateLensParams(const LensData& lens, double focus_mm);

// Plausible ranges (FORMATS.md and the seed give none; docs/lensmodel.md
// "Screening" gives the reasons): S_min in (0, 1e5] mm, a_nom in (0, 200] mm,
// and over every focus from S_min to infinity (d_n in [0, 1]):
// 0 < f <= 2000 mm, |cx|, |cy| <= a_nom / 2, |K1|, |K2|, |K3| <= 10,
// |P1|, |P2| <= 1, |S1|, |S2| <= 1000 mm.
constexpr double kLensSMinMaxMm = 1e5;
constexpr double kLensImageCircleMaxMm = 200.0;
constexpr double kLensFocalLengthMaxMm = 2000.0;
constexpr double kLensRadialMax = 10.0;
constexpr double kLensDecenteringMax = 1.0;
constexpr double kLensPupilShiftMaxMm = 1000.0;
// The bound on |parameter `index`| (LensParamIndex) for a lens of a_nom.
double LensParamPlausibleMax(int index, double a_nom_mm);
// The parameters at one focus against the same bounds (for focus closer than
// S_min, where the cubics are extrapolated). `where` starts the message.
Status CheckLensParamsPlausible(const LensData& lens, const LensParams& params,
                                const std::string& where);

// Validates 42 values (as read from `name`): finite, S_min > 0, a_nom > 0,
// f(d_n) > 0 for every d_n in [0, 1] (checked exactly: end points and the
// stationary points of the cubic), and every parameter in its plausible
// range above. Errors name `name` and the value index:
//   "lens_distortion.bin: value 2 (a_nom) is -45.4, must be > 0 mm"
//   "lens_distortion.bin: f (values 3-6) is -1.2 mm at d_n = 0.73, must be > 0"
//   "lens_distortion.bin: K1 (values 15-18) reaches 1e+30 at d_n = 0, outside the plausible [-10, 10]"
Result<LensData> LensDataFromValues(const std::vector<float>& values, const std::string& name);
// Reads and validates a lens_distortion.bin file (42 float32 = 168 bytes).
Result<LensData> ReadLensData(const std::string& path);
// The inverse: the 42 float32 values (for writers and tests).
std::vector<float> LensDataToValues(const LensData& lens);

// One row of frames.csv (FORMATS.md).
struct FrameLensRow {
  long long frame = 0;           // video frame number
  double focus_mm = 0;           // focus distance S, mm; +inf for infinity focus
  double tstop = 0;              // T-stop (iris a = 1 / tstop)
  double entrance_pupil_mm = 0;  // focal plane -> entrance pupil, mm, + towards the scene
  int line = 0;                  // 1-based line in the file
};

// Plausible ranges of frames.csv's values (FORMATS.md gives only focus > 0
// or inf; docs/lensmodel.md "Screening"): focus_mm >= 10 mm (or inf), tstop
// in [0.5, 128], |entrance_pupil_mm| <= 2000 mm, frame in [0, 2^32 - 1] (the
// u32 frame numbers of kdi.bin).
constexpr double kFramesFocusMinMm = 10.0;
constexpr double kFramesTstopMin = 0.5, kFramesTstopMax = 128.0;
constexpr double kFramesEntrancePupilMaxMm = 2000.0;
constexpr long long kFramesFrameMax = 4294967295LL;

// Reads frames.csv: columns frame,focus_mm,tstop,entrance_pupil_mm (any
// order; further columns ignored). focus_mm > 0 or "inf"; tstop > 0;
// entrance_pupil_mm finite; all within the ranges above; frame numbers
// strictly increasing; at least one row. Errors name the file, line and column:
//   "frames.csv: line 7, column focus_mm: -3 must be > 0 (or inf)"
//   "frames.csv: line 7, column tstop: 1e300 is outside the plausible [0.5, 128] ..."
Result<std::vector<FrameLensRow>> ReadFramesCsv(const std::string& path);

}  // namespace pt
