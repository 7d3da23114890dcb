// Procedural surface textures for the synthetic plate renderer (render.h).
//
// A texture is a reflectance R(u, v) in [0, 1] over a surface parametrised by
// (u, v) in METRES (datasets_synth/scene.h), evaluated with a filter width w
// (metres): the side of the pixel footprint on the surface. Every feature
// finer than the footprint is faded out (band-limited, a cheap mip-map), so a
// rendered image has no aliasing and every visible feature is a well-defined
// blob or corner a few pixels across, at any distance.
//
// Procedural texture (TextureKind::kProcedural), deterministic from (seed,
// texture id); octaves k = 0..n-1 of cell size s_k = coarse_scale 2^-k down
// to fine_scale, each on its own randomly rotated and shifted square grid:
//   R(u, v) = clamp(mean + sum_k [ noise_amp G_k(u, v) fade(s_k / (4 w))
//                                  + sum of the shapes of octave k ], 0, 1)
//   G_k: gradient (Perlin) noise of wavelength s_k, values in about [-1, 1];
//   shape: with probability `shape_density` a cell holds one disc (1/4) or
//     one rotated square (3/4: corners) of circumradius rho in [0.08, 0.2]
//     s_k, centred within +-(0.5 - 2.5 rho) s_k of the cell centre (so its
//     prefiltered edge never crosses the cell), of signed contrast c uniform
//     in +-shape_amp; it adds c coverage(sd / w) fade(rho / w), sd = signed
//     distance to its edge (Euclidean for discs, max-norm for squares).
//   coverage(t) = clamp(0.5 - t, 0, 1): a box filter of width w across the
//     edge (the exact area fraction of a pixel-wide box on a straight edge),
//     symmetric, so a feature's centroid is not biased by the prefilter.
//   fade(q) = smoothstep of q between 0.5 and 1 (features whose size is below
//     the footprint average to their mean, zero, and are left out).
// Equal contrast per octave: the texture looks alike at every scale between
// fine_scale and coarse_scale (the "trackable at all distances" property).
//
// Test textures: kFlat (uniform reflectance), kDot (one disc on a uniform
// background, prefiltered like the shapes), kChecker (a checkerboard, edges
// prefiltered; corners for corner-location tests).
//
// Determinism: integer hashing (splitmix64) of (seed, id, octave, cell); no
// <random> distributions, no trigonometry in the evaluation.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

namespace pt::synth {

enum class TextureKind { kProcedural, kFlat, kDot, kChecker };

struct TextureSpec {
  TextureKind kind = TextureKind::kProcedural;
  // kProcedural.
  double mean = 0.45;            // mean reflectance
  double noise_amp = 0.05;       // gradient noise amplitude per octave
  double shape_amp = 0.32;       // largest shape contrast per octave
  double shape_density = 0.55;   // probability that a cell holds a shape
  double coarse_scale_m = 2.0;   // cell size of octave 0, m
  double fine_scale_m = 0.0015;  // smallest cell size, m
  // kFlat: `mean` everywhere. kDot: `background` with a disc of radius
  // dot_radius_m at (dot_u, dot_v) of reflectance `foreground`. kChecker:
  // squares of side checker_m, `background` and `foreground`, a corner at
  // (dot_u, dot_v).
  double background = 0.9, foreground = 0.1;
  double dot_u = 0, dot_v = 0, dot_radius_m = 0.01;
  double checker_m = 0.1;
};

// One texture, prepared for fast evaluation (thread-safe const access).
class Texture {
 public:
  Texture() = default;
  Texture(const TextureSpec& spec, uint64_t seed, int texture_id);

  // Reflectance in [0, 1] at (u, v) metres, filter width w metres (>= 0; 0:
  // no prefilter, exact point sample).
  double Evaluate(double u, double v, double w) const;

  const TextureSpec& spec() const { return spec_; }
  int octaves() const { return int(octaves_.size()); }

 private:
  struct Octave {
    double scale;         // cell size s_k, m
    double inv_scale;     // 1 / s_k
    double cs, sn;        // grid rotation (unit vector)
    double off_u, off_v;  // grid shift, cells
    uint64_t key;         // hash key of (seed, id, octave)
  };
  double EvaluateProcedural(double u, double v, double w) const;

  TextureSpec spec_;
  std::vector<Octave> octaves_;
};

// The textures of a scene by id: explicit specs where given, otherwise a
// procedural texture with the default TextureSpec seeded by (seed, id).
class TextureBank {
 public:
  explicit TextureBank(uint64_t seed = 1) : seed_(seed) {}
  uint64_t seed() const { return seed_; }
  // Sets (or replaces) the spec of one id. Precondition (throws): id >= 0.
  void Set(int id, const TextureSpec& spec);
  // Makes every id in [0, max_id] evaluable; call before concurrent Get().
  void Prepare(int max_id);
  // The texture of `id` (prepared). Precondition (throws std::out_of_range):
  // 0 <= id <= the largest prepared or set id.
  const Texture& Get(int id) const;

 private:
  uint64_t seed_;
  std::map<int, TextureSpec> specs_;
  std::vector<Texture> textures_;
};

// The mark drawn at a scene point (scene.h ScenePoint): an X-junction, a
// disc of radius `radius_m` centred at the point's (u, v), split into four
// quadrants alternately `dark` and `light` along the rotated axes (cs, sn).
// The junction (the saddle at the centre) maps to the point's projection
// exactly under any smooth lens mapping, and is a strong KLT corner.
// Prefiltered with the same box filter as the textures (the quadrant sign
// clamp(2 q / w, -1, 1) per axis, the disc edge by coverage); fades out for
// radius < 2 w, gone at radius <= w.
struct Mark {
  double u = 0, v = 0, radius_m = 0.01;
  double cs = 1, sn = 0;  // orientation, unit vector
  double dark = 0.08, light = 0.92;
};
// The reflectance at (u, v) with a mark over the surface's own `base`.
double ApplyMark(const Mark& mark, double u, double v, double w, double base);

// splitmix64 finaliser: the hash used by the textures and the sensor noise.
inline uint64_t Mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

}  // namespace pt::synth
