#include "tracker/template_align.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

namespace pt::tracker {

namespace {

// H = sum_i J_i J_i^T, J_i = [gx dx, gx dy, gy dx, gy dy, gx, gy]_i, over the
// side x side pixels with offsets d_i = x0 + (x, y) (a pixel with zero
// gradient adds nothing: the clipped ones).
Eigen::Matrix<double, 6, 6> HessianOf(const Eigen::Vector2d& x0, int side, const float* gx,
                                      const float* gy) {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  size_t k = 0;
  for (int y = 0; y < side; ++y) {
    for (int x = 0; x < side; ++x, ++k) {
      if (gx[k] == 0 && gy[k] == 0) continue;
      const double dx = x0.x() + x, dy = x0.y() + y;
      const double gxk = gx[k], gyk = gy[k];
      Eigen::Matrix<double, 6, 1> J;
      J << gxk * dx, gxk * dy, gyk * dx, gyk * dy, gxk, gyk;
      H.selfadjointView<Eigen::Lower>().rankUpdate(J);
    }
  }
  H = H.selfadjointView<Eigen::Lower>();
  return H;
}

// Invertible with margin: the smallest eigenvalue above 1e-6 of the largest.
bool InvertibleWithMargin(const Eigen::Matrix<double, 6, 6>& H) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(H, Eigen::EigenvaluesOnly);
  return es.eigenvalues()(0) > 1e-6 * es.eigenvalues()(5) && es.eigenvalues()(5) > 0;
}

// H about the template's feature point, and whether it is invertible.
void ComputeHessian(FeatureTemplate* tpl) {
  tpl->H = HessianOf(tpl->x0, 2 * tpl->half + 1, tpl->gx.data(), tpl->gy.data());
  tpl->h_ok = InvertibleWithMargin(tpl->H);
}

}  // namespace

bool CentreOnMinimumVariance(FeatureTemplate* tpl, double max_shift_px, double min_gain) {
  if (!tpl->h_ok) return false;
  const Eigen::Matrix<double, 6, 6> S =
      tpl->H.ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity());
  const Eigen::Matrix2d Q = S.block<2, 2>(0, 0) + S.block<2, 2>(2, 2);
  const Eigen::Vector2d v = S.block<2, 1>(0, 4) + S.block<2, 1>(2, 5);
  const double v0 = S(4, 4) + S(5, 5);  // at f
  // Predicted variance at offset c (over s^2).
  auto var_at = [&](const Eigen::Vector2d& c) { return v0 + c.dot(Q * c) + 2 * c.dot(v); };
  const double L = max_shift_px;
  Eigen::Vector2d c = -Q.ldlt().solve(v);
  if (!c.allFinite()) return false;
  if (std::abs(c.x()) > L || std::abs(c.y()) > L) {
    // The minimum over the box |c_x|, |c_y| <= L (var_at is convex: on the
    // box's boundary when the free minimum lies outside). On the edge c_a =
    // +-L the minimum over the other coordinate b is
    //   c_b = -(Q_ab c_a + v_b) / Q_bb, clamped to [-L, L];
    // the best of the four edges. (Clamping c* axis by axis is not this
    // minimum when Q has an off-diagonal term.)
    double best = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 2; ++a) {
      const int b = 1 - a;
      for (double ca : {-L, L}) {
        Eigen::Vector2d e;
        e(a) = ca;
        e(b) = Q(b, b) > 0 ? std::clamp(-(Q(a, b) * ca + v(b)) / Q(b, b), -L, L) : 0.0;
        const double ve = var_at(e);
        if (ve < best) {
          best = ve;
          c = e;
        }
      }
    }
  }
  const double vc = var_at(c);
  if (!(vc > 0 && v0 >= min_gain * vc)) return false;
  tpl->f += c;
  tpl->x0 -= c;
  tpl->shift += c;
  ComputeHessian(tpl);
  return true;
}

bool MakeTemplate(const FloatPlane& image, const Eigen::Vector2d& f, int half,
                  FeatureTemplate* tpl, bool clip) {
  const int cx = int(std::lround(f.x())), cy = int(std::lround(f.y()));
  const bool fits = !(cx - half - 1 < 0 || cy - half - 1 < 0 || cx + half + 1 >= image.width ||
                      cy + half + 1 >= image.height);
  if (!fits && !(clip && cx >= 1 && cy >= 1 && cx <= image.width - 2 && cy <= image.height - 2)) {
    return false;
  }
  const int side = 2 * half + 1;
  tpl->half = half;
  tpl->f = f;
  tpl->x0 = Eigen::Vector2d(cx - half - f.x(), cy - half - f.y());
  tpl->value.resize(size_t(side * side));
  tpl->gx.resize(tpl->value.size());
  tpl->gy.resize(tpl->value.size());
  tpl->valid.clear();
  if (!fits) tpl->valid.assign(tpl->value.size(), 0);
  tpl->n_valid = 0;
  size_t k = 0;
  for (int y = cy - half; y <= cy + half; ++y) {
    for (int x = cx - half; x <= cx + half; ++x, ++k) {
      // Clipped: no central difference inside the image.
      if (!fits && (x < 1 || y < 1 || x > image.width - 2 || y > image.height - 2)) {
        tpl->value[k] = tpl->gx[k] = tpl->gy[k] = 0;
        continue;
      }
      if (!fits) tpl->valid[k] = 1;
      ++tpl->n_valid;
      tpl->value[k] = image.at(x, y);
      tpl->gx[k] = 0.5f * (image.at(x + 1, y) - image.at(x - 1, y));
      tpl->gy[k] = 0.5f * (image.at(x, y + 1) - image.at(x, y - 1));
    }
  }
  tpl->shift.setZero();
  ComputeHessian(tpl);
  return true;
}

namespace {

// Per-thread work buffers of AlignTemplate (no allocation per call).
struct AlignScratch {
  std::vector<float> samples;  // I(W(d_i))
  std::vector<float> r;        // residuals r_i
  std::vector<float> tc;       // T_i - mean(T)
  std::vector<float> sd;       // gx dx, gx dy, gy dx, gy dy (n each): J_i's affine part
  std::vector<int> idx;        // one row of samples: top-left tap offsets,
  std::vector<float> fu, fv;   // and fractions
  // Clipped alignment: this call's mask w_i (1 / 0) and the gradients with
  // the left-out pixels zeroed.
  std::vector<float> w, gxm, gym;
};

AlignScratch& Scratch() {
  thread_local AlignScratch s;
  return s;
}

// sum_{i < n} f(i) with 8 float partial sums in a fixed order: vectorisable,
// and the same result for the same data (deterministic).
template <class F>
double Sum8(int n, const F& f) {
  float acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  int i = 0;
  for (; i + 8 <= n; i += 8) {
    for (int j = 0; j < 8; ++j) acc[j] += f(i + j);
  }
  for (int j = 0; i < n; ++i, ++j) acc[j] += f(i);
  return double((acc[0] + acc[4]) + (acc[1] + acc[5])) +
         double((acc[2] + acc[6]) + (acc[3] + acc[7]));
}

// Singular values of a 2x2 matrix (closed form).
void SingularValues2(const Eigen::Matrix2d& A, double* s_max, double* s_min) {
  const double fro2 = A.squaredNorm();
  const double det = std::abs(A.determinant());
  const double disc = std::sqrt(std::max(0.0, fro2 * fro2 - 4 * det * det));
  *s_max = std::sqrt(0.5 * (fro2 + disc));
  *s_min = *s_max > 0 ? det / *s_max : 0.0;
}

}  // namespace

AlignResult AlignTemplate(const FeatureTemplate& tpl, const FloatPlane& image,
                          const Eigen::Vector2d& p0, int max_iterations, double eps_px,
                          const Eigen::Matrix2d& A0, bool clip, double min_clip_fraction) {
  AlignResult res;
  res.p = p0;
  res.A = A0;
  if (!tpl.h_ok) return res;
  const int side = 2 * tpl.half + 1;
  const int n = side * side;
  AlignScratch& scratch = Scratch();
  scratch.samples.resize(size_t(n));
  scratch.tc.resize(size_t(n));
  scratch.r.resize(size_t(n));
  scratch.idx.resize(size_t(side));
  scratch.fu.resize(size_t(side));
  scratch.fv.resize(size_t(side));
  float* const S = scratch.samples.data();
  float* const Tc = scratch.tc.data();
  const float* const T = tpl.value.data();
  const float* GX = tpl.gx.data();
  const float* GY = tpl.gy.data();
  // |d| bound of the template offsets (+1), the point moved by shift.
  const double ext =
      tpl.half + 1.0 + std::max(std::abs(tpl.shift.x()), std::abs(tpl.shift.y()));
  // The warped patch's bounding box inside the bilinear domain.
  auto box_inside = [&](const Eigen::Matrix2d& A, const Eigen::Vector2d& p) {
    const double rx = ext * (std::abs(A(0, 0)) + std::abs(A(0, 1)));
    const double ry = ext * (std::abs(A(1, 0)) + std::abs(A(1, 1)));
    return p.x() - rx >= 0 && p.y() - ry >= 0 && p.x() + rx < image.width - 1 &&
           p.y() + ry < image.height - 1;
  };
  // Clipped to the image (header comment): this call's mask W, the
  // gradients zeroed outside it, H over the kept pixels.
  const bool masked = !tpl.valid.empty() || (clip && !box_inside(A0, p0));
  if (masked && !clip) return res;
  const float* W = nullptr;
  double nv = double(n);  // pixels in the sums
  Eigen::Matrix<double, 6, 6> H = tpl.H;
  if (masked) {
    scratch.w.resize(size_t(n));
    scratch.gxm.resize(size_t(n));
    scratch.gym.resize(size_t(n));
    float* const w = scratch.w.data();
    // Kept: valid in the template and the start position at least 0.5 px
    // inside [0, W-1) x [0, H-1).
    const double lo = 0.5, hx = image.width - 1.5, hy = image.height - 1.5;
    int kept = 0;
    bool same = true;  // the template's own mask: its H applies
    for (int y = 0, i = 0; y < side; ++y) {
      for (int x = 0; x < side; ++x, ++i) {
        const bool v = tpl.valid.empty() || tpl.valid[size_t(i)];
        const Eigen::Vector2d q = p0 + A0 * (tpl.x0 + Eigen::Vector2d(x, y));
        const bool in = v && q.x() >= lo && q.y() >= lo && q.x() <= hx && q.y() <= hy;
        if (v && !in) same = false;
        w[i] = in ? 1.0f : 0.0f;
        scratch.gxm[size_t(i)] = in ? tpl.gx[size_t(i)] : 0.0f;
        scratch.gym[size_t(i)] = in ? tpl.gy[size_t(i)] : 0.0f;
        kept += in;
      }
    }
    if (kept < min_clip_fraction * n || kept < 16) return res;
    W = w;
    nv = double(kept);
    GX = scratch.gxm.data();
    GY = scratch.gym.data();
    if (!same) {
      H = HessianOf(tpl.x0, side, GX, GY);
      if (!InvertibleWithMargin(H)) return res;
    }
  }
  auto sample = [&](const Eigen::Matrix2d& A, const Eigen::Vector2d& p) {
    if (masked) {
      // Per pixel, the position clamped into the bilinear domain; the
      // left-out pixels read 0.
      const double xmax = image.width - 1 - 1e-3, ymax = image.height - 1 - 1e-3;
      for (int y = 0, i = 0; y < side; ++y) {
        for (int x = 0; x < side; ++x, ++i) {
          if (W[i] == 0) {
            S[i] = 0;
            continue;
          }
          const Eigen::Vector2d q = p + A * (tpl.x0 + Eigen::Vector2d(x, y));
          S[i] = Bilinear(image, std::clamp(q.x(), 0.0, xmax), std::clamp(q.y(), 0.0, ymax));
        }
      }
      return true;
    }
    if (!box_inside(A, p)) return false;
    const double rx = ext * (std::abs(A(0, 0)) + std::abs(A(0, 1)));
    const double ry = ext * (std::abs(A(1, 0)) + std::abs(A(1, 1)));
    // Positions relative to the integer corner of that box (coordinates >
    // 0: truncation is floor; float keeps them to ~1e-5 px).
    const int ox = int(p.x() - rx), oy = int(p.y() - ry);
    const Eigen::Vector2d c0 = p + A * tpl.x0 - Eigen::Vector2d(ox, oy);  // first sample
    const float a00 = float(A(0, 0)), a10 = float(A(1, 0));
    const float* base = image.data + size_t(oy) * size_t(image.width) + size_t(ox);
    const int w = image.width;
    float* out = S;
    int* const idx = scratch.idx.data();
    float* const fu = scratch.fu.data();
    float* const fv = scratch.fv.data();
    for (int y = 0; y < side; ++y, out += side) {
      const float qx = float(c0.x() + A(0, 1) * double(y));
      const float qy = float(c0.y() + A(1, 1) * double(y));
      // Coordinates first (vectorisable), then the four taps.
      for (int x = 0; x < side; ++x) {
        const float u = qx + a00 * float(x), v = qy + a10 * float(x);
        const int iu = int(u), iv = int(v);
        fu[x] = u - float(iu);
        fv[x] = v - float(iv);
        idx[x] = iv * w + iu;
      }
      for (int x = 0; x < side; ++x) {
        const float* q = base + idx[x];
        const float top = q[0] + fu[x] * (q[1] - q[0]);
        const float bot = q[w] + fu[x] * (q[w + 1] - q[w]);
        out[x] = top + fv[x] * (bot - top);
      }
    }
    return true;
  };
  if (!sample(res.A, res.p)) return res;
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(H);
  // The template centred on its mean over the kept pixels (constant over
  // the iterations; zero on the left-out ones); the gain fit on centred
  // values keeps float sums exact enough.
  const double mt =
      (W ? Sum8(n, [&](int i) { return W[i] * T[i]; }) : Sum8(n, [&](int i) { return T[i]; })) /
      nv;
  for (int i = 0; i < n; ++i) Tc[i] = float(T[i] - mt);
  if (W) {
    for (int i = 0; i < n; ++i) Tc[i] *= W[i];
  }
  const double vt = Sum8(n, [&](int i) { return Tc[i] * Tc[i]; });
  double a = 1, b = 0, mi = 0, cov = 0;
  auto fit_gain = [&]() {
    // The left-out samples are 0: the plain sum is the kept pixels' sum.
    mi = Sum8(n, [&](int i) { return S[i]; }) / nv;
    const float m = float(mi);
    cov = Sum8(n, [&](int i) { return Tc[i] * (S[i] - m); });
    a = vt > 1e-12 ? cov / vt : 1.0;
    b = mi - a * mt;
    return std::abs(a) > 1e-6;
  };
  // The steepest-descent images J_i = [gx dx, gx dy, gy dx, gy dy, gx, gy]_i
  // (constant: inverse compositional; zero on the left-out pixels).
  scratch.sd.resize(4 * size_t(n));
  float* const sd = scratch.sd.data();
  for (int y = 0, i = 0; y < side; ++y) {
    const float dy = float(tpl.x0.y() + y);
    for (int x = 0; x < side; ++x, ++i) {
      const float dx = float(tpl.x0.x() + x);
      sd[i] = GX[i] * dx;
      sd[n + i] = GX[i] * dy;
      sd[2 * n + i] = GY[i] * dx;
      sd[3 * n + i] = GY[i] * dy;
    }
  }
  float* const R = scratch.r.data();
  for (int it = 0; it < max_iterations; ++it) {
    if (!fit_gain()) return res;
    // r_i = (I(W(d_i)) - b) / a - T_i; g = sum_i J_i r_i.
    const float inv_a = float(1.0 / a), fb = float(b);
    for (int i = 0; i < n; ++i) R[i] = (S[i] - fb) * inv_a - T[i];
    Eigen::Matrix<double, 6, 1> g;
    for (int k = 0; k < 4; ++k) {
      const float* J = sd + size_t(k) * size_t(n);
      g(k) = Sum8(n, [&](int i) { return J[i] * R[i]; });
    }
    g(4) = Sum8(n, [&](int i) { return GX[i] * R[i]; });
    g(5) = Sum8(n, [&](int i) { return GY[i] * R[i]; });
    const Eigen::Matrix<double, 6, 1> dq = ldlt.solve(g);
    if (!dq.allFinite()) return res;
    Eigen::Matrix2d dA;
    dA << 1 + dq(0), dq(1), dq(2), 1 + dq(3);
    if (!(std::abs(dA.determinant()) > 1e-6)) return res;
    const Eigen::Matrix2d A_new = res.A * dA.inverse();
    const Eigen::Vector2d p_new = res.p - A_new * dq.tail<2>();
    // Largest move of a template pixel in this step.
    const double move = (p_new - res.p).norm() + ext * (A_new - res.A).norm();
    res.A = A_new;
    res.p = p_new;
    res.iterations = it + 1;
    double s_max = 0, s_min = 0;
    SingularValues2(res.A, &s_max, &s_min);
    if (!(s_min > 0.5 && s_max < 2.0)) return res;
    if (!sample(res.A, res.p)) return res;
    if (move < eps_px) break;
  }
  fit_gain();
  // Zero-mean normalised correlation at the final warp (kept pixels).
  const float m = float(mi);
  const double vi = W ? Sum8(n, [&](int i) { return W[i] * (S[i] - m) * (S[i] - m); })
                      : Sum8(n, [&](int i) { return (S[i] - m) * (S[i] - m); });
  res.ncc = (vt > 0 && vi > 0) ? cov / std::sqrt(vt * vi) : 0.0;
  res.template_var = vt / nv;
  res.sample_var = vi / nv;
  res.gain = a;
  res.bias = b;
  res.ok = true;
  return res;
}

}  // namespace pt::tracker
