#include "solver/keyframes.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <sstream>
#include <thread>

#include "core/frames.h"
#include "solver/bundle_adjust.h"
#include "solver/finalize.h"
#include "solver/frame_windows.h"
#include "solver/imu_weights.h"
#include "solver/median.h"
#include "solver/outliers.h"
#include "solver/residuals.h"
#include "solver/triangulate.h"

namespace pt {

std::vector<int> SelectKeyframes(int num_frames, int stride) {
  std::vector<int> kf;
  if (num_frames <= 0) return kf;
  const int s = std::max(1, stride);
  for (int k = 0; k < num_frames; k += s) kf.push_back(k);
  if (kf.back() != num_frames - 1) kf.push_back(num_frames - 1);
  return kf;
}

SolverInput SubsetFrames(const SolverInput& in, const std::vector<int>& frames) {
  SolverInput out;
  out.shot_dir = in.shot_dir;
  out.manifest = in.manifest;
  out.track_ids = in.track_ids;
  out.has_imu = in.has_imu;
  out.imu = in.imu;
  std::vector<int> map(in.frames.size(), -1);
  for (size_t n = 0; n < frames.size(); ++n) {
    map[frames[n]] = int(n);
    out.frames.push_back(in.frames[frames[n]]);
    out.cameras.push_back(in.cameras[frames[n]]);
  }
  for (const Observation& o : in.observations) {
    const int k = map[o.frame_index];
    if (k < 0) continue;
    Observation c = o;
    c.frame_index = k;
    out.observations.push_back(c);
  }
  return out;
}

void PropagateState(const PreintegratedImu& pim, const Eigen::Vector3d& g_W, const SE3d& T_i,
                    const Eigen::Vector3d& v_i, SE3d* T_j, Eigen::Vector3d* v_j) {
  const double dt = pim.dt_s;
  const SO3d R_i = T_i.so3();
  const Eigen::Vector3d p_i = T_i.translation();
  *v_j = v_i + g_W * dt + R_i * pim.dv;
  const Eigen::Vector3d p_j = p_i + v_i * dt + 0.5 * g_W * dt * dt + R_i * pim.dp;
  *T_j = SE3d(R_i * pim.dR, p_j);
}

namespace {

// Whitened residual r (2) of observation i and its Jacobian J (2x3) with
// respect to p_W: p_C = T_W_C^-1 p_W, r = (Project(p_C) - uv) / sigma,
// dr/dp_W = (dProject/dp_C) R_C_W / sigma. False if it does not project.
bool PointResidual(const SolverInput& in, const std::vector<SE3d>& T_W_C, int i,
                   const Eigen::Vector3d& p_W, double inv_sigma, Eigen::Vector2d* r,
                   Eigen::Matrix<double, 2, 3>* J) {
  const Observation& o = in.observations[i];
  const SE3d T_C_W = T_W_C[o.frame_index].inverse();
  const Eigen::Vector3d p_C = T_C_W * p_W;
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> J_uv;
  if (!in.cameras[o.frame_index].Project(p_C, &uv, J ? &J_uv : nullptr)) return false;
  *r = (uv - o.uv) * inv_sigma;
  if (J) *J = inv_sigma * J_uv * T_C_W.so3().matrix();
  return r->allFinite();
}

// Huber cost rho(s) of a squared whitened norm s, threshold k: s for s <= k^2,
// 2 k sqrt(s) - k^2 beyond (Ceres' HuberLoss).
double Huber(double s, double k) { return s <= k * k ? s : 2.0 * k * std::sqrt(s) - k * k; }

}  // namespace

bool RefinePoint(const SolverInput& in, const std::vector<SE3d>& T_W_C, const std::vector<int>& obs,
                 double sigma_px, double huber_sigmas, Eigen::Vector3d* p_W) {
  const double inv_sigma = 1.0 / sigma_px;
  const double k = huber_sigmas;
  auto cost = [&](const Eigen::Vector3d& P, int* n) {
    double c = 0;
    *n = 0;
    for (int i : obs) {
      Eigen::Vector2d r;
      if (!PointResidual(in, T_W_C, i, P, inv_sigma, &r, nullptr)) continue;
      c += Huber(r.squaredNorm(), k);
      ++*n;
    }
    return c;
  };
  Eigen::Vector3d P = *p_W;
  int n = 0;
  double c = cost(P, &n);
  if (n < 2) return false;
  double lambda = 1e-4;
  for (int it = 0; it < 20; ++it) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (int i : obs) {
      Eigen::Vector2d r;
      Eigen::Matrix<double, 2, 3> J;
      if (!PointResidual(in, T_W_C, i, P, inv_sigma, &r, &J)) continue;
      const double s = r.norm();
      const double w = s <= k ? 1.0 : k / s;  // IRLS weight of the Huber loss
      H.noalias() += w * J.transpose() * J;
      g.noalias() += w * J.transpose() * r;
    }
    bool stepped = false;
    for (int tries = 0; tries < 10 && !stepped; ++tries) {
      Eigen::Matrix3d A = H;
      A.diagonal() *= 1.0 + lambda;
      const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
      if (ldlt.info() != Eigen::Success) return false;
      const Eigen::Vector3d dx = -ldlt.solve(g);
      if (!dx.allFinite()) return false;
      int n1 = 0;
      const double c1 = cost(P + dx, &n1);
      if (n1 >= n && c1 <= c) {
        const bool small = dx.norm() <= 1e-10 * (1.0 + P.norm());
        P += dx;
        c = c1;
        n = n1;
        lambda = std::max(1e-8, lambda * 0.1);
        stepped = true;
        if (small) {
          *p_W = P;
          return true;
        }
      } else {
        lambda *= 10.0;
      }
    }
    if (!stepped) break;  // no decrease: at the minimum to rounding
  }
  *p_W = P;
  return true;
}

bool TriangulateObservations(const SolverInput& in, const std::vector<SE3d>& T_W_C,
                             const std::vector<int>& obs, Eigen::Vector3d* p_W) {
  std::vector<Eigen::Vector3d> origins, dirs;
  for (int i : obs) {
    const Observation& o = in.observations[i];
    const CameraRay ray = in.cameras[o.frame_index].RayFromPixel(o.uv);
    if (!ray.direction_C.allFinite() || !ray.origin_C.allFinite()) continue;
    const SE3d& T = T_W_C[o.frame_index];
    dirs.push_back((T.so3() * ray.direction_C).normalized());
    origins.push_back(T * ray.origin_C);
  }
  if (origins.size() < 2) return false;
  Eigen::Vector3d P;
  if (!TriangulateMidpoint(origins, dirs, MidpointConditioning{1e-6, 1e-300}, &P)) return false;
  if (!InFrontOfRays(origins, dirs, P)) return false;
  *p_W = P;
  return true;
}

int RefinePoints(const SolverInput& in, const std::vector<SE3d>& T_W_C,
                 const std::vector<bool>& frame_ok, const std::vector<bool>& use, double sigma_px,
                 double huber_sigmas, int threads, std::vector<std::array<double, 3>>* points,
                 std::vector<bool>* valid) {
  const int nl = int(in.track_ids.size());
  std::vector<std::vector<int>> obs(nl);
  for (size_t i = 0; i < in.observations.size(); ++i) {
    const Observation& o = in.observations[i];
    if (use[i] && frame_ok[o.frame_index]) obs[o.landmark_index].push_back(int(i));
  }
  points->resize(nl);
  valid->resize(nl, false);
  std::vector<char> ok(nl, 0);  // not vector<bool>: written by several threads
  std::atomic<int> next{0};
  auto work = [&]() {
    for (int j = next++; j < nl; j = next++) {
      if (obs[j].size() < 2) continue;
      Eigen::Vector3d P((*points)[j][0], (*points)[j][1], (*points)[j][2]);
      if (!(*valid)[j] || !P.allFinite()) {
        if (!TriangulateObservations(in, T_W_C, obs[j], &P)) continue;
      }
      if (!RefinePoint(in, T_W_C, obs[j], sigma_px, huber_sigmas, &P) || !P.allFinite()) continue;
      for (int a = 0; a < 3; ++a) (*points)[j][a] = P[a];
      ok[j] = 1;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::max(1, threads); ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  int n = 0;
  for (int j = 0; j < nl; ++j) {
    (*valid)[j] = ok[j] != 0;
    n += ok[j];
  }
  return n;
}

int KeyframeStride(const SolveOptions& opt, const SolverInput& in) {
  if (opt.keyframes.stride > 0) return opt.keyframes.stride;
  if (int(in.frames.size()) <= opt.keyframes.auto_frames || in.track_ids.empty()) return 1;
  std::vector<double> len(in.track_ids.size(), 0.0);
  for (const Observation& o : in.observations) len[o.landmark_index] += 1.0;
  const double stride = std::round(MedianOf(len) / std::max(1.0, opt.keyframes.track_span));
  return int(std::clamp(stride, 2.0, 16.0));
}

namespace {

// More keyframes than the IMU noise estimate can take (kMaxVceUnknowns):
// the variance factors from a probe solve on a coarser keyframe set over
// the whole shot, then the keyframe solve at that noise. (Without it a
// real recording's keyframes were solved at the datasheet noise, IMU
// chi-square ~40 per window: issue 13, EuRoC V1_02 whole flight.)
// Returns whether the probe gave the factors (then in *probe, and *ko solves
// the keyframes at that noise without estimating it).
bool ProbeImuNoise(const SolverInput& in, const SolveOptions& opt, int num_keyframes,
                   const CoreSolve& solve, SolveOptions* ko_out, VceUpdate* probe_out) {
  const int nf = int(in.frames.size());
  SolveOptions& ko = *ko_out;
  VceUpdate& probe = *probe_out;
  bool probed = false;
  if (opt.use_imu && opt.imu_noise_estimation.enabled && 15 * num_keyframes > kMaxVceUnknowns) {
    const int pstride = int(std::ceil(double(nf) / double(kMaxVceUnknowns / 15 - 20)));
    const SolverInput pin = SubsetFrames(in, SelectKeyframes(nf, pstride));
    SolveOptions po = ko;
    if (opt.progress) {
      po.progress = [&opt](const std::string& m) { opt.progress("noise probe: " + m); };
    }
    Progress(opt, "long shot: IMU noise from a probe solve on " +
                      std::to_string(pin.frames.size()) + " keyframes (every " +
                      std::to_string(pstride) + " frames)");
    auto pr = solve(pin, po);
    if (pr.ok() && pr->imu_noise_estimated) {
      probed = true;
      probe.ok = true;
      probe.scale = {pr->imu_noise_scale_accel, pr->imu_noise_scale_gyro};
      probe.rel_sigma = {pr->imu_noise_scale_rel_sigma_accel, pr->imu_noise_scale_rel_sigma_gyro};
      ko.model.imu_noise = ScaledImuNoise(opt.model.imu_noise, probe.scale);
      ko.imu_noise_estimation.enabled = false;
      Progress(opt,
               "long shot: IMU noise variance factors from the probe: " + DescribeVceUpdate(probe));
    } else {
      Progress(opt, "long shot: the probe solve gave no IMU noise estimate (" +
                        (pr.ok() ? std::string("too little redundancy") : pr.error()) +
                        "): the keyframes are solved at the assumed noise");
    }
  }
  return probed;
}

// The long shot's result from its keyframe solve kr: warnings, timings
// (but the total), the uncertainty, the Ceres figures, the keyframe stride
// and count, the IMU noise factors (the probe's when probed).
SolveResult KeyframeResult(const SolverInput& in, const SolveResult& kr_value, int stride,
                           int num_keyframes, bool probed, const VceUpdate& probe) {
  const SolveResult* kr = &kr_value;
  SolveResult res;
  for (const auto& w : in.warnings) res.warnings.push_back(w);
  for (const auto& w : kr->warnings) res.warnings.push_back("keyframes: " + w);
  for (const auto& t : kr->timings) {
    if (t.stage != "total") res.timings.push_back(t);
  }
  res.uncertainty = kr->uncertainty;
  res.ceres_iterations = kr->ceres_iterations;
  res.final_cost = kr->final_cost;
  res.keyframe_stride = stride;
  res.keyframes = num_keyframes;
  res.imu_noise_estimated = kr->imu_noise_estimated;
  res.imu_noise_scale_accel = kr->imu_noise_scale_accel;
  res.imu_noise_scale_gyro = kr->imu_noise_scale_gyro;
  res.imu_noise_scale_rel_sigma_accel = kr->imu_noise_scale_rel_sigma_accel;
  res.imu_noise_scale_rel_sigma_gyro = kr->imu_noise_scale_rel_sigma_gyro;
  res.imu_noise_estimate_accel = kr->imu_noise_estimate_accel;
  res.imu_noise_estimate_gyro = kr->imu_noise_estimate_gyro;
  if (probed) {
    // The keyframes were solved at the probe's noise, not estimating.
    res.imu_noise_estimated = true;
    res.imu_noise_scale_accel = res.imu_noise_estimate_accel = probe.scale.accel;
    res.imu_noise_scale_gyro = res.imu_noise_estimate_gyro = probe.scale.gyro;
    res.imu_noise_scale_rel_sigma_accel = probe.rel_sigma.accel;
    res.imu_noise_scale_rel_sigma_gyro = probe.rel_sigma.gyro;
  }
  return res;
}

// Every frame's state from the keyframes' (ks, the solve of the sub-shot kin
// of frames kf): keyframes copied; a frame in between predicted by the IMU
// from the previous solved keyframe (biases interpolated between the two
// keyframes), or a copy of the nearest solved keyframe's pose when there is
// no inertial link; the keyframe windows left out span their frame windows.
void StateFromKeyframes(const SolverInput& in, const SolverInput& kin, const std::vector<int>& kf,
                        const SolveState& ks, const SolveOptions& opt, SolveState* s_out) {
  const int nf = int(in.frames.size());
  SolveState& s = *s_out;
  s.td_s = ks.td_s;
  s.points = ks.points;
  s.point_valid = ks.point_valid;
  s.T_W_B.assign(nf, {});
  s.v_W.assign(nf, {});
  s.bias.assign(nf, {});
  s.frame_valid.assign(nf, false);
  // The keyframe windows left out as far off: every frame window they span.
  s.window_rejected.assign(nf > 0 ? nf - 1 : 0, false);
  for (size_t a = 0; a + 1 < kf.size() && a < ks.window_rejected.size(); ++a) {
    if (!ks.window_rejected[a]) continue;
    for (int m = kf[a]; m < kf[a + 1]; ++m) s.window_rejected[m] = true;
  }
  std::vector<int> prev_kf(nf, -1), next_kf(nf, -1);  // solved keyframes, as sub-shot indices
  for (int m = 0, n = 0, last = -1; m < nf; ++m) {
    for (; n < int(kf.size()) && kf[n] <= m; ++n) {
      if (ks.frame_valid[n]) last = n;
    }
    prev_kf[m] = last;
  }
  for (int m = nf - 1, n = int(kf.size()) - 1, last = -1; m >= 0; --m) {
    for (; n >= 0 && kf[n] >= m; --n) {
      if (ks.frame_valid[n]) last = n;
    }
    next_kf[m] = last;
  }
  // Keyframe a's bias was estimated when the stream covers the keyframe
  // window a -> a + 1 (else it is the initial value; the last frame's).
  const int64_t td_ns = int64_t(std::llround(s.td_s * 1e9));
  auto covered = [&](int a, int b) {
    return opt.use_imu && a >= 0 && b > a &&
           ImuCoversWithHeldEnds(in.imu, kin.frames[a].poll_ns + td_ns,
                                 kin.frames[b].poll_ns + td_ns);
  };
  for (int k = 0; k < nf; ++k) {
    const int a = prev_kf[k], b = next_kf[k];
    const int src = a >= 0 ? a : b;
    if (src < 0) continue;
    s.frame_valid[k] = true;
    // Biases: linear between two keyframes joined by a window, else the
    // previous keyframe's.
    double w = 0;
    if (a >= 0 && b > a && covered(a, b)) w = double(k - kf[a]) / double(kf[b] - kf[a]);
    for (int i = 0; i < 6; ++i)
      s.bias[k][i] = (1 - w) * ks.bias[src][i] + w * (b >= 0 ? ks.bias[b][i] : 0.0);
    s.T_W_B[k] = ks.T_W_B[src];
    s.v_W[k] = ks.v_W[src];
    if (!opt.use_imu && a >= 0 && b > a) {
      // No inertial prediction: the pose interpolated between the keyframes
      // (rotation along the geodesic, translation linear).
      const SE3d Ta = SE3d::FromData(ks.T_W_B[a].data());
      const SE3d Tb = SE3d::FromData(ks.T_W_B[b].data());
      const double u = double(k - kf[a]) / double(kf[b] - kf[a]);
      const SO3d R = Ta.so3() * SO3d::exp(u * (Ta.so3().inverse() * Tb.so3()).log());
      SE3d(R, (1 - u) * Ta.translation() + u * Tb.translation()).WriteData(s.T_W_B[k].data());
    }
  }
  if (opt.use_imu) {
    const FrameWindows win = PreintegrateFrameWindows(in, opt.model.imu_noise, s.td_s, s.bias);
    for (int k = 1; k < nf; ++k) {
      const int a = prev_kf[k];
      if (a < 0 || kf[a] == k || prev_kf[k - 1] != a || !win.valid[k - 1]) continue;
      SE3d T;
      Eigen::Vector3d v;
      PropagateState(win.pim[k - 1], GravityW(), SE3d::FromData(s.T_W_B[k - 1].data()),
                     Eigen::Vector3d(s.v_W[k - 1].data()), &T, &v);
      T.WriteData(s.T_W_B[k].data());
      for (int i = 0; i < 3; ++i) s.v_W[k][i] = v[i];
    }
  }
}

}  // namespace

Result<SolveResult> SolveKeyframed(const SolverInput& in, const SolveOptions& opt, int stride,
                                   const CoreSolve& solve) {
  const auto t_all = SolveClock::now();
  const int nf = int(in.frames.size());
  const size_t no = in.observations.size();
  const std::vector<int> kf = SelectKeyframes(nf, stride);
  Progress(opt, "long shot: solving " + std::to_string(kf.size()) + " keyframes (every " +
                    std::to_string(stride) + " frames), then all " + std::to_string(nf) +
                    " frames");
  const SolverInput kin = SubsetFrames(in, kf);
  SolveOptions ko = opt;
  ko.keyframes.stride = 1;
  ko.init.gyro_check = false;  // keyframe windows: SolveOptions::Init::gyro_check
  // The IMU noise from a probe solve when the keyframes are too many for
  // its estimate (ProbeImuNoise).
  VceUpdate probe;
  const bool probed = ProbeImuNoise(in, opt, int(kf.size()), solve, &ko, &probe);
  if (opt.progress) ko.progress = [&opt](const std::string& m) { opt.progress("keyframes: " + m); };
  auto kr = solve(kin, ko);
  if (!kr.ok()) return Result<SolveResult>::Fail(kr.error());

  SolveResult res = KeyframeResult(in, kr.value(), stride, int(kf.size()), probed, probe);
  double sigma = kr->noise_px;
  // The densify at the keyframe solve's IMU noise (estimated or assumed).
  SolveOptions dopt = opt;
  dopt.model.imu_noise =
      ScaledImuNoise(opt.model.imu_noise, {res.imu_noise_scale_accel, res.imu_noise_scale_gyro});

  // Every frame's state from the keyframes (StateFromKeyframes).
  const auto t0 = SolveClock::now();
  SolveState& s = res.state;
  StateFromKeyframes(in, kin, kf, kr->state, opt, &s);
  const std::vector<bool> linked = ImuLinked(in, opt);
  std::vector<int> nobs_frame(nf, 0);
  for (const auto& o : in.observations) ++nobs_frame[o.frame_index];
  res.frames.resize(nf);
  for (int k = 0; k < nf; ++k) {
    res.frames[k].frame = in.frames[k].frame;
    if (!s.frame_valid[k]) {
      res.frames[k].note = "no solved keyframe";
    } else if (nobs_frame[k] < opt.outliers.min_observations_per_frame && !linked[k]) {
      s.frame_valid[k] = false;
      res.frames[k].note = "too few observations and no inertial link";
    }
  }

  // Densify, densify_rounds times: a motion-only adjustment of all frames
  // (landmarks held), rejection over all observations, structure-only
  // refinement of every landmark from all its observations (the landmarks
  // the keyframes did not see are triangulated there); then the final
  // rejection.
  auto camera_poses = [&]() {
    std::vector<SE3d> T(nf);
    for (int k = 0; k < nf; ++k) T[k] = CameraPose(in, s, k);
    return T;
  };
  std::vector<bool> use;
  {
    std::vector<Eigen::Vector2d> r;
    ComputeResiduals(in, s, &r, &use);  // the keyframe landmarks that project
  }
  const int rounds = std::max(1, opt.keyframes.densify_rounds);
  WindowRejection windows_off;  // the last round's
  for (int round = 0; round < rounds; ++round) {
    if (round > 0) RejectOutliers(in, s, opt, &use, &sigma);
    // Points held up to one similarity (scale and tilt: all frames' inertial
    // data re-estimate them), which is then applied to every point.
    double sim[3] = {1.0, 0.0, 0.0};
    BundleAdjustConfig bc;
    bc.hold_landmarks = true;
    bc.structure_similarity = opt.use_imu ? sim : nullptr;
    const BaOutcome o = BundleAdjust(in, dopt, sigma, use, bc, &s, &res.warnings);
    if (opt.use_imu) {
      const int f0 =
          int(std::find(s.frame_valid.begin(), s.frame_valid.end(), true) - s.frame_valid.begin());
      const Eigen::Vector3d c(s.T_W_B[f0][4], s.T_W_B[f0][5], s.T_W_B[f0][6]);
      for (size_t j = 0; j < s.points.size(); ++j) {
        if (!s.point_valid[j]) continue;
        const Eigen::Vector3d q =
            SimilarityTransformPoint(sim, c, Eigen::Vector3d(s.points[j].data()));
        for (int a = 0; a < 3; ++a) s.points[j][a] = q[a];
      }
      std::ostringstream m;
      m << "densify " << round + 1 << ": structure scale 1 " << std::showpos << sim[0] - 1.0
        << std::noshowpos << ", tilt " << std::hypot(sim[1], sim[2]) * 180.0 / M_PI << " deg";
      Progress(opt, m.str());
    }
    res.ceres_iterations += o.iterations;
    Progress(opt, "densify " + std::to_string(round + 1) + ": all frames, " + o.message);
    if (opt.use_imu) ProgressInertialChi2(in, dopt, s, "densify: ");
    if (!o.usable) return Result<SolveResult>::Fail("solve: Ceres failed: " + o.message);
    RejectOutliers(in, s, opt, &use, &sigma);
    if (opt.use_imu) {
      windows_off = ProgressWindowRejection(opt, RejectImuWindows(in, dopt, &s), "densify: ");
    }
    std::vector<bool> candidate = use;  // inliers, and every observation of an unsolved landmark
    for (size_t i = 0; i < no; ++i) {
      if (!s.point_valid[in.observations[i].landmark_index]) candidate[i] = true;
    }
    const int npts = RefinePoints(in, camera_poses(), s.frame_valid, candidate, sigma,
                                  opt.ba.huber_sigmas, opt.num_threads, &s.points, &s.point_valid);
    Progress(opt, "densify " + std::to_string(round + 1) + ": " + std::to_string(npts) +
                      " landmarks from all frames");
  }
  RejectOutliers(in, s, opt, &use, &sigma);
  res.noise_px = sigma;
  res.timings.push_back({"densify", SecondsSince(t0)});
  WarnWindowRejection(windows_off, "", &res.warnings);
  FinalizeResult(in, opt, linked, use, &res);
  res.timings.push_back({"total", SecondsSince(t_all)});
  return res;
}

}  // namespace pt
