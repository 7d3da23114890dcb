// Inertial stream simulation: what the lens's sensors measure along a known
// body trajectory, sampled on their own drifting clocks, grouped into bursts
// and delivered by the camera's Kdi polls (seed sections 2.1, 3.1, 4, 5;
// ERRATA; FORMATS.md "kdi.bin").
//
// Clocks. The accelerometer and the gyro each run on an independent clock of
// nominal rate r0 (238 Hz) whose rate varies slowly:
//   r(t) = r0 (1 + sum_i a_i sin(2 pi f_i t + phi_i)),  sum_i |a_i| = variation
// Sample n is taken when the clock's phase
//   P(t) = P0 + r0 (t + sum_i a_i (cos phi_i - cos(2 pi f_i t + phi_i)) / (2 pi f_i))
// reaches n (P0 random in [0, 1)). Samples 8b .. 8b+7 form burst b; its
// timestamp is the time of its last sample.
//
// Measurements (per sensor, per sample n at time t_n):
//   accelerometer: f_B = R_W_B^T (a_W - g) + b_a(t_n) + n_a,  m/s^2
//   gyro:          omega_B + b_g(t_n) + n_g,                    rad/s
//   white noise n ~ N(0, (density^2 rate) I), rate = the nominal rate;
//   bias random walk b(t_n) = b(t_{n-1}) + rw sqrt(t_n - t_{n-1}) N(0, I),
//   b(first sample) ~ N(0, sigma0^2 I) (turn-on bias).
//   magnetometer (one sample per poll, at the poll time):
//     R_W_B^T F_W + N(0, sigma^2 I), T.
// Raw values: the inverse of the K61 calibration (k61_synth.h), rounded and
// clipped to int16.
//
// Polls. Poll k (k = 0 .. N-1) is received at t_k = k T_poll on the lens
// clock, T_poll = (1 / fps) (1 + drift_ppm 1e-6) (the lens clock runs at
// its own rate against the camera's frame clock); time zero is the first
// poll. Poll k delivers every burst completed in (t_{k-1}, t_k], with
// t_{-1} = -T_poll (so the first poll carries bursts completed before it:
// their samples have negative times). Within a response, bursts are in
// time order (both sensors merged). Ticks: (round(t 150000) + tick0) mod
// 65536. Sequence numbers seq0 + k (mod 256); frame numbers first_frame + k.
// A dropped poll writes no record; its bursts are lost (poll = -1 in truth),
// or, with PollSchedule::dropped_bursts_carry_over, delivered by the next kept poll.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "datasets_synth/k61_synth.h"
#include "datasets_synth/random.h"
#include "datasets_synth/trajectory.h"

namespace pt::synth {

constexpr double kTickHz = 150000.0;
constexpr int kSamplesPerBurst = 8;
enum SensorId { kAccelSensor = 0, kGyroSensor = 1 };

// A sample clock of slowly varying rate (see the file comment).
class DriftingClock {
 public:
  struct Term {
    double amplitude, freq_hz, phase_rad;  // a_i, f_i, phi_i
  };
  DriftingClock() = default;  // 238 Hz, constant rate, P0 = 0
  DriftingClock(double nominal_hz, std::vector<Term> terms, double phase0);
  // Random terms: n_terms sinusoids with frequencies uniform in
  // [min_freq_hz, max_freq_hz], phases uniform, signed amplitudes summing in
  // absolute value to `variation`; P0 uniform in [0, 1).
  static DriftingClock Random(double nominal_hz, double variation, int n_terms, double min_freq_hz,
                              double max_freq_hz, Rng& rng);

  double Rate(double t) const;   // r(t), Hz
  double Phase(double t) const;  // P(t), samples
  // The time t with P(t) = phase (Newton on the monotone P; |variation| < 1).
  double TimeOfPhase(double phase) const;

  double nominal_hz() const { return nominal_hz_; }
  double phase0() const { return phase0_; }
  const std::vector<Term>& terms() const { return terms_; }

 private:
  double nominal_hz_ = 238.0;
  std::vector<Term> terms_;
  double phase0_ = 0.0;
};

struct ImuSimOptions {
  double rate_nominal_hz = 238.0;     // accelerometer and gyro, Hz
  double rate_variation = 0.03;       // largest relative rate deviation
  int rate_terms = 2;                 // sinusoids in the rate variation
  double rate_min_freq_hz = 0.02;     // slowest rate variation, Hz
  double rate_max_freq_hz = 0.15;     // fastest rate variation, Hz
  double accel_noise_density = 2e-3;  // m/s^2 / sqrt(Hz)
  double gyro_noise_density = 2e-4;   // rad/s / sqrt(Hz)
  double accel_bias_rw = 2e-4;        // m/s^3 / sqrt(Hz)
  double gyro_bias_rw = 2e-5;         // rad/s^2 / sqrt(Hz)
  double accel_bias0_sigma = 0.02;    // m/s^2, turn-on bias per axis
  double gyro_bias0_sigma = 0.002;    // rad/s
  double mag_noise_sigma = 1e-7;      // T per sample
  // Earth field in W: ~48 uT, inclination 66 deg (down), declination random.
  double mag_field_T = 4.8e-5;
  double mag_inclination_deg = 66.0;
  // Slowly wandering, temperature-like biases (`--imu-bias-wander`; default
  // off: amplitudes 0). Per sensor and axis, on top of the random walk:
  //   w(t) = A_k sin(2 pi t / P_k + phi_k),  P_k uniform in [wander_min_period_s,
  //   wander_max_period_s], phi_k uniform, A_k = amplitude (signed at random),
  // the drift of a lens warming up by a few degrees over minutes. A choice made
  // here (amplitudes as the default turn-on sigmas), not a datasheet value.
  double accel_bias_wander = 0.0;  // m/s^2
  double gyro_bias_wander = 0.0;   // rad/s
  double wander_min_period_s = 60.0, wander_max_period_s = 240.0;
  static constexpr double kWanderAccel = 0.02, kWanderGyro = 0.002;
  void UseBiasWander() {
    accel_bias_wander = kWanderAccel;
    gyro_bias_wander = kWanderGyro;
  }
  bool Check() const;
  // Multiplies the white-noise densities and the bias random walks by k
  // (`pupiltrack synth --imu-noise-scale K`; turn-on biases unchanged).
  void ScaleNoise(double k) {
    accel_noise_density *= k;
    gyro_noise_density *= k;
    accel_bias_rw *= k;
    gyro_bias_rw *= k;
  }
  // Turn-on biases at consumer-MEMS level (`pupiltrack synth
  // --consumer-turn-on-bias`; default off): N(0, 0.1^2) m/s^2 and
  // N(0, 0.05^2) rad/s per axis, i.e. up to ~0.2 m/s^2 and ~0.1 rad/s at 2
  // sigma (issue 13's levels). Source: the real EuRoC V1_02 recording's IMU
  // (ADIS16448) carries ground-truth biases of 0.076 rad/s (gyro z) and
  // 0.10 m/s^2 (accel y) (../shared/reference/data/vi/
  // euroc_V1_02_medium_40s_kimera/gt0/data.csv), 38x and 5x the default
  // sigmas above; consumer parts are not better than that part.
  static constexpr double kConsumerAccelBias0Sigma = 0.1;   // m/s^2
  static constexpr double kConsumerGyroBias0Sigma = 0.05;   // rad/s
  void UseConsumerTurnOnBiases() {
    accel_bias0_sigma = kConsumerAccelBias0Sigma;
    gyro_bias0_sigma = kConsumerGyroBias0Sigma;
  }
  // Per-sample white-noise sigma = density sqrt(rate).
  double AccelSigma() const;
  double GyroSigma() const;
};

// One accelerometer or gyro sample.
struct SimSample {
  double t = 0;                       // true sample time, s (lens clock)
  Eigen::Vector3d ideal, bias, meas;  // noise-free, bias, ideal + bias + noise
  std::array<int16_t, 3> raw{};       // ADC value written to kdi.bin
  int poll = -1;                      // poll index that delivers it, -1 never
};

struct SimBurst {
  int sensor = 0;      // SensorId
  size_t first = 0;    // index of its first sample in the sensor's vector
  double t_last = 0;   // time of its last sample, s
  uint16_t ticks = 0;  // timestamp written
  int poll = -1;       // delivering poll, -1 never
};

struct SimPoll {
  int index = 0;  // 0-based
  uint32_t frame = 0;
  uint8_t seq = 0;
  double t = 0;  // receive time on the lens clock, s
  uint16_t ticks = 0;
  bool dropped = false;
  Eigen::Vector3d mag_ideal, mag_meas;
  std::array<int16_t, 3> mag_raw{};
  std::vector<size_t> bursts;  // indices into ImuSimulation::bursts, time order
};

struct SensorSimStats {
  int n_clipped = 0;            // clipped axis values
  int n_delivered = 0;          // samples delivered by a (kept) poll
  int polls_without_burst = 0;  // kept polls with no burst of this sensor
  double newest_age_max_s = 0;  // largest age of the newest burst in a poll
  Eigen::Vector3d bias_initial = Eigen::Vector3d::Zero(), bias_final = Eigen::Vector3d::Zero();
};

struct ImuSimulation {
  std::array<DriftingClock, 2> clocks;            // accel, gyro
  // Bias wander terms per sensor and axis (empty when off): {A, P, phi}.
  std::array<std::vector<std::array<double, 3>>, 2> wander;
  std::array<std::vector<SimSample>, 2> samples;  // per sensor, time order
  std::vector<SimBurst> bursts;                   // all bursts, ordered by t_last
  std::vector<SimPoll> polls;
  std::array<SensorSimStats, 2> stats;
  int mag_clipped = 0;
  Eigen::Vector3d mag_field_W = Eigen::Vector3d::Zero();
};

// Measured samples taken from elsewhere instead of simulated: a real
// recording resampled onto the lens's clocks (replay.h). With a source,
// SimulateImu sets, per sample n of sensor s at its true time t_n,
//   meas = Measured(s, t_n)   (written to kdi.bin through the K61 inverse),
//   bias = Bias(s, t_n)       (what the source knows of the bias in meas),
//   ideal = IdealImuAt(trajectory) as without a source,
// and adds no noise and no bias of its own (the clocks and the magnetometer
// draw from their own child generators, so they are those of the same seed
// without a source). Units as SimSample: m/s^2 (accel), rad/s (gyro), in B.
class ImuMeasurementSource {
 public:
  virtual ~ImuMeasurementSource() = default;
  virtual Eigen::Vector3d Measured(int sensor, double t) const = 0;
  virtual Eigen::Vector3d Bias(int sensor, double t) const = 0;
};

// The shot's poll schedule.
struct PollSchedule {
  int n_polls = 0;
  double interval_s = 1.0 / 24.0;  // on the lens clock
  uint32_t first_frame = 1001;
  uint16_t tick0 = 0;
  uint8_t seq0 = 0;
  std::vector<int> dropped;  // poll indices whose record is not written
  // false: the bursts of a dropped poll are lost (its response was lost);
  // true: the lens keeps them and the next kept poll delivers them.
  bool dropped_bursts_carry_over = false;
};

// Ticks of a lens-clock time: (round(t 150000) + tick0) mod 65536.
uint16_t TimeToTicks(double t, uint16_t tick0);

// Simulates the inertial stream. `k61` must be the float32-rounded
// calibration (the one written). Precondition (throws std::invalid_argument):
// options.Check() and n_polls >= 1. Gyro inversion failure throws
// std::runtime_error (it cannot happen for finite rates).
// `progress` (optional) receives the fraction done, every few thousand samples.
// `measured` (optional): the measurements come from it (ImuMeasurementSource)
// instead of ideal + bias + noise; bias_initial / bias_final are its biases at
// the first and last sample.
ImuSimulation SimulateImu(const BodyTrajectory& trajectory, const PollSchedule& schedule,
                          const ImuSimOptions& options, const SynthK61& k61, Rng& rng,
                          const std::function<void(double)>& progress = {},
                          const ImuMeasurementSource* measured = nullptr);

}  // namespace pt::synth
