#include "solver/vi_init.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "ceres/ceres.h"
#include "core/frames.h"
#include "imu/preintegration_factor.h"

namespace pt {
namespace {

// Ray constraint of the init (see vi_init.h), 3 residuals (rank 2), a point
// in inverse depth rho (1/m) along its first ray (origin o_f, direction d_f):
//   P = o_f + d_f / rho,   (P - o_k) rho = d_f + rho (o_f - o_k) = m,
//   r = w * d_k x (m / |m|),   o = p + o_off.
// Scale-invariant (an angle, w = f_px / sigma_px makes it pixels / sigma),
// finite at rho = 0 (a point at infinity: pure rotation), and a point cannot
// collapse onto the cameras. Blocks: rho (1), p_f (3), p_k (3).
struct InitRayCost {
  Eigen::Vector3d d_k, d_f, o_off_k, o_off_f;
  double weight;
  template <typename T>
  bool operator()(const T* rho, const T* p_f, const T* p_k, T* r) const {
    using Vec3 = Eigen::Matrix<T, 3, 1>;
    const Vec3 b(p_f[0] - p_k[0] + T(o_off_f[0] - o_off_k[0]),
                 p_f[1] - p_k[1] + T(o_off_f[1] - o_off_k[1]),
                 p_f[2] - p_k[2] + T(o_off_f[2] - o_off_k[2]));
    const Vec3 m = d_f.cast<T>() + rho[0] * b;
    const T n = m.norm();
    if (!(n > T(1e-12))) return false;
    const Vec3 c = d_k.cast<T>().cross(m) / n;
    for (int i = 0; i < 3; ++i) r[i] = T(weight) * c[i];
    return true;
  }
};

// Weak inverse-depth prior: rho ~ 1/d0 with sigma 1/d0 (r = (rho - 1/d0) d0).
struct InitDepthPrior {
  double d0;
  template <typename T>
  bool operator()(const T* rho, T* r) const {
    r[0] = (rho[0] - T(1.0 / d0)) * T(d0);
    return true;
  }
};

// IMU velocity / position rows (see vi_init.h). Blocks: p0, v0, p1, v1, g, ba.
struct InitImuCost {
  Eigen::Matrix3d R_G_Bk;  // rotation of frame k (fixed)
  Eigen::Vector3d dv, dp;
  Eigen::Matrix3d dv_dba, dp_dba;
  double dt;
  Eigen::Matrix<double, 6, 6> sqrt_info;
  template <typename T>
  bool operator()(const T* p0, const T* v0, const T* p1, const T* v1, const T* g, const T* ba,
                  T* r) const {
    using Vec3 = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const Vec3> P0(p0), V0(v0), P1(p1), V1(v1), G(g), BA(ba);
    const Eigen::Matrix<T, 3, 3> Rt = R_G_Bk.transpose().cast<T>();
    const T dtt(dt);
    Eigen::Matrix<T, 6, 1> e;
    e.template head<3>() = Rt * (V1 - V0 - G * dtt) - (dv.cast<T>() + dv_dba.cast<T>() * BA);
    e.template tail<3>() =
        Rt * (P1 - P0 - V0 * dtt - T(0.5) * G * dtt * dtt) - (dp.cast<T>() + dp_dba.cast<T>() * BA);
    Eigen::Map<Eigen::Matrix<T, 6, 1>> out(r);
    out = sqrt_info.cast<T>() * e;
    return true;
  }
};

struct GravityNormCost {
  template <typename T>
  bool operator()(const T* g, T* r) const {
    r[0] = (ceres::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]) - T(kGravity)) / T(1e-3);
    return true;
  }
};

struct VectorPrior3 {
  double inv_sigma;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = x[i] * T(inv_sigma);
    return true;
  }
};

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

FrameWindows PreintegrateFrameWindows(const SolverInput& input, const ImuNoiseParams& noise,
                                      double td_s, const std::vector<std::array<double, 6>>& bias) {
  FrameWindows w;
  const size_t n = input.frames.size();
  w.pim.resize(n > 0 ? n - 1 : 0);
  w.valid.assign(w.pim.size(), false);
  if (!input.has_imu) return w;
  const int64_t td_ns = int64_t(std::llround(td_s * 1e9));
  for (size_t k = 0; k + 1 < n; ++k) {
    const int64_t t0 = input.frames[k].poll_ns + td_ns;
    const int64_t t1 = input.frames[k + 1].poll_ns + td_ns;
    if (t1 <= t0 || !CoversWindow(input.imu.accel, input.imu.gyro, t0, t1)) continue;
    ImuBias b;
    if (!bias.empty()) {
      b.accel = Eigen::Vector3d(bias[k][0], bias[k][1], bias[k][2]);
      b.gyro = Eigen::Vector3d(bias[k][3], bias[k][4], bias[k][5]);
    }
    w.pim[k] = PreintegrateTwoClock(input.imu.accel, input.imu.gyro, t0, t1, b, noise, true);
    w.valid[k] = true;
  }
  return w;
}

Status InitializeStates(const SolverInput& input, const SolveOptions& options, SolveState* state,
                        InitReport* report) {
  if (!input.has_imu) {
    return Status::Fail(
        "initialisation needs the inertial stream (kdi.bin) for the rotations; a vision-only "
        "initialisation is not implemented yet");
  }
  const int nf = int(input.frames.size());
  const int nl = int(input.track_ids.size());
  const FrameWindows win = PreintegrateFrameWindows(input, options.imu_noise, 0.0);

  // 1. Gyro rotations in G.
  std::vector<Eigen::Matrix3d> R(nf, Eigen::Matrix3d::Identity());
  Eigen::Matrix3d last_step = Eigen::Matrix3d::Identity();
  Eigen::Vector3d sum_Rdv = Eigen::Vector3d::Zero();
  double sum_dt = 0;
  for (int k = 0; k + 1 < nf; ++k) {
    if (win.valid[k]) {
      last_step = win.pim[k].dR.matrix();
      sum_Rdv += R[k] * win.pim[k].dv;
      sum_dt += win.pim[k].dt_s;
      ++report->imu_windows;
    } else {
      ++report->uncovered_windows;
    }
    R[k + 1] = R[k] * last_step;
  }
  if (report->imu_windows == 0) {
    return Status::Fail("initialisation: no frame-to-frame window is covered by the IMU samples");
  }
  // Gravity guess: sum R_k dv_k = v_end - v_start - g T ~ -g T.
  Eigen::Vector3d g_G = -sum_Rdv / sum_dt;
  g_G = g_G.normalized() * kGravity;

  // 2. The linear problem.
  std::vector<Eigen::Vector3d> p(nf, Eigen::Vector3d::Zero()), v(nf, Eigen::Vector3d::Zero());
  std::vector<Eigen::Vector3d> P(nl, Eigen::Vector3d::Zero());
  std::vector<bool> has_point(nl, false);
  Eigen::Vector3d ba = Eigen::Vector3d::Zero();
  const double sigma = options.noise_px > 0 ? options.noise_px : options.initial_noise_px;
  const double d0 = options.default_depth_m;

  ceres::Problem::Options popt;
  popt.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(popt);
  // First observation (lowest frame) of every landmark: its ray anchors the point.
  struct RayG {
    Eigen::Vector3d d, o_off;
    bool ok = false;
  };
  std::vector<RayG> rays(input.observations.size());
  std::vector<int> first_obs(nl, -1);
  for (size_t i = 0; i < input.observations.size(); ++i) {
    const Observation& o = input.observations[i];
    const CameraRay ray = input.cameras[o.frame_index].RayFromPixel(o.uv);
    if (!ray.direction_C.allFinite() || !ray.origin_C.allFinite()) continue;
    const SE3d& T_B_C = input.frames[o.frame_index].T_B_C;
    rays[i].d = R[o.frame_index] * (T_B_C.so3() * ray.direction_C);
    rays[i].o_off = R[o.frame_index] * (T_B_C * ray.origin_C);
    rays[i].ok = true;
    const int j = o.landmark_index;
    if (first_obs[j] < 0 || o.frame_index < input.observations[first_obs[j]].frame_index) {
      first_obs[j] = int(i);
    }
  }
  std::vector<double> rho(nl, 1.0 / d0);
  for (size_t i = 0; i < input.observations.size(); ++i) {
    const Observation& o = input.observations[i];
    const int j = o.landmark_index;
    if (!rays[i].ok || first_obs[j] < 0 || int(i) == first_obs[j]) continue;
    const Observation& of = input.observations[first_obs[j]];
    auto* c = new InitRayCost;
    c->d_k = rays[i].d;
    c->o_off_k = rays[i].o_off;
    c->d_f = rays[first_obs[j]].d;
    c->o_off_f = rays[first_obs[j]].o_off;
    c->weight = input.cameras[o.frame_index].f_px() / sigma;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<InitRayCost, 3, 1, 3, 3>(c),
                             new ceres::HuberLoss(3.0), &rho[j], p[of.frame_index].data(),
                             p[o.frame_index].data());
    has_point[j] = true;
  }
  for (int j = 0; j < nl; ++j) {
    if (!has_point[j]) continue;
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<InitDepthPrior, 1, 1>(new InitDepthPrior{d0}), nullptr,
        &rho[j]);
    problem.SetParameterLowerBound(&rho[j], 0, 0.0);
  }
  const bool use_imu_rows = options.use_imu;
  if (use_imu_rows) {
    for (int k = 0; k + 1 < nf; ++k) {
      if (!win.valid[k]) continue;
      const PreintegratedImu& m = win.pim[k];
      auto* c = new InitImuCost;
      c->R_G_Bk = R[k];
      c->dv = m.dv;
      c->dp = m.dp;
      c->dv_dba = m.dv_dba;
      c->dp_dba = m.dp_dba;
      c->dt = m.dt_s;
      try {
        c->sqrt_info = SqrtInformation<6>(Eigen::Matrix<double, 6, 6>(m.cov.block<6, 6>(3, 3)));
      } catch (const std::exception&) {
        delete c;
        continue;
      }
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<InitImuCost, 6, 3, 3, 3, 3, 3, 3>(c),
                               nullptr, p[k].data(), v[k].data(), p[k + 1].data(), v[k + 1].data(),
                               g_G.data(), ba.data());
    }
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<GravityNormCost, 1, 3>(new GravityNormCost), nullptr,
        g_G.data());
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<VectorPrior3, 3, 3>(
                                 new VectorPrior3{1.0 / options.accel_bias_prior_sigma}),
                             nullptr, ba.data());
  }
  if (problem.HasParameterBlock(p[0].data())) problem.SetParameterBlockConstant(p[0].data());

  ceres::Solver::Options sopt;
  sopt.linear_solver_type = ceres::SPARSE_SCHUR;
  if (!ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) &&
      !ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
    sopt.linear_solver_type = ceres::DENSE_SCHUR;
  }
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (int j = 0; j < nl; ++j) {
    if (has_point[j]) ordering->AddElementToGroup(&rho[j], 0);
  }
  for (int k = 0; k < nf; ++k) {
    if (problem.HasParameterBlock(p[k].data())) ordering->AddElementToGroup(p[k].data(), 1);
    if (problem.HasParameterBlock(v[k].data())) ordering->AddElementToGroup(v[k].data(), 1);
  }
  if (problem.HasParameterBlock(g_G.data())) ordering->AddElementToGroup(g_G.data(), 1);
  if (problem.HasParameterBlock(ba.data())) ordering->AddElementToGroup(ba.data(), 1);
  sopt.linear_solver_ordering = ordering;
  sopt.num_threads = std::max(1, options.num_threads);
  sopt.max_num_iterations = 30;
  sopt.minimizer_progress_to_stdout = false;
  sopt.logging_type = ceres::SILENT;

  {
    ceres::Solver::Summary summary;
    ceres::Solve(sopt, &problem, &summary);
    ++report->irls_passes;
    if (summary.termination_type == ceres::FAILURE) {
      return Status::Fail("initialisation: solve failed: " + summary.message);
    }
  }

  // Points from inverse depth (at most 1 km), diagnostics: depth, parallax
  // (angle between the first and the last ray of a point).
  std::vector<double> depths, parallax;
  std::vector<int> last_obs(nl, -1);
  for (size_t i = 0; i < input.observations.size(); ++i) {
    const int j = input.observations[i].landmark_index;
    if (!rays[i].ok) continue;
    if (last_obs[j] < 0 ||
        input.observations[i].frame_index > input.observations[last_obs[j]].frame_index) {
      last_obs[j] = int(i);
    }
  }
  for (int j = 0; j < nl; ++j) {
    if (!has_point[j]) continue;
    const int f = first_obs[j];
    const int kf = input.observations[f].frame_index;
    const double depth = 1.0 / std::max(rho[j], 1e-3);
    P[j] = p[kf] + rays[f].o_off + depth * rays[f].d;
    depths.push_back(depth);
    parallax.push_back(std::acos(std::clamp(rays[f].d.dot(rays[last_obs[j]].d), -1.0, 1.0)) *
                       180.0 / M_PI);
  }
  report->median_depth_m = Median(depths);
  report->parallax_deg = Median(parallax);
  report->gravity_norm = g_G.norm();

  // 3. Into W.
  Eigen::Matrix3d R_W_G = Eigen::Matrix3d::Identity();
  if (use_imu_rows) {
    R_W_G = Eigen::Quaterniond::FromTwoVectors(g_G, Eigen::Vector3d(0, 0, -1)).toRotationMatrix();
  } else {
    report->warnings.push_back(
        "--no-imu: world frame is the first body frame (not gravity-aligned)");
  }
  state->T_W_B.assign(nf, {});
  state->v_W.assign(nf, {});
  state->bias.assign(nf, {});
  state->frame_valid.assign(nf, true);
  for (int k = 0; k < nf; ++k) {
    const SE3d T(SO3d::FromMatrix(R_W_G * R[k]), R_W_G * p[k]);
    T.WriteData(state->T_W_B[k].data());
    const Eigen::Vector3d vw = R_W_G * v[k];
    for (int i = 0; i < 3; ++i) {
      state->v_W[k][i] = vw[i];
      state->bias[k][i] = ba[i];
      state->bias[k][3 + i] = 0.0;
    }
  }
  state->points.assign(nl, {});
  state->point_valid.assign(nl, false);
  for (int j = 0; j < nl; ++j) {
    if (!has_point[j] || !P[j].allFinite()) continue;
    const Eigen::Vector3d pw = R_W_G * P[j];
    for (int i = 0; i < 3; ++i) state->points[j][i] = pw[i];
    state->point_valid[j] = true;
  }
  state->td_s = 0.0;
  return Status::Ok();
}

}  // namespace pt
