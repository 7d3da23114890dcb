// Seeded random numbers for the synthetic-shot generator.
//
// Every random choice of the generator draws from a std::mt19937_64 passed
// explicitly (never a global). The distributions are written out here rather
// than taken from <random> (whose std::normal_distribution and
// std::uniform_real_distribution are implementation-defined), so that one
// seed gives the same bytes with any standard library.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <random>

namespace pt::synth {

using Rng = std::mt19937_64;

// Uniform in [0, 1): the top 53 bits of one draw.
inline double Uniform01(Rng& rng) { return double(rng() >> 11) * 0x1.0p-53; }

// Uniform in [lo, hi).
inline double Uniform(Rng& rng, double lo, double hi) { return lo + (hi - lo) * Uniform01(rng); }

// Uniform integer in [0, n), n >= 1 (rejection sampling, no modulo bias).
inline uint64_t UniformInt(Rng& rng, uint64_t n) {
  const uint64_t limit = UINT64_MAX - UINT64_MAX % n;
  uint64_t x;
  do {
    x = rng();
  } while (x >= limit);
  return x % n;
}

// Standard normal, Box-Muller (both draws used once each: no cached state, so
// the stream position only depends on the number of calls).
inline double Gaussian(Rng& rng) {
  double u1 = Uniform01(rng);
  while (u1 <= 0.0) u1 = Uniform01(rng);
  const double u2 = Uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

// Three independent N(0, sigma^2).
inline Eigen::Vector3d Gaussian3(Rng& rng, double sigma) {
  const double x = Gaussian(rng), y = Gaussian(rng), z = Gaussian(rng);
  return sigma * Eigen::Vector3d(x, y, z);
}

// A child generator for one component, seeded from its parent: adding draws
// to one component never shifts the random numbers of another.
inline Rng ChildRng(Rng& parent) { return Rng(parent()); }

}  // namespace pt::synth
