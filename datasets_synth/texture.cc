#include "datasets_synth/texture.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pt::synth {
namespace {

// Uniform in [0, 1) from 24 bits of h starting at bit `shift`.
inline double Bits01(uint64_t h, int shift) { return double((h >> shift) & 0xffffff) * 0x1.0p-24; }

// Uniform in [0, 1) from 16 bits of h starting at bit `shift`.
inline double Bits16(uint64_t h, int shift) { return double((h >> shift) & 0xffff) * 0x1.0p-16; }

// 3 t^2 - 2 t^3 on t clamped to [0, 1].
inline double Smoothstep01(double t) {
  t = std::min(1.0, std::max(0.0, t));
  return t * t * (3.0 - 2.0 * t);
}

// Fade of a feature of size q (in filter widths): 0 below 0.5, 1 above 1.
inline double Fade(double q) { return Smoothstep01(2.0 * q - 1.0); }

// Box-filter coverage across a straight edge, t = signed distance / w
// (negative inside). w = 0 (t = +-inf, or NaN at the edge itself) is a step.
inline double Coverage(double sd, double w) {
  if (!(w > 0.0)) return sd < 0.0 ? 1.0 : (sd > 0.0 ? 0.0 : 0.5);
  return std::min(1.0, std::max(0.0, 0.5 - sd / w));
}

// One splitmix64 finaliser over the key and the cell indices (each index
// spread by its own odd multiplier first).
inline uint64_t CellHash(uint64_t key, int64_t i, int64_t j) {
  return Mix64(key ^ (uint64_t(i) * 0x9e3779b97f4a7c15ULL) ^
               (uint64_t(j) * 0xc2b2ae3d27d4eb4fULL + 0x165667b19e3779f9ULL));
}

// Perlin gradient noise on the unit grid, values in about [-1, 1]: corner
// gradients are one of 8 unit directions, quintic interpolation.
inline double CornerGradient(uint64_t key, int64_t i, int64_t j, double dx, double dy) {
  static const double kGx[8] = {1,
                                -1,
                                0,
                                0,
                                0.70710678118654752,
                                -0.70710678118654752,
                                0.70710678118654752,
                                -0.70710678118654752};
  static const double kGy[8] = {0,
                                0,
                                1,
                                -1,
                                0.70710678118654752,
                                0.70710678118654752,
                                -0.70710678118654752,
                                -0.70710678118654752};
  const int g = int(CellHash(key, i, j) >> 61);
  return kGx[g] * dx + kGy[g] * dy;
}

inline double GradientNoise(uint64_t key, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const int64_t i = int64_t(fx), j = int64_t(fy);
  const double dx = x - fx, dy = y - fy;
  const double n00 = CornerGradient(key, i, j, dx, dy);
  const double n10 = CornerGradient(key, i + 1, j, dx - 1, dy);
  const double n01 = CornerGradient(key, i, j + 1, dx, dy - 1);
  const double n11 = CornerGradient(key, i + 1, j + 1, dx - 1, dy - 1);
  const double sx = dx * dx * dx * (dx * (dx * 6 - 15) + 10);
  const double sy = dy * dy * dy * (dy * (dy * 6 - 15) + 10);
  const double a = n00 + sx * (n10 - n00), b = n01 + sx * (n11 - n01);
  return 1.41421356237309505 * (a + sy * (b - a));
}

// Box-filtered square wave of half-period s (+1 on [0, s), -1 on [s, 2 s)),
// filter width w: (T(x + w/2) - T(x - w/2)) / w with T the wave's integral.
inline double FilteredSquareWave(double x, double s, double w) {
  if (!(w > 1e-9 * s)) {
    const double f = x / (2 * s) - std::floor(x / (2 * s));
    return f < 0.5 ? 1.0 : -1.0;
  }
  auto integral = [s](double t) {
    const double f = t / (2 * s) - std::floor(t / (2 * s));
    return 2 * s * (f < 0.5 ? f : 1.0 - f);
  };
  return (integral(x + 0.5 * w) - integral(x - 0.5 * w)) / w;
}

}  // namespace

Texture::Texture(const TextureSpec& spec, uint64_t seed, int texture_id) : spec_(spec) {
  if (spec.kind != TextureKind::kProcedural) return;
  if (!(spec.coarse_scale_m > 0) || !(spec.fine_scale_m > 0) ||
      spec.fine_scale_m > spec.coarse_scale_m) {
    throw std::invalid_argument("Texture: need 0 < fine_scale_m <= coarse_scale_m");
  }
  const int n = 1 + int(std::ceil(std::log2(spec.coarse_scale_m / spec.fine_scale_m) - 1e-9));
  const uint64_t base = Mix64(seed ^ Mix64(uint64_t(texture_id) + 0x5851f42d4c957f2dULL));
  for (int k = 0; k < n; ++k) {
    Octave o;
    o.key = Mix64(base + uint64_t(k) * 0x9e3779b97f4a7c15ULL);
    o.scale = spec.coarse_scale_m * std::ldexp(1.0, -k);
    o.inv_scale = 1.0 / o.scale;
    const uint64_t h = Mix64(o.key ^ 0xa0761d6478bd642fULL);
    // A random grid direction without trigonometry: a normalised point of
    // the square [-1, 1]^2 (rejecting the near-zero corner case).
    double a = 2 * Bits01(h, 0) - 1, b = 2 * Bits01(h, 24) - 1;
    const double norm = std::hypot(a, b);
    if (norm < 1e-3) a = 1, b = 0;
    o.cs = norm < 1e-3 ? 1.0 : a / norm;
    o.sn = norm < 1e-3 ? 0.0 : b / norm;
    const uint64_t h2 = Mix64(h);
    o.off_u = 1000.0 * Bits01(h2, 0);
    o.off_v = 1000.0 * Bits01(h2, 24);
    octaves_.push_back(o);
  }
}

double Texture::Evaluate(double u, double v, double w) const {
  switch (spec_.kind) {
    case TextureKind::kFlat:
      return spec_.mean;
    case TextureKind::kDot: {
      const double sd = std::hypot(u - spec_.dot_u, v - spec_.dot_v) - spec_.dot_radius_m;
      return spec_.background + (spec_.foreground - spec_.background) * Coverage(sd, w);
    }
    case TextureKind::kChecker: {
      const double s = spec_.checker_m;
      const double p =
          FilteredSquareWave(u - spec_.dot_u, s, w) * FilteredSquareWave(v - spec_.dot_v, s, w);
      return 0.5 * (spec_.background + spec_.foreground) +
             0.5 * (spec_.background - spec_.foreground) * p;
    }
    case TextureKind::kProcedural:
      break;
  }
  return EvaluateProcedural(u, v, w);
}

double Texture::EvaluateProcedural(double u, double v, double w) const {
  double value = spec_.mean;
  for (const Octave& o : octaves_) {
    // Finer octaves are faded out entirely: the noise below s = 2 w, the
    // largest shapes (rho = 0.2 s) below rho = w / 2.
    if (o.scale < 2.0 * w) break;
    const double gu = (o.cs * u + o.sn * v) * o.inv_scale + o.off_u;
    const double gv = (-o.sn * u + o.cs * v) * o.inv_scale + o.off_v;
    const double wc = w * o.inv_scale;  // filter width in cells
    // Gradient noise of wavelength s: full for s >= 4 w, none for s <= 2 w.
    const double noise_fade = Fade(0.25 / std::max(wc, 1e-30));
    if (noise_fade > 0.0 && spec_.noise_amp != 0.0) {
      value += spec_.noise_amp * noise_fade * GradientNoise(o.key, gu, gv);
    }
    // The cell's shape.
    const double fi = std::floor(gu), fj = std::floor(gv);
    const uint64_t h = CellHash(o.key ^ 0x3c6ef372fe94f82aULL, int64_t(fi), int64_t(fj));
    // Bits of h: [0, 16) presence, [16, 32) size, [32, 48) contrast,
    // [48, 56) and [56, 62) square orientation, [62, 64) disc (0) or square.
    if (Bits16(h, 0) >= spec_.shape_density) continue;
    // Circumradius rho in [0.08, 0.2] cells, centre offset within
    // +-(0.5 - 2.5 rho): with the fade below (wc <= 2 rho) the prefiltered
    // edge stays inside the cell, so cells never cut a shape.
    const double rho = 0.08 + 0.12 * Bits16(h, 16);
    const double fade = Fade(rho / std::max(wc, 1e-30));
    if (fade <= 0.0) continue;
    const uint64_t h2 = Mix64(h);
    const double room = std::max(0.0, 0.5 - 2.5 * rho);
    const double px = gu - fi - (0.5 + room * (2 * Bits01(h2, 0) - 1));
    const double py = gv - fj - (0.5 + room * (2 * Bits01(h2, 24) - 1));
    const double contrast = spec_.shape_amp * (2 * Bits16(h, 32) - 1);
    double sd;
    if ((h >> 62) == 0) {
      sd = std::sqrt(px * px + py * py) - rho;  // disc (a quarter of the shapes)
    } else {
      // Rotated square of half side rho / sqrt(2); max-norm distance.
      double a = double((h >> 48) & 0xff) / 127.5 - 1, b = double((h >> 56) & 0x3f) / 31.5 - 1;
      const double n = std::sqrt(a * a + b * b);
      if (n < 1e-3) a = 1, b = 0;
      const double inv = n < 1e-3 ? 1.0 : 1.0 / n;
      const double qx = (a * px + b * py) * inv, qy = (-b * px + a * py) * inv;
      sd = std::max(std::fabs(qx), std::fabs(qy)) - rho * 0.70710678118654752;
    }
    value += contrast * fade * Coverage(sd, wc);
  }
  return std::min(1.0, std::max(0.0, value));
}

double ApplyMark(const Mark& m, double u, double v, double w, double base) {
  const double du = u - m.u, dv = v - m.v;
  const double rad = std::sqrt(du * du + dv * dv);
  if (rad - m.radius_m >= 0.5 * w) return base;  // outside the prefiltered disc
  const double fade = w > 0.0 ? Fade(0.5 * m.radius_m / w) : 1.0;
  if (fade <= 0.0) return base;
  const double qx = m.cs * du + m.sn * dv, qy = -m.sn * du + m.cs * dv;
  auto sign = [w](double q) {
    if (!(w > 0.0)) return q > 0.0 ? 1.0 : (q < 0.0 ? -1.0 : 0.0);
    return std::min(1.0, std::max(-1.0, 2.0 * q / w));
  };
  const double inner = 0.5 * (m.dark + m.light) + 0.5 * (m.light - m.dark) * sign(qx) * sign(qy);
  return base + fade * Coverage(rad - m.radius_m, w) * (inner - base);
}

void TextureBank::Set(int id, const TextureSpec& spec) {
  if (id < 0) throw std::invalid_argument("TextureBank::Set: negative texture id");
  specs_[id] = spec;
  if (size_t(id) < textures_.size()) textures_[size_t(id)] = Texture(spec, seed_, id);
}

void TextureBank::Prepare(int max_id) {
  int top = max_id;
  if (!specs_.empty()) top = std::max(top, specs_.rbegin()->first);
  for (int id = int(textures_.size()); id <= top; ++id) {
    const auto it = specs_.find(id);
    textures_.emplace_back(it != specs_.end() ? it->second : TextureSpec(), seed_, id);
  }
}

const Texture& TextureBank::Get(int id) const {
  if (id < 0 || size_t(id) >= textures_.size()) {
    throw std::out_of_range("TextureBank::Get: texture id " + std::to_string(id) + " not prepared");
  }
  return textures_[size_t(id)];
}

}  // namespace pt::synth
