// Replay of a real visual-inertial recording (EuRoC MAV format) as a shot:
// the recording's own IMU samples, resampled onto the lens's two ~238 Hz
// clocks and written through the inverse K61 like a simulated stream
// (imu_sim.h, ImuMeasurementSource), and its ground-truth trajectory as the
// body motion T_W_B(t), with our own room scene, lens and exact tracks
// (scenario euroc_replay, scenarios.h). docs/datasets_synth.md "Replay".
//
// Files (EuRoC "ASL" csv, Burri et al., "The EuRoC micro aerial vehicle
// datasets", IJRR 2016; lines starting with '#' are comments):
//   imu0/data.csv: t [ns], w_RS_S xyz [rad/s], a_RS_S xyz [m/s^2]   (7 fields)
//   gt0/data.csv (state_groundtruth_estimate0): t [ns], p_RS_R xyz [m],
//     q_RS wxyz (rotation S -> R), v_RS_R xyz [m/s], b_w xyz [rad/s],
//     b_a xyz [m/s^2]                                                 (17 fields)
// Malformed input is an error naming the file, the 1-based line and the
// field ("imu0/data.csv: line 12, field 4 (a_x): 'x' is not a number").
//
// Frames. B (our body frame) IS the recording's IMU frame S: the samples are
// used as they are, and T_W_B = T_RS (no rotation, no lever arm). W is the
// recording's world R (z up, as ours). The lens sits on B as on every shot
// (T_B_C(focus), core/frames.h): the camera looks along B +z, which on the
// EuRoC MAV is horizontal-ish (~20 deg down), with B x (up at rest) across
// the image (the picture is rolled by ~105 deg against the horizon).
//
// Gravity. EuRoC's estimators (and its ground-truth biases) use |g| = 9.81
// m/s^2; our model uses 9.80665 (core/frames.h). The recording is NOT
// rescaled: a reader that assumes 9.80665 with the GT b_a sees an unmodelled
// specific force of 0.00335 m/s^2 along the world vertical (3.4e-4 g).
//
// Time. Lens-clock time t (zero at the first poll) maps to recording time
//   t_rec = t_zero + t   (ns, t_zero = ReplayWindow::t_zero_ns),
// i.e. the lens clock IS the recording's clock (the simulated -11 ppm drift
// is between the lens and the camera's frame clock, as in every shot).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/result.h"
#include "datasets_synth/imu_sim.h"
#include "datasets_synth/random.h"
#include "datasets_synth/trajectory.h"
#include "lie/so3.h"

namespace pt::synth {

// ---------------------------------------------------------------------------
// Reading the recording.

struct EurocImuData {
  std::string path;
  std::vector<int64_t> t_ns;                 // strictly increasing
  std::vector<Eigen::Vector3d> gyro, accel;  // rad/s, m/s^2, in S = B
  std::vector<int> line;                     // 1-based line of each row
};

struct EurocGroundTruth {
  std::string path;
  std::vector<int64_t> t_ns;  // strictly increasing
  std::vector<Eigen::Vector3d> p_W, v_W, b_w, b_a;
  std::vector<SO3d> R_W_B;  // from q wxyz (normalised; |q| must be within 1e-3 of 1)
  std::vector<int> line;
};

// Errors: unreadable file, a row with another field count, a field that is
// not a finite number, time stamps not strictly increasing, fewer than 2 rows,
// a quaternion of norm far from 1. Each names the file and line.
Result<EurocImuData> ReadEurocImuCsv(const std::string& path);
Result<EurocGroundTruth> ReadEurocGroundTruthCsv(const std::string& path);

// ---------------------------------------------------------------------------
// Interpolation models (each the exact derivative of the one before).

// Cubic Hermite on [0, 1] with end values y0, y1 and end slopes m0, m1 (per
// unit tau):
//   y(tau) = h00 y0 + h10 m0 + h01 y1 + h11 m1,
//   h00 = 2 tau^3 - 3 tau^2 + 1, h10 = tau^3 - 2 tau^2 + tau,
//   h01 = -2 tau^3 + 3 tau^2,    h11 = tau^3 - tau^2
// (e.g. Kochanek & Bartels 1984; de Boor, "A Practical Guide to Splines").
// Returns y, dy/dtau, d2y/dtau2.
template <class T, class V>
std::array<V, 3> CubicHermite(const V& y0, const V& m0, const V& y1, const V& m1, const T& tau) {
  const T t2 = tau * tau, t3 = t2 * tau;
  const V y = (T(2) * t3 - T(3) * t2 + T(1)) * y0 + (t3 - T(2) * t2 + tau) * m0 +
              (T(-2) * t3 + T(3) * t2) * y1 + (t3 - t2) * m1;
  const V d1 = (T(6) * t2 - T(6) * tau) * y0 + (T(3) * t2 - T(4) * tau + T(1)) * m0 +
               (T(-6) * t2 + T(6) * tau) * y1 + (T(3) * t2 - T(2) * tau) * m1;
  const V d2 = (T(12) * tau - T(6)) * y0 + (T(6) * tau - T(4)) * m0 + (T(-12) * tau + T(6)) * y1 +
               (T(6) * tau - T(2)) * m1;
  return {y, d1, d2};
}

// Rotation between two knots R_i, R_{i+1} (interval dt seconds) with body
// rates w_i, w_{i+1} at the knots (rad/s, in B):
//   R(tau) = R_i Exp(h(tau)),  h = CubicHermite(0, dt w_i, phi, dt J_r(phi)^-1 w_{i+1}),
//   phi = Log(R_i^T R_{i+1}),
// so R(0) = R_i, R(1) = R_{i+1} and, from d/dt Exp(h) = Exp(h) (J_r(h) h')^,
//   omega_B(tau) = J_r(h(tau)) h'(tau) / dt,
// which equals w_i at tau = 0 and w_{i+1} at tau = 1 (the rate is continuous
// across knots: C1 in rotation). J_r: lie/so3.h rightJacobian (Chirikjian;
// Forster et al. 2017 eq. 8). Templated so that a Jet in tau gives alpha_B.
template <class T>
Eigen::Matrix<T, 3, 1> HermiteRotationRate(const Eigen::Vector3d& phi, const Eigen::Vector3d& m0,
                                           const Eigen::Vector3d& m1, double dt, const T& tau,
                                           Eigen::Matrix<T, 3, 1>* h_out = nullptr) {
  using V = Eigen::Matrix<T, 3, 1>;
  const std::array<V, 3> h = CubicHermite<T, V>(V::Zero(), m0.cast<T>(), phi.cast<T>(),
                                                m1.cast<T>(), tau);
  if (h_out) *h_out = h[0];
  return SO3<T>::rightJacobian(h[0]) * h[1] / T(dt);
}

// The ground truth as a trajectory on the lens clock: positions by cubic
// Hermite through the GT positions with the GT velocities as slopes (C1;
// velocity continuous, acceleration linear within an interval), rotations by
// HermiteRotationRate with knot rates from the GT rotations themselves
// (central difference in the tangent space at R_i,
//   w_i = (Log(R_i^T R_{i+1}) - Log(R_i^T R_{i-1})) / (t_{i+1} - t_{i-1}),
// one-sided at the ends), biases linear in time. Exact at the GT rows.
// At() outside [first_s(), last_s()] throws std::out_of_range.
class GroundTruthTrajectory : public BodyTrajectory {
 public:
  GroundTruthTrajectory(std::shared_ptr<const EurocGroundTruth> gt, int64_t t_zero_ns);
  BodyState At(double t) const override;
  Eigen::Vector3d GyroBias(double t) const;
  Eigen::Vector3d AccelBias(double t) const;
  double first_s() const;
  double last_s() const;
  // Lens-clock time of GT row i, s.
  double RowTime(size_t i) const { return double(gt_->t_ns[i] - t_zero_ns_) * 1e-9; }
  const EurocGroundTruth& gt() const { return *gt_; }

 private:
  // Interval i with t_i <= t <= t_{i+1} and tau in [0, 1].
  size_t Interval(double t, double* tau) const;
  std::shared_ptr<const EurocGroundTruth> gt_;
  int64_t t_zero_ns_ = 0;
  std::vector<double> t_s_;              // row times on the lens clock, s
  std::vector<Eigen::Vector3d> rate_B_;  // knot body rates w_i
};

// The recording's IMU on the lens clock: each axis linearly interpolated
// between the two recorded samples around t_rec (the model our
// preintegration assumes between samples, imu/preintegration.h), biases from
// the ground truth (linear in time). Outside the recording: throws
// std::out_of_range.
class ReplayImuSource : public ImuMeasurementSource {
 public:
  ReplayImuSource(std::shared_ptr<const EurocImuData> imu,
                  std::shared_ptr<const GroundTruthTrajectory> truth, int64_t t_zero_ns);
  Eigen::Vector3d Measured(int sensor, double t) const override;
  Eigen::Vector3d Bias(int sensor, double t) const override;

 private:
  std::shared_ptr<const EurocImuData> imu_;
  std::shared_ptr<const GroundTruthTrajectory> truth_;
  std::vector<double> t_s_;  // sample times on the lens clock, s
};

// ---------------------------------------------------------------------------
// The cut: which part of the recording becomes the shot.

struct ReplayCut {
  std::string name;
  double start_s = 0;     // after the window origin (see ReplayWindow)
  double duration_s = 0;  // 0: as long as the recording allows
  std::string summary;
};
// full (whole flight, 0 s, all), static_start (0 s, 8 s: ~3.4 s at rest,
// then the take-off), mid_flight (10 s, 12.5 s: flying throughout).
const std::vector<ReplayCut>& ReplayCuts();
const ReplayCut* FindReplayCut(const std::string& name);

struct ReplayOptions {
  std::string imu_csv;  // empty: DefaultReplayDir() + "/imu0/data.csv"
  std::string gt_csv;   // empty: DefaultReplayDir() + "/gt0/data.csv"
  std::string cut = "full";
  double start_s = -1;     // < 0: the cut's
  double duration_s = -1;  // < 0: the cut's; --frames overrides both
  // Recording's gravity magnitude (documented in params.json; not applied).
  double recording_gravity_mps2 = 9.81;
  bool Check(std::string* why = nullptr) const;
};
// The shared recording (EuRoC V1_02_medium, 40 s excerpt):
// <shared>/reference/data/vi/euroc_V1_02_medium_40s_kimera, with <shared> the
// build's PT_SHARED_DIR.
std::string DefaultReplayDir();

// Lead-in kept before the shot's first poll: the first poll delivers bursts
// whose samples reach back one poll interval plus one burst (~76 ms at 24 fps).
constexpr double kReplayLeadInS = 0.15;

// The recording and the time window of the shot.
struct ReplayWindow {
  std::shared_ptr<const EurocImuData> imu;
  std::shared_ptr<const EurocGroundTruth> gt;
  std::string cut;  // name, or "custom"
  double start_s = 0, duration_s = 0;
  int64_t origin_ns = 0;  // max(first IMU, first GT) + kReplayLeadInS
  int64_t end_ns = 0;     // min(last IMU, last GT)
  int64_t t_zero_ns = 0;  // recording time of the first poll = origin + start
  int n_frames = 0;
};

// Reads the files and resolves the cut for a shot at `fps` with poll
// interval `poll_interval_s`, camera offset td_s and `frames` (0: from the
// cut). Errors: file errors, an unknown cut, a window outside the recording
// (names what is available), gaps in the recording inside the window (an IMU
// interval > 50 ms or a GT interval > 200 ms, naming the line).
Result<ReplayWindow> LoadReplayWindow(const ReplayOptions& options, double fps,
                                      double poll_interval_s, double td_s, int frames);

struct ScenarioContext;
struct ScenarioSetup;
// The euroc_replay scenario (registered in scenarios.cc): needs
// ScenarioContext::replay. The room, props and focus pulls: replay.cc.
ScenarioSetup BuildEurocReplay(const ScenarioContext& context, Rng& rng);

}  // namespace pt::synth
