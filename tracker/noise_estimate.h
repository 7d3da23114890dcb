// The sensor noise of one image, estimated from the image alone, and what it
// does to a template's correlation (tracker.h step 3: the appearance test).
//
// Noise sigma (Immerkaer 1996, "Fast noise variance estimation", with the
// edge exclusion of Tai & Yang 2008): the 3x3 operator
//   N = [1 -2 1; -2 4 -2; 1 -2 1]   (the difference of two Laplacians)
// is zero on any locally linear intensity, and on white noise of sigma its
// response is N(0, 36 sigma^2), so E|I * N| = 6 sigma sqrt(2 / pi). Texture
// and edges raise |I * N|: pixels whose Sobel gradient |gx| + |gy| is in
// the upper 1 - keep_fraction of the sampled pixels are left out. N is even in x and
// y, the Sobel kernels odd in one of them, so on white noise the two
// responses are uncorrelated (independent: jointly Gaussian) and choosing
// pixels by their gradient does not bias the estimate on flat areas.
//   sigma = sqrt(pi / 2) / 6 * mean over the kept pixels of |I * N|.
// Evaluated on a regular grid of about max_samples interior pixels (the
// cost does not grow with the resolution). Units: those of the image.
//
// Correlation of a template with its match under noise (Spearman's
// correction for attenuation): a template T = S + n_T and its match
// I = a S' + b + n_I with independent noise of variances s_T^2, s_I^2 have
//   ncc(T, I) = ncc(S, S') sqrt(rel_T rel_I),  rel = 1 - s^2 / var,
// var the measured variance (signal + noise) of each over the patch. The
// appearance test compares ncc(S, S') -- how far the patch itself has
// changed -- with its threshold, not the measured ncc, which on a weak
// texture is pulled down by the noise alone (on a patch of 3 grey levels
// rms in 1.2 levels of noise to ~0.84 with no change at all).
#pragma once

#include "tracker/template_align.h"

namespace pt::tracker {

// Noise sigma of `image` (its own units); 0 for an image too small (< 8 x 8)
// or without a flat enough part (all kept responses zero: a noiseless
// synthetic image).
double EstimateNoiseSigma(const FloatPlane& image, int max_samples = 10000,
                          double keep_fraction = 0.5);

// Variance factor of a bilinear sample of white noise at sub-pixel fraction
// (fx, fy) in [0, 1): ((1 - fx)^2 + fx^2) ((1 - fy)^2 + fy^2), in [1/4, 1].
double BilinearNoiseFactor(double fx, double fy);

// The correlation corrected for attenuation, ncc / sqrt(rel_t rel_i), with
// rel = 1 - noise_var / var; returns the measured ncc when either
// reliability is below min_reliability (a patch that is mostly noise: no
// correction is trusted), and at most 1.
double NoiseCorrectedNcc(double ncc, double var_t, double noise_var_t, double var_i,
                         double noise_var_i, double min_reliability = 0.5);

}  // namespace pt::tracker
