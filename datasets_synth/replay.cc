#include "datasets_synth/replay.h"

#include <ceres/jet.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "datasets_synth/lens_synth.h"
#include "datasets_synth/scenarios.h"

#ifndef PT_SHARED_DIR
#define PT_SHARED_DIR "../shared"
#endif

namespace pt::synth {

// ---------------------------------------------------------------------------
// CSV reading.

namespace {

// One EuRoC csv: rows of an int64 time stamp and `n_values` doubles.
struct RawRow {
  int64_t t = 0;
  std::vector<double> v;
  int line = 0;
};

// Trims spaces and a trailing '\r'.
std::string Trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) --b;
  return s.substr(a, b - a);
}

Result<std::vector<RawRow>> ReadEurocRows(const std::string& path,
                                          const std::vector<std::string>& names) {
  using R = Result<std::vector<RawRow>>;
  std::ifstream in(path, std::ios::binary);
  if (!in) return R::Fail(path + ": cannot open for reading");
  std::vector<RawRow> rows;
  std::string line;
  int n = 0;
  auto where = [&](size_t field) {
    return path + ": line " + std::to_string(n) + ", field " + std::to_string(field + 1) + " (" +
           names[field] + ")";
  };
  while (std::getline(in, line)) {
    ++n;
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    std::vector<std::string> f;
    size_t pos = 0;
    while (true) {
      const size_t c = t.find(',', pos);
      f.push_back(Trim(t.substr(pos, c == std::string::npos ? std::string::npos : c - pos)));
      if (c == std::string::npos) break;
      pos = c + 1;
    }
    if (f.size() != names.size()) {
      return R::Fail(path + ": line " + std::to_string(n) + ": " + std::to_string(f.size()) +
                     " fields, expected " + std::to_string(names.size()));
    }
    RawRow r;
    r.line = n;
    {
      errno = 0;
      char* end = nullptr;
      const long long v = std::strtoll(f[0].c_str(), &end, 10);
      if (f[0].empty() || *end != '\0' || errno == ERANGE) {
        return R::Fail(where(0) + ": '" + f[0] + "' is not an integer time stamp in ns");
      }
      r.t = v;
    }
    for (size_t i = 1; i < f.size(); ++i) {
      char* end = nullptr;
      const double v = std::strtod(f[i].c_str(), &end);
      if (f[i].empty() || *end != '\0') {
        return R::Fail(where(i) + ": '" + f[i] + "' is not a number");
      }
      if (!std::isfinite(v)) return R::Fail(where(i) + ": '" + f[i] + "' is not finite");
      r.v.push_back(v);
    }
    if (!rows.empty() && r.t <= rows.back().t) {
      return R::Fail(where(0) + ": time stamp " + std::to_string(r.t) +
                     " does not increase (previous " + std::to_string(rows.back().t) +
                     " on line " + std::to_string(rows.back().line) + ")");
    }
    rows.push_back(std::move(r));
  }
  if (rows.size() < 2) {
    return R::Fail(path + ": " + std::to_string(rows.size()) + " data rows, need at least 2");
  }
  return rows;
}

}  // namespace

Result<EurocImuData> ReadEurocImuCsv(const std::string& path) {
  using R = Result<EurocImuData>;
  auto rows = ReadEurocRows(path, {"t_ns", "w_x", "w_y", "w_z", "a_x", "a_y", "a_z"});
  if (!rows) return R::Fail(rows.error());
  EurocImuData d;
  d.path = path;
  for (const RawRow& r : *rows) {
    d.t_ns.push_back(r.t);
    d.gyro.emplace_back(r.v[0], r.v[1], r.v[2]);
    d.accel.emplace_back(r.v[3], r.v[4], r.v[5]);
    d.line.push_back(r.line);
  }
  return d;
}

Result<EurocGroundTruth> ReadEurocGroundTruthCsv(const std::string& path) {
  using R = Result<EurocGroundTruth>;
  auto rows = ReadEurocRows(path, {"t_ns", "p_x", "p_y", "p_z", "q_w", "q_x", "q_y", "q_z", "v_x",
                                   "v_y", "v_z", "bw_x", "bw_y", "bw_z", "ba_x", "ba_y", "ba_z"});
  if (!rows) return R::Fail(rows.error());
  EurocGroundTruth g;
  g.path = path;
  for (const RawRow& r : *rows) {
    const Eigen::Quaterniond q(r.v[3], r.v[4], r.v[5], r.v[6]);
    if (!(std::abs(q.norm() - 1.0) < 1e-3)) {
      return R::Fail(path + ": line " + std::to_string(r.line) + ": quaternion norm " +
                     std::to_string(q.norm()) + " is not 1 (within 1e-3)");
    }
    g.t_ns.push_back(r.t);
    g.p_W.emplace_back(r.v[0], r.v[1], r.v[2]);
    g.R_W_B.push_back(SO3d(q.normalized()));
    g.v_W.emplace_back(r.v[7], r.v[8], r.v[9]);
    g.b_w.emplace_back(r.v[10], r.v[11], r.v[12]);
    g.b_a.emplace_back(r.v[13], r.v[14], r.v[15]);
    g.line.push_back(r.line);
  }
  return g;
}

// ---------------------------------------------------------------------------
// Interpolation.

GroundTruthTrajectory::GroundTruthTrajectory(std::shared_ptr<const EurocGroundTruth> gt,
                                             int64_t t_zero_ns)
    : gt_(std::move(gt)), t_zero_ns_(t_zero_ns) {
  const size_t n = gt_->t_ns.size();
  if (n < 2) throw std::invalid_argument("GroundTruthTrajectory: need at least 2 rows");
  rate_B_.resize(n);
  for (size_t i = 0; i < n; ++i) t_s_.push_back(RowTime(i));
  for (size_t i = 0; i < n; ++i) {
    const size_t a = i == 0 ? 0 : i - 1, b = i + 1 == n ? i : i + 1;
    const double dt = double(gt_->t_ns[b] - gt_->t_ns[a]) * 1e-9;
    const SO3d Ri_inv = gt_->R_W_B[i].inverse();
    const Eigen::Vector3d fwd = (Ri_inv * gt_->R_W_B[b]).log();
    const Eigen::Vector3d back = (Ri_inv * gt_->R_W_B[a]).log();
    rate_B_[i] = (fwd - back) / dt;
  }
}

double GroundTruthTrajectory::first_s() const { return t_s_.front(); }
double GroundTruthTrajectory::last_s() const { return t_s_.back(); }

size_t GroundTruthTrajectory::Interval(double t, double* tau) const {
  // Times relative to t_zero in seconds (int64 differences first: a double
  // holds an absolute EuRoC time in ns only to 256 ns).
  const std::vector<double>& T = t_s_;
  if (!(t >= T.front() - 1e-12 && t <= T.back() + 1e-12)) {
    throw std::out_of_range("GroundTruthTrajectory: t = " + std::to_string(t) +
                            " s is outside the ground truth (" + std::to_string(T.front()) +
                            " .. " + std::to_string(T.back()) + " s)");
  }
  size_t i = size_t(std::upper_bound(T.begin(), T.end(), t) - T.begin());
  i = std::clamp<size_t>(i, 1, T.size() - 1) - 1;
  *tau = std::clamp((t - T[i]) / (T[i + 1] - T[i]), 0.0, 1.0);
  return i;
}

BodyState GroundTruthTrajectory::At(double t) const {
  double tau = 0;
  const size_t i = Interval(t, &tau);
  const double dt = t_s_[i + 1] - t_s_[i];
  BodyState s;
  s.t = t;
  // Position: Hermite with the GT velocities (slopes per unit tau: dt v).
  const std::array<Eigen::Vector3d, 3> p = CubicHermite<double, Eigen::Vector3d>(
      gt_->p_W[i], dt * gt_->v_W[i], gt_->p_W[i + 1], dt * gt_->v_W[i + 1], tau);
  s.p_W_B = p[0];
  s.v_W = p[1] / dt;
  s.a_W = p[2] / (dt * dt);
  // Rotation.
  const SO3d& Ri = gt_->R_W_B[i];
  const Eigen::Vector3d phi = (Ri.inverse() * gt_->R_W_B[i + 1]).log();
  const Eigen::Vector3d m0 = dt * rate_B_[i];
  const Eigen::Vector3d m1 = dt * SO3d::rightJacobianInverse(phi) * rate_B_[i + 1];
  using J = ceres::Jet<double, 1>;
  Eigen::Matrix<J, 3, 1> h;
  const Eigen::Matrix<J, 3, 1> w = HermiteRotationRate<J>(phi, m0, m1, dt, J(tau, 0), &h);
  Eigen::Vector3d h_val;
  for (int k = 0; k < 3; ++k) {
    h_val[k] = h[k].a;
    s.omega_B[k] = w[k].a;
    s.alpha_B[k] = w[k].v[0] / dt;  // d/dt = (d/dtau) / dt
  }
  s.R_W_B = Ri * SO3d::exp(h_val);
  return s;
}

Eigen::Vector3d GroundTruthTrajectory::GyroBias(double t) const {
  double tau = 0;
  const size_t i = Interval(t, &tau);
  return (1 - tau) * gt_->b_w[i] + tau * gt_->b_w[i + 1];
}

Eigen::Vector3d GroundTruthTrajectory::AccelBias(double t) const {
  double tau = 0;
  const size_t i = Interval(t, &tau);
  return (1 - tau) * gt_->b_a[i] + tau * gt_->b_a[i + 1];
}

ReplayImuSource::ReplayImuSource(std::shared_ptr<const EurocImuData> imu,
                                 std::shared_ptr<const GroundTruthTrajectory> truth,
                                 int64_t t_zero_ns)
    : imu_(std::move(imu)), truth_(std::move(truth)) {
  for (int64_t t : imu_->t_ns) t_s_.push_back(double(t - t_zero_ns) * 1e-9);
}

Eigen::Vector3d ReplayImuSource::Measured(int sensor, double t) const {
  // Linear interpolation y = (1 - u) y_n + u y_{n+1}, u = (t - t_n) / (t_{n+1} - t_n).
  const std::vector<double>& T = t_s_;
  if (!(t >= T.front() && t <= T.back())) {
    throw std::out_of_range("ReplayImuSource: t = " + std::to_string(t) +
                            " s is outside the recording " + imu_->path);
  }
  size_t n = size_t(std::upper_bound(T.begin(), T.end(), t) - T.begin());
  n = std::clamp<size_t>(n, 1, T.size() - 1) - 1;
  const double u = std::clamp((t - T[n]) / (T[n + 1] - T[n]), 0.0, 1.0);
  const auto& y = sensor == kAccelSensor ? imu_->accel : imu_->gyro;
  return (1 - u) * y[n] + u * y[n + 1];
}

Eigen::Vector3d ReplayImuSource::Bias(int sensor, double t) const {
  return sensor == kAccelSensor ? truth_->AccelBias(t) : truth_->GyroBias(t);
}

// ---------------------------------------------------------------------------
// Cuts and the window.

const std::vector<ReplayCut>& ReplayCuts() {
  static const std::vector<ReplayCut> kCuts = {
      {"full", 0.0, 0.0, "the whole recording (EuRoC V1_02: ~3.4 s at rest, then ~35 s of flight)"},
      {"static_start", 0.0, 8.0, "the rest (~3.4 s, rotors running) and the take-off: 8 s"},
      {"mid_flight", 10.0, 12.5, "12.5 s (300 frames at 24 fps) of flight, no rest, from 10 s"},
  };
  return kCuts;
}

const ReplayCut* FindReplayCut(const std::string& name) {
  for (const ReplayCut& c : ReplayCuts())
    if (c.name == name) return &c;
  return nullptr;
}

bool ReplayOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!FindReplayCut(cut)) {
    std::string names;
    for (const ReplayCut& c : ReplayCuts()) names += (names.empty() ? "" : ", ") + c.name;
    return fail("unknown replay cut '" + cut + "' (known: " + names + ")");
  }
  if (!std::isfinite(start_s) || !std::isfinite(duration_s)) {
    return fail("replay start and duration must be finite");
  }
  if (duration_s == 0) return fail("replay duration must be > 0 (or < 0: the cut's)");
  if (!(recording_gravity_mps2 > 9 && recording_gravity_mps2 < 10.5)) {
    return fail("recording gravity must be in (9, 10.5) m/s^2");
  }
  return true;
}

std::string DefaultReplayDir() {
  return std::string(PT_SHARED_DIR) + "/reference/data/vi/euroc_V1_02_medium_40s_kimera";
}

Result<ReplayWindow> LoadReplayWindow(const ReplayOptions& o, double fps, double poll_interval_s,
                                      double td_s, int frames) {
  using R = Result<ReplayWindow>;
  std::string why;
  if (!o.Check(&why)) return R::Fail(why);
  const std::string imu_path = o.imu_csv.empty() ? DefaultReplayDir() + "/imu0/data.csv" : o.imu_csv;
  const std::string gt_path = o.gt_csv.empty() ? DefaultReplayDir() + "/gt0/data.csv" : o.gt_csv;
  auto imu = ReadEurocImuCsv(imu_path);
  if (!imu) return R::Fail(imu.error());
  auto gt = ReadEurocGroundTruthCsv(gt_path);
  if (!gt) return R::Fail(gt.error());
  ReplayWindow w;
  w.imu = std::make_shared<const EurocImuData>(std::move(imu).value());
  w.gt = std::make_shared<const EurocGroundTruth>(std::move(gt).value());
  const ReplayCut& cut = *FindReplayCut(o.cut);
  w.cut = (o.start_s >= 0 || o.duration_s > 0) ? "custom (from " + cut.name + ")" : cut.name;
  w.start_s = o.start_s >= 0 ? o.start_s : cut.start_s;
  const double duration = o.duration_s > 0 ? o.duration_s : cut.duration_s;
  const int64_t first = std::max(w.imu->t_ns.front(), w.gt->t_ns.front());
  w.origin_ns = first + int64_t(std::llround(kReplayLeadInS * 1e9));
  w.end_ns = std::min(w.imu->t_ns.back(), w.gt->t_ns.back());
  w.t_zero_ns = w.origin_ns + int64_t(std::llround(w.start_s * 1e9));
  // What the last frame needs after its poll: td, half a frame of shutter
  // (motion blur), 10 ms to bracket it.
  const double tail_s = std::max(0.0, td_s) + 0.5 / fps + 0.01;
  // Before time zero: the first poll's bursts (kReplayLeadInS) and a
  // negative td's exposure.
  const double lead_need_s = poll_interval_s + 8.0 / (238.0 * 0.7) + std::max(0.0, -td_s);
  if (lead_need_s > kReplayLeadInS) {
    return R::Fail("replay: td " + std::to_string(td_s) + " s and fps " + std::to_string(fps) +
                   " need " + std::to_string(lead_need_s) + " s of recording before the first "
                   "poll, more than the " + std::to_string(kReplayLeadInS) + " s lead-in");
  }
  const double avail_s = double(w.end_ns - w.t_zero_ns) * 1e-9 - tail_s;
  const int n_max = avail_s < 0 ? 0 : int(std::floor(avail_s / poll_interval_s)) + 1;
  const std::string range =
      " (the recording allows " + std::to_string(n_max) + " frames from start " +
      std::to_string(w.start_s) + " s; IMU " + std::to_string(w.imu->t_ns.front()) + ".." +
      std::to_string(w.imu->t_ns.back()) + " ns, GT " + std::to_string(w.gt->t_ns.front()) +
      ".." + std::to_string(w.gt->t_ns.back()) + " ns, shot origin " +
      std::to_string(w.origin_ns) + " ns)";
  if (frames > 0) {
    w.n_frames = frames;
  } else if (duration > 0) {
    w.n_frames = int(std::lround(duration * fps));
  } else {
    w.n_frames = n_max;
  }
  if (w.n_frames < 1 || w.n_frames > n_max) {
    return R::Fail("replay: " + std::to_string(w.n_frames) + " frames do not fit" + range);
  }
  w.duration_s = w.n_frames / fps;
  // Gaps inside the window.
  const int64_t lo = w.t_zero_ns - int64_t(kReplayLeadInS * 1e9);
  const int64_t hi = w.t_zero_ns + int64_t(((w.n_frames - 1) * poll_interval_s + tail_s) * 1e9);
  for (size_t i = 0; i + 1 < w.imu->t_ns.size(); ++i) {
    if (w.imu->t_ns[i + 1] < lo || w.imu->t_ns[i] > hi) continue;
    if (w.imu->t_ns[i + 1] - w.imu->t_ns[i] > 50'000'000) {
      return R::Fail(imu_path + ": line " + std::to_string(w.imu->line[i + 1]) +
                     ": a gap of " + std::to_string((w.imu->t_ns[i + 1] - w.imu->t_ns[i]) / 1e6) +
                     " ms in the IMU inside the shot (at most 50 ms)");
    }
  }
  for (size_t i = 0; i + 1 < w.gt->t_ns.size(); ++i) {
    if (w.gt->t_ns[i + 1] < lo || w.gt->t_ns[i] > hi) continue;
    if (w.gt->t_ns[i + 1] - w.gt->t_ns[i] > 200'000'000) {
      return R::Fail(gt_path + ": line " + std::to_string(w.gt->line[i + 1]) + ": a gap of " +
                     std::to_string((w.gt->t_ns[i + 1] - w.gt->t_ns[i]) / 1e6) +
                     " ms in the ground truth inside the shot (at most 200 ms)");
    }
  }
  return w;
}

// ---------------------------------------------------------------------------
// The scenario.

namespace {

// Distance from p to the nearest of `path`.
double PathDistance(const std::vector<Eigen::Vector3d>& path, const Eigen::Vector3d& p) {
  double d2 = 1e300;
  for (const Eigen::Vector3d& q : path) d2 = std::min(d2, (p - q).squaredNorm());
  return std::sqrt(d2);
}

// Points on `surface` at a density falling with the distance d to the path,
//   rho(d) = rho_near min(1, (d_near / d)^2)   points / m^2,
// i.e. a constant number of points per steradian seen from the path beyond
// d_near (the crane_long rule): candidates uniform at rho_near, each kept
// with probability rho(d) / rho_near; marks of mark_px pixels at distance d.
void SamplePathDensity(Scene& scene, int surface, const std::vector<Eigen::Vector3d>& path,
                       double rho_near, double d_near, double f_mm, double pitch_mm, Rng& rng) {
  const SceneSurface s = scene.surfaces()[size_t(surface)];
  const double margin = std::min(0.05, 0.1 * std::min(s.size_u_m, s.size_v_m));
  const int n = int(std::lround(rho_near * s.size_u_m * s.size_v_m));
  for (int i = 0; i < n; ++i) {
    const double u = Uniform(rng, margin, s.size_u_m - margin);
    const double v = Uniform(rng, margin, s.size_v_m - margin);
    const double d = PathDistance(path, s.PointAt(u, v));
    const double keep = std::min(1.0, (d_near / d) * (d_near / d));
    if (Uniform01(rng) >= keep) continue;
    scene.set_mark_radius_m(4.0 * pitch_mm / f_mm * d);
    scene.AddPointOnSurface(surface, u, v);
  }
}

}  // namespace

// The room: the flight volume's bounding box (the whole recording's GT inside
// the IMU's time range) grown by 2 m horizontally, floor at z = 0 (or 0.5 m
// under the lowest position if that is below 0.5 m), ceiling 2 m above the
// highest; walls, floor and ceiling face inwards. Six boxes (props, 0.5-1.6 m)
// on the floor at least 1 m (horizontally, plus their half-diagonal) from the
// path. Points: SamplePathDensity with rho_near 40 / m^2 within 3 m (~300 tracks per frame).
ScenarioSetup BuildEurocReplay(const ScenarioContext& c, Rng& rng) {
  if (!c.replay) throw std::logic_error("euroc_replay: no replay window in the context");
  const ReplayWindow& w = *c.replay;
  ScenarioSetup out;
  auto truth = std::make_shared<GroundTruthTrajectory>(w.gt, w.t_zero_ns);
  // The path over the whole overlap of GT and IMU, every 10th GT row.
  std::vector<Eigen::Vector3d> path;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (size_t i = 0; i < w.gt->t_ns.size(); ++i) {
    if (w.gt->t_ns[i] < w.imu->t_ns.front() || w.gt->t_ns[i] > w.imu->t_ns.back()) continue;
    lo = lo.cwiseMin(w.gt->p_W[i]);
    hi = hi.cwiseMax(w.gt->p_W[i]);
    if (i % 10 == 0) path.push_back(w.gt->p_W[i]);
  }
  if (path.empty()) throw std::logic_error("euroc_replay: no ground truth inside the IMU range");
  const double x0 = lo.x() - 2.0, x1 = hi.x() + 2.0, y0 = lo.y() - 2.0, y1 = hi.y() + 2.0;
  const double z0 = std::min(0.0, lo.z() - 0.5), z1 = hi.z() + 2.0, h = z1 - z0;
  using V = Eigen::Vector3d;
  Scene& scene = out.scene;
  std::vector<int> room;
  room.push_back(scene.AddRectangle("floor", 10, V(x0, y0, z0), V::UnitX(), V::UnitY(), x1 - x0,
                                    y1 - y0));
  room.push_back(scene.AddRectangle("ceiling", 11, V(x0, y1, z1), V::UnitX(), -V::UnitY(),
                                    x1 - x0, y1 - y0));
  room.push_back(scene.AddRectangle("wall_back", 12, V(x0, y1, z0), V::UnitX(), V::UnitZ(),
                                    x1 - x0, h));
  room.push_back(scene.AddRectangle("wall_front", 13, V(x1, y0, z0), -V::UnitX(), V::UnitZ(),
                                    x1 - x0, h));
  room.push_back(scene.AddRectangle("wall_left", 14, V(x0, y0, z0), V::UnitY(), V::UnitZ(),
                                    y1 - y0, h));
  room.push_back(scene.AddRectangle("wall_right", 15, V(x1, y1, z0), -V::UnitY(), V::UnitZ(),
                                    y1 - y0, h));
  const double focus0 = 3000.0, f_mm = c.lens.Param(kF, focus0), pitch = 0.0165;
  const double kRhoNear = 40.0, kDNear = 3.0;
  Rng room_rng = ChildRng(rng);
  for (int s : room) SamplePathDensity(scene, s, path, kRhoNear, kDNear, f_mm, pitch, room_rng);
  Rng prop_rng = ChildRng(rng);
  int n_props = 0;
  for (int attempt = 0; attempt < 400 && n_props < 6; ++attempt) {
    const double sx = Uniform(prop_rng, 0.5, 1.2), sy = Uniform(prop_rng, 0.5, 1.2);
    const double sz = Uniform(prop_rng, 0.5, 1.6), yaw = Uniform(prop_rng, -0.8, 0.8);
    const double bx = Uniform(prop_rng, x0 + 0.8, x1 - 0.8);
    const double by = Uniform(prop_rng, y0 + 0.8, y1 - 0.8);
    const double clear = 1.0 + 0.5 * std::hypot(sx, sy);
    bool ok = true;
    for (const V& q : path) ok = ok && std::hypot(q.x() - bx, q.y() - by) > clear;
    if (!ok) continue;
    const size_t first = scene.surfaces().size();
    scene.AddBox("box" + std::to_string(n_props), 100 + 10 * n_props, V(bx, by, z0), sx, sy, sz,
                 yaw);
    for (size_t i = first; i < scene.surfaces().size(); ++i)
      SamplePathDensity(scene, int(i), path, kRhoNear, kDNear, f_mm, pitch, prop_rng);
    ++n_props;
  }
  // Gentle focus pulls: S(t) = 3 m exp(0.35 sin(2 pi t / 11 s)), 2.1-4.3 m,
  // t the frame's lens time; T2.8.
  out.focus_mm.resize(size_t(c.n_frames));
  for (int k = 0; k < c.n_frames; ++k) {
    const double t = k * c.poll_interval_s + c.td_s;
    out.focus_mm[size_t(k)] = focus0 * std::exp(0.35 * std::sin(2 * M_PI * t / 11.0));
  }
  out.tstop.assign(size_t(c.n_frames), 2.8);
  out.measured_imu = std::make_shared<ReplayImuSource>(w.imu, truth, w.t_zero_ns);
  out.trajectory = std::make_unique<GroundTruthTrajectory>(w.gt, w.t_zero_ns);
  out.description = "replay of a real recording (" + w.imu->path + ", " + w.gt->path +
                    "): its IMU samples resampled onto the lens clocks, its ground truth as "
                    "T_W_B; cut " + w.cut;
  nlohmann::json j;
  j["imu_is_recording"] = true;
  j["imu_csv"] = w.imu->path;
  j["ground_truth_csv"] = w.gt->path;
  j["cut"] = w.cut;
  j["start_s"] = w.start_s;
  j["duration_s"] = w.duration_s;
  j["lead_in_s"] = kReplayLeadInS;
  j["recording_origin_ns"] = w.origin_ns;
  j["recording_time_at_lens_zero_ns"] = w.t_zero_ns;
  j["time_note"] = "recording time (ns) = recording_time_at_lens_zero_ns + 1e9 * lens time_s";
  j["body_frame"] = "B = the recording's IMU frame (EuRoC S; T_W_B = T_RS, samples unrotated)";
  j["world_frame"] = "W = the recording's world R (z up)";
  j["gravity_recording_mps2"] = 9.81;
  j["gravity_model_mps2"] = 9.80665;
  j["gravity_note"] =
      "the recording and its GT biases assume |g| = 9.81; our model 9.80665: a reader with the "
      "GT b_a sees 0.00335 m/s^2 unmodelled along the world vertical";
  j["imu_datasheet_euroc"] = {
      {"sensor", "ADIS16448 (EuRoC imu0/sensor.yaml; applies to the EuRoC recordings only)"},
      {"gyro_noise_density", 1.6968e-4},
      {"gyro_random_walk", 1.9393e-5},
      {"accel_noise_density", 2.0e-3},
      {"accel_random_walk", 3.0e-3}};
  j["resampling"] = "each axis linear between the two recorded samples around a lens sample";
  j["interpolation"] =
      "GT to any time: positions cubic Hermite with the GT velocities; rotations R_i Exp(h), h "
      "cubic Hermite in the tangent space with central-difference knot rates; biases linear";
  j["room_m"] = {{"x", {x0, x1}}, {"y", {y0, y1}}, {"z", {z0, z1}}};
  j["props"] = n_props;
  j["point_density"] = {{"rho_near_per_m2", kRhoNear}, {"d_near_m", kDNear},
                        {"rule", "rho_near min(1, (d_near / d)^2), d = distance to the path"}};
  j["focus_mm"] = "3000 exp(0.35 sin(2 pi t / 11 s))";
  j["tstop"] = 2.8;
  nlohmann::json counts = nlohmann::json::object();
  for (const ScenePoint& p : scene.points()) {
    const std::string name = p.surface < 0 ? "free" : scene.surfaces()[size_t(p.surface)].name;
    counts[name] = counts.value(name, 0) + 1;
  }
  j["points_per_surface"] = counts;
  out.details_json = j.dump();
  return out;
}

}  // namespace pt::synth
