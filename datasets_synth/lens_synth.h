// The synthetic lens: the focus-dependent lens data (lens_distortion.bin,
// seed section 18), the entrance pupil position (frames.csv), shading
// (lens_shading.bin, seed section 10) and the body-to-camera transform
// T_B_C(focus) from ERRATA. The generator's own code: it never uses
// lensmodel/ to define what it writes.
//
//   d_n = S_min / S (S = focus distance, mm; infinity -> 0), seed 17
//   p(d_n) = p0 + p1 d_n + p2 d_n^2 + p3 d_n^3 for p in f, cx, cy, K1, K2, K3,
//     P1, P2, S1, S2 (f, cx, cy, S1, S2 in mm)
//   entrance pupil (mm, from the focal plane, positive towards the scene):
//     e(d_n) = e0 + e1 d_n + e2 d_n^2 (written per frame to frames.csv)
//   T_B_C = T_B_FP T_FP_C, R_FP_C = diag(1, -1, -1), C origin in FP =
//     (cx, -cy, -e) mm (ERRATA "Entrance pupil position").
#pragma once

#include <array>
#include <string>
#include <vector>

#include "lie/se3.h"

namespace pt::synth {

// Index of each polynomial in SynthLens::poly (file order, seed 18).
enum LensParam { kF = 0, kCx, kCy, kK1, kK2, kK3, kP1, kP2, kS1, kS2, kLensParamCount };
const char* LensParamName(int which);  // "f", "cx", ...

struct SynthLens {
  std::string name = "S7/i 32mm";
  double S_min_mm = 350.0;                                    // minimum focus, mm
  double a_nom_mm = 45.4;                                     // nominal image circle DIAMETER, mm
  std::array<std::array<double, 4>, kLensParamCount> poly{};  // coefficients in d_n
  std::array<double, 3> entrance_pupil_poly_dn{};             // mm
  std::array<double, 12> shading{};  // spherical KKi: alpha1..3, beta1..2, mu1..3, nu1..3, r0

  // 42 float32 of lens_distortion.bin: S_min, a_nom, then 4 per parameter.
  std::vector<float> DistortionFloats() const;
  std::vector<float> ShadingFloats() const;
  // The lens a reader of lens_distortion.bin sees (S_min, a_nom and the
  // polynomials rounded to float32). Per-frame truth uses this one.
  SynthLens RoundedToFloat32() const;

  // d_n = S_min / focus (focus = +inf gives 0).
  double NormalisedFocus(double focus_mm) const;
  // p(d_n) for one parameter.
  double Param(int which, double focus_mm) const;
  // e(d_n), mm.
  double EntrancePupilMm(double focus_mm) const;
};

// A 32 mm spherical S7/i-like prime (values of a realistic lens, chosen here).
SynthLens DefaultSynthLens32mm();
// An 18 mm wide spherical prime (focus_pull): stronger barrel distortion,
// larger off-axis pupil shift (S1, S2), 6% focus breathing, S_min 250 mm.
SynthLens WideSynthLens18mm();

// T_B_C at one frame: cx, cy in mm from the lens polynomials at the frame's
// focus, entrance pupil in mm as written to frames.csv.
SE3d SynthT_B_C(double cx_mm, double cy_mm, double entrance_pupil_mm);

}  // namespace pt::synth
