// SynthLens::RoundedToFloat32 (datasets_synth/lens_synth.h): every value is
// the float32 the lens files hold, i.e. what a reader of lens_distortion.bin
// and lens_shading.bin sees. Guards against the GCC 12.2 miscompile of a
// field-by-field double -> float -> double round trip (lens_synth.cc), which
// left S_min and a_nom unrounded.
#include "datasets_synth/lens_synth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace pt::synth {
namespace {

void ExpectRoundedToTheFileFloats(const SynthLens& lens) {
  const SynthLens r = lens.RoundedToFloat32();
  const std::vector<float> d = lens.DistortionFloats(), s = lens.ShadingFloats();
  ASSERT_EQ(d.size(), 42u);
  ASSERT_EQ(s.size(), 12u);
  EXPECT_EQ(r.S_min_mm, double(d[0])) << lens.name;
  EXPECT_EQ(r.a_nom_mm, double(d[1])) << lens.name;
  size_t k = 2;
  for (size_t p = 0; p < r.poly.size(); ++p) {
    for (size_t j = 0; j < 4; ++j, ++k) {
      EXPECT_EQ(r.poly[p][j], double(d[k])) << lens.name << " " << LensParamName(int(p)) << j;
      // The nearest float32: within half an ulp of the original (ilogb(0)
      // is INT_MIN: zero is exact, and skipped).
      if (lens.poly[p][j] != 0) {
        const double ulp = std::ldexp(1.0, std::ilogb(lens.poly[p][j]) - 23);
        EXPECT_LE(std::fabs(r.poly[p][j] - lens.poly[p][j]), 0.5 * ulp);
      }
    }
  }
  for (size_t i = 0; i < r.shading.size(); ++i) EXPECT_EQ(r.shading[i], double(s[i])) << i;
  // Not rounded: what the files do not hold.
  EXPECT_EQ(r.name, lens.name);
  EXPECT_EQ(r.entrance_pupil_poly_dn, lens.entrance_pupil_poly_dn);
}

TEST(SynthLens, RoundedToFloat32HoldsTheFileFloats) {
  ExpectRoundedToTheFileFloats(DefaultSynthLens32mm());
  ExpectRoundedToTheFileFloats(WideSynthLens18mm());
  // 45.4 mm is not a float32: the nearest one is 45.400001525878906 (0x4235999a).
  const SynthLens r = DefaultSynthLens32mm().RoundedToFloat32();
  ASSERT_EQ(DefaultSynthLens32mm().a_nom_mm, 45.4);
  EXPECT_EQ(r.a_nom_mm, 45.400001525878906);
}

}  // namespace
}  // namespace pt::synth
