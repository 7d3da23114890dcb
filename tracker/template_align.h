// A feature's reference appearance and its alignment to a later frame
// (tracker.h step 3), on plain float images (row-major, no OpenCV).
//
// Template: the (2h+1)^2 pixel values T_i at integer pixels x_i around the
// feature f in its reference frame, offsets d_i = x_i - f, central-difference
// gradients g_i. Alignment to image I (bilinear) by an affine warp of the
// template about the feature,
//   W(d; A, p) = p + A d   (p: the feature in I; A: 2x2, I at the start),
// with gain and bias a, b:
//   min sum_i (I(W(d_i)) - (a T_i + b))^2.
// Inverse compositional Gauss-Newton (Baker & Matthews 2004) on the six
// warp parameters q = (A - I, p) ordered [A00 A01 A10 A11 px py]: per
// iteration (a, b) by least squares of the samples on T, residual
//   r_i = (I(W(d_i)) - b) / a - T_i,
// step dq = H^-1 sum_i J_i r_i with the constant template Jacobian
//   J_i = [gx dx, gx dy, gy dx, gy dy, gx, gy]_i,  H = sum_i J_i J_i^T,
// and the warp update W <- W o W(dq)^-1:
//   A' = A (I + dA)^-1,  p' = p - A' dp.
// The affine part follows the patch's change of scale, rotation and shear
// (walking in, focus breathing, perspective), so the feature point itself,
// W(0) = p, is what is tracked: no bias from a deformed patch. Units: pixels;
// intensities any.
//
// Near the image edge (MakeTemplate with clip, AlignTemplate with clip) the
// template is clipped to the image by a mask w_i in {0, 1}: the sums above
// (H, the gain fit, the residual's gradient, the correlation) run over the
// pixels with w_i = 1 only, i.e. J_i = 0 where w_i = 0. w_i = 0 where the
// reference pixel has no central difference inside the image (x_i outside
// [1, W-2] x [1, H-2]) and, per alignment, where the pixel's warped position
// at the start, p0 + A0 d_i, lies within 0.5 px of the bilinear domain's
// edge ([0, W-1) x [0, H-1)); H is then recomputed over the remaining
// pixels. During the iterations a kept pixel's sample position is clamped
// into the domain (it moves by the step, << 1 px once KLT has started it).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace pt::tracker {

struct FloatPlane {
  int width = 0, height = 0;
  const float* data = nullptr;  // row-major
  float at(int x, int y) const { return data[size_t(y) * size_t(width) + size_t(x)]; }
};

// Bilinear sample; precondition 0 <= x < width - 1, 0 <= y < height - 1.
inline float Bilinear(const FloatPlane& im, double x, double y) {
  const int x0 = int(x), y0 = int(y);
  const float fx = float(x - x0), fy = float(y - y0);
  const float* p = im.data + size_t(y0) * size_t(im.width) + size_t(x0);
  const float top = p[0] + fx * (p[1] - p[0]);
  const float bot = p[im.width] + fx * (p[im.width + 1] - p[im.width]);
  return top + fy * (bot - top);
}

struct FeatureTemplate {
  int half = 0;
  Eigen::Vector2d f = Eigen::Vector2d::Zero();   // feature position in the reference frame
  Eigen::Vector2d x0 = Eigen::Vector2d::Zero();  // x_i - f of the first sample (top-left)
  std::vector<float> value, gx, gy;              // (2h+1)^2 each, row-major
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();  // sum J J^T
  bool h_ok = false;  // H invertible (textured enough for the affine warp)
  // The feature point's offset from where MakeTemplate put it (the centre of
  // the pixel block up to rounding): CentreOnMinimumVariance; zero otherwise.
  Eigen::Vector2d shift = Eigen::Vector2d::Zero();
  // Clipped to the image (header comment): valid[i] = w_i; empty when every
  // pixel lies inside (the unclipped template). The clipped pixels carry
  // value 0 and gradients 0 (so H sums over the valid ones only).
  std::vector<uint8_t> valid;
  int n_valid = 0;  // pixels with w_i = 1
};

// Takes the template around f (sub-pixel) from image; false if it does not
// fit inside the image with a 1-pixel margin. With clip, a template that does
// not fit is clipped to the image instead (header comment); false then only
// when f's own pixel lies outside [1, W-2] x [1, H-2].
bool MakeTemplate(const FloatPlane& image, const Eigen::Vector2d& f, int half,
                  FeatureTemplate* tpl, bool clip = false);

// Moves the template's feature point f (the centre of the affine warp: the
// point that is tracked) to the point of the patch whose aligned position
// varies least under white noise, keeping the same pixels. The aligned warp
// (dA, dp) has covariance s^2 H^-1; the point at offset c from f is
// p + A c, whose error is dA c + dp, so with S = H^-1 (ordered [A00 A01 A10
// A11 px py])
//   E|dA c + dp|^2 / s^2 = c^T Q c + 2 c^T v + S_px,px + S_py,py,
//   Q = S_{A00 A01} + S_{A10 A11} (2 x 2 blocks),  v = S_{A0., px} + S_{A1., py},
//   c* = -Q^-1 v  (each axis limited to max_shift_px).
// About c* the estimated position does not carry the noise of the four
// affine parameters (to first order); about a corner whose texture lies to
// one side of it the two differ by a pixel or two. The point moves only if
// that divides the predicted variance by at least min_gain (a symmetric
// patch -- a mark, a cross -- keeps its detected point): f <- f + c*,
// x0 <- x0 - c*, shift = c*, H and h_ok recomputed. Returns whether it moved.
bool CentreOnMinimumVariance(FeatureTemplate* tpl, double max_shift_px, double min_gain);

struct AlignResult {
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  Eigen::Matrix2d A = Eigen::Matrix2d::Identity();
  double gain = 1, bias = 0;
  double ncc = 0;  // zero-mean normalised correlation of I samples with T at p
  // Variances over the patch (per sample) of the template and of the I
  // samples at the final warp: the noise correction of ncc
  // (noise_estimate.h) needs them.
  double template_var = 0, sample_var = 0;
  int iterations = 0;
  bool ok = false;  // converged and stayed inside the image
};

// Gauss-Newton from (A0, p0), at most max_iterations, stops when the step
// moves no template pixel by more than eps_px. ok = false when the patch
// leaves the image, the system is singular or A degenerates (singular values
// outside [0.5, 2]). clip: pixels whose warped start position lies outside
// the image are left out instead (header comment; needed for a clipped
// template, whose clipped pixels are always left out); at least
// min_clip_fraction of the template's pixels must remain (and H stay
// invertible), else not ok.
AlignResult AlignTemplate(const FeatureTemplate& tpl, const FloatPlane& image,
                          const Eigen::Vector2d& p0, int max_iterations = 10, double eps_px = 1e-3,
                          const Eigen::Matrix2d& A0 = Eigen::Matrix2d::Identity(),
                          bool clip = false, double min_clip_fraction = 0.25);

}  // namespace pt::tracker
