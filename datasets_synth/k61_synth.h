// A synthetic K61 inertial calibration and its inverse (physical units ->
// raw ADC integers), for writing lens_k61.bin and the raw samples of kdi.bin.
//
// Forward model (seed section 4), raw ADC values in, body frame B out:
//   a     = M_acc  [r; 1]                  m/s^2      (3x4)
//   omega = M_gyro [g; g.^2; 1]            rad/s      (3x7)
//   b     = M_mag  [m; 1]                  T          (3x4)
// File layout (seed 3.2, ERRATA): 45 float32, M_acc, M_gyro, M_mag, each
// column-major.
//
// This is the generator's OWN implementation (DESIGN.md: datasets_synth never
// uses imu/ to define the truth it writes). The inverse of the accelerometer
// and magnetometer is linear; the gyro's squared terms need an iteration:
// Newton on F(g) = A g + S g.^2 + o - omega, with J = A + 2 S diag(g),
// started at g0 = A^-1 (omega - o). Raw values are then rounded to the
// nearest integer and clipped to int16.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cstdint>
#include <vector>

#include "datasets_synth/random.h"

namespace pt::synth {

// seed 4, accelerometer / magnetometer (same form): M [raw; 1].
template <class T>
Eigen::Matrix<T, 3, 1> K61Linear(const Eigen::Matrix<T, 3, 4>& M,
                                 const Eigen::Matrix<T, 3, 1>& raw) {
  return M.template leftCols<3>() * raw + M.col(3);
}

// seed 4, gyro: M [g; g.^2; 1], rad/s.
template <class T>
Eigen::Matrix<T, 3, 1> K61Gyro(const Eigen::Matrix<T, 3, 7>& M, const Eigen::Matrix<T, 3, 1>& g) {
  return M.template leftCols<3>() * g + M.template middleCols<3>(3) * g.cwiseProduct(g) + M.col(6);
}

struct SynthK61 {
  Eigen::Matrix<double, 3, 4> acc = Eigen::Matrix<double, 3, 4>::Zero();
  Eigen::Matrix<double, 3, 7> gyro = Eigen::Matrix<double, 3, 7>::Zero();
  Eigen::Matrix<double, 3, 4> mag = Eigen::Matrix<double, 3, 4>::Zero();

  // The 45 values in file order (float32).
  std::vector<float> ToFloats() const;
  // The calibration a reader of lens_k61.bin sees (every value rounded to
  // float32). The generator inverts THIS one, so that decoding the written
  // raw values reproduces the measurement within ADC rounding.
  SynthK61 RoundedToFloat32() const;
};

// How the synthetic calibration is drawn. Defaults: an S7/i-like lens,
// accelerometer +-4 g in int16 (1.2e-3 m/s^2 per LSB), gyro 3.1e-4 rad/s per
// LSB (+-10 rad/s), magnetometer 1.4e-8 T per LSB.
struct K61SynthOptions {
  double accel_scale = 1.2e-3;       // m/s^2 per LSB
  double gyro_scale = 3.1e-4;        // rad/s per LSB
  double mag_scale = 1.4e-8;         // T per LSB
  double scale_sigma_rel = 0.01;     // per-axis scale spread (relative)
  double cross_sigma_rel = 0.005;    // off-diagonal terms, relative to the scale
  double accel_offset_sigma = 0.03;  // m/s^2
  double gyro_offset_sigma = 0.005;  // rad/s
  double gyro_square_sigma = 1e-11;  // rad/s per LSB^2
  double mag_offset_sigma = 5e-6;    // T
  bool Check() const;
};

// Draws a calibration; the magnetometer axes get random signs (a sensor
// mounted flipped), the others positive scales.
SynthK61 MakeSyntheticK61(const K61SynthOptions& options, Rng& rng);

// Real-valued raw inputs that the forward model maps to the value given.
Eigen::Vector3d InvertAccel(const SynthK61& k61, const Eigen::Vector3d& accel);
Eigen::Vector3d InvertMag(const SynthK61& k61, const Eigen::Vector3d& field);
// Newton iteration; returns false if it did not converge to 1e-9 LSB within
// 50 iterations (then *raw holds the last iterate).
bool InvertGyro(const SynthK61& k61, const Eigen::Vector3d& omega, Eigen::Vector3d* raw,
                int* iterations = nullptr);

// Rounds to the nearest integer and clips to [-32768, 32767]; counts the
// clipped axes in *clipped (if given).
std::array<int16_t, 3> QuantizeRaw(const Eigen::Vector3d& raw, int* clipped = nullptr);

}  // namespace pt::synth
