// The initialisation's stages A-C (solver/init_stages.h, vi_init.h steps
// 2-4) and the ray helpers they share with InitializeStates.
#include "solver/init_stages.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "ceres/ceres.h"
#include "imu/preintegration_factor.h"
#include "lie/so3.h"
#include "solver/init_costs.h"
#include "solver/median.h"
#include "solver/ordering.h"
#include "solver/residuals.h"
#include "solver/vision_seed.h"

namespace pt {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// Observation i usable as a ray constraint against its landmark's first ray.
bool IsConstraint(const SolverInput& in, const Rays& rays, size_t i) {
  const int j = in.observations[i].landmark_index;
  const int f = rays.first_obs[j];
  return rays.ok[i] && f >= 0 && int(i) != f &&
         in.observations[i].frame_index != in.observations[f].frame_index;
}

RayGeometry Geometry(const SolverInput& in, const Rays& rays, size_t i, double sigma_px) {
  const int f = rays.first_obs[in.observations[i].landmark_index];
  RayGeometry g;
  g.d_Bf = rays.d_B[f];
  g.o_Bf = rays.o_B[f];
  g.d_Bk = rays.d_B[i];
  g.o_Bk = rays.o_B[i];
  g.weight = in.cameras[in.observations[i].frame_index].f_px() / sigma_px;
  return g;
}

// Robust per-axis sigma (px) of the ray residuals of the landmarks in
// `use` with rotations R and positions p: sigma = sqrt(median(e^2) / (2 ln 2)), e^2 the squared ray
// residual of a constraint (two degrees of freedom), since for per-axis
// Gaussian noise e^2 / sigma^2 ~ chi^2(2), whose median is 2 ln 2. The
// median keeps the outliers of a real track set (2 % at 5-50 px in our
// shots; a capped RMS read 2.3 px on a 0.3 px handheld) out of the figure
// the init's checks compare with the track noise.
double RayRobustSigmaPx(const SolverInput& in, const Rays& rays, const std::vector<Mat3>& R,
                        const std::vector<Vec3>& p, const std::vector<double>& rho,
                        const std::vector<bool>& use) {
  std::vector<double> e2s;
  e2s.reserve(in.observations.size());
  for (size_t i = 0; i < in.observations.size(); ++i) {
    if (!IsConstraint(in, rays, i)) continue;
    const Observation& o = in.observations[i];
    if (!use[o.landmark_index]) continue;
    const int kf = in.observations[rays.first_obs[o.landmark_index]].frame_index;
    const RayGeometry g = Geometry(in, rays, i, 1.0);
    double r[3];
    if (!RayAngleResidual<double>(R[kf], R[o.frame_index], g.d_Bf, g.o_Bf, g.d_Bk, g.o_Bk,
                                  rho[o.landmark_index], p[kf].data(), p[o.frame_index].data(),
                                  g.weight, r)) {
      continue;
    }
    e2s.push_back(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  }
  if (e2s.empty()) return 0.0;
  return std::sqrt(MedianOf(e2s) / (2.0 * std::log(2.0)));
}

namespace {

// The weak depth prior (InitDepthPrior) and the inverse-depth floor on every
// point that has a constraint.
void AddDepthPriors(const std::vector<bool>& has_point, double d0, std::vector<double>* rho,
                    ceres::Problem* problem) {
  for (size_t j = 0; j < has_point.size(); ++j) {
    if (!has_point[j]) continue;
    problem->AddResidualBlock(
        new ceres::AutoDiffCostFunction<InitDepthPrior, 1, 1>(new InitDepthPrior{d0}), nullptr,
        &(*rho)[j]);
    problem->SetParameterLowerBound(&(*rho)[j], 0, kMinRho);
  }
}

}  // namespace

// ~290 lines on purpose: stages A, B and C (vi_init.h) work on the one
// solution (R, p, v, rho, g_G, b_a) in turn, each with its own Ceres problem
// over the same arrays, and stage C's quality check restores stage B's
// values; as functions they would pass the same ten references each. The
// stages are marked by their comments.
Status RunStages(const SolverInput& input, const SolveOptions& options, const Rays& rays,
                 const std::vector<bool>& has_point, const std::vector<int>& nobs_frame,
                 const FrameWindows& win, const GyroChain& chain, InitSolution* sol) {
  const bool imu = options.use_imu;
  const int nf = int(input.frames.size());
  const int nl = int(input.track_ids.size());
  const double sigma = options.model.StartNoisePx();
  const double d0 = options.init.default_depth_m;
  InitReport* rep = &sol->rep;
  std::vector<Mat3>& R = sol->R;
  sol->p.assign(nf, Vec3::Zero());
  sol->rho.assign(nl, 1.0 / d0);
  sol->v.assign(nf, Vec3::Zero());
  std::vector<Vec3>& p = sol->p;
  std::vector<double>& rho = sol->rho;
  std::vector<Vec3>& v = sol->v;
  Vec3& ba = sol->ba;
  Vec3& g_G = sol->g_G;
  ba.setZero();
  g_G = Vec3(0, 0, -kGravity);
  // Stage A: vision structure (rotations fixed, or per-frame rotation
  // corrections without the IMU).
  std::vector<Vec3> phi(nf, Vec3::Zero());
  if (!imu) {
    std::string how;
    VisionSeed seed(input, rays, sigma, options, &has_point);
    const std::vector<Mat3> chain = R;
    if (seed.Run(chain, &R, &p, &rho, d0, &how)) {
      rep->vision_seed = "incremental: " + how;
    } else {
      rep->vision_seed = "rotation only: " + how;
      rep->warnings.push_back("--no-imu init: " + how +
                              "; positions seeded at zero (rotation-only seed)");
    }
  }
  const double huber = 3.0;
  {
    ceres::Problem::Options popt;
    popt.loss_function_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(popt);
    ForEachConstraint(input, rays, [&](size_t i, int j, int kf, int k) {
      if (!has_point[j]) return;  // not in the init's subset (InitLandmarkSubset)
      const RayGeometry g = Geometry(input, rays, i, sigma);
      if (imu) {
        problem.AddResidualBlock(new InitRayCostAnalytic(InitRayCost{g, R[kf], R[k]}),
                                 new ceres::HuberLoss(huber), &rho[j], p[kf].data(), p[k].data());
      } else {
        problem.AddResidualBlock(new InitRayRotCostAnalytic(InitRayRotCost{g, R[kf], R[k]}),
                                 new ceres::HuberLoss(huber), &rho[j], p[kf].data(), p[k].data(),
                                 phi[kf].data(), phi[k].data());
      }
    });
    AddDepthPriors(has_point, d0, &rho, &problem);
    if (problem.NumResidualBlocks() == 0) {
      return Status::Fail("initialisation: no track is seen in two frames");
    }
    if (problem.HasParameterBlock(p[0].data())) problem.SetParameterBlockConstant(p[0].data());
    if (!imu && problem.HasParameterBlock(phi[0].data())) {
      problem.SetParameterBlockConstant(phi[0].data());
    }
    ceres::Solver::Options so = SchurOptions(options, imu ? 50 : 150);
    std::vector<double*> e, f;
    for (int j = 0; j < nl; ++j) {
      if (has_point[j]) e.push_back(&rho[j]);
    }
    for (int k = 0; k < nf; ++k) {
      f.push_back(p[k].data());
      f.push_back(phi[k].data());
    }
    so.linear_solver_ordering = DeterministicOrdering(problem, e, f);
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    LogCeresSummary("init: vision stage A", summary);
    if (summary.termination_type == ceres::FAILURE) {
      return Status::Fail("initialisation (vision stage): " + summary.message);
    }
    if (!imu) {
      for (int k = 0; k < nf; ++k) R[k] = R[k] * SO3d::exp(phi[k]).matrix();
    }
  }
  rep->vision_sigma_px = RayRobustSigmaPx(input, rays, R, p, rho, has_point);

  if (imu) {
    // Stage B: inertial alignment of the up-to-scale vision positions.
    std::vector<double> depths;
    for (int j = 0; j < nl; ++j) {
      if (has_point[j] && rho[j] > 1e-6) depths.push_back(1.0 / rho[j]);
    }
    const double med_depth = depths.empty() ? d0 : MedianOf(depths);
    const double sigma_tie = 1e-3 * med_depth;
    g_G = -chain.sum_Rdv / chain.sum_dt;  // sum R_k dv_k = v_end - v_start - g T ~ -g T
    if (!(g_G.norm() > 1e-6)) g_G = Vec3(0, 0, -1);
    g_G = g_G.normalized() * kGravity;
    double scale = 1.0;
    std::vector<Vec3> pb(nf, Vec3::Zero());
    ceres::Problem problem;
    std::vector<bool> in_b(nf, false);
    std::vector<bool> use_win = win.valid;  // less the far-off windows found below
    std::vector<std::pair<int, ceres::ResidualBlockId>> win_blocks;
    for (int k = 0; k + 1 < nf; ++k) {
      if (!win.valid[k]) continue;
      ceres::CostFunction* cost = MakeInitImuCost(R[k], win.pim[k]);
      if (cost == nullptr) continue;
      win_blocks.emplace_back(
          k, problem.AddResidualBlock(cost, nullptr, pb[k].data(), v[k].data(), pb[k + 1].data(),
                                      v[k + 1].data(), g_G.data(), ba.data()));
      in_b[k] = in_b[k + 1] = true;
    }
    int ties = 0;
    for (int k = 1; k < nf; ++k) {
      if (!in_b[k] || nobs_frame[k] < 8) continue;
      pb[k] = p[k];
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<InitScaleTieCost, 3, 3, 1>(
                                   new InitScaleTieCost{p[k], 1.0 / sigma_tie}),
                               nullptr, pb[k].data(), &scale);
      ++ties;
    }
    if (in_b[0]) problem.SetParameterBlockConstant(pb[0].data());
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<VectorPrior<3>, 3, 3>(
            new VectorPrior<3>{Vec3::Constant(1.0 / options.model.accel_bias_prior_sigma)}),
        nullptr, ba.data());
    if (ties > 0) {
      // Weak: the vision scale is set by the depth prior, s = 1 +- 3.
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ScalePrior, 1, 1>(new ScalePrior),
                               nullptr, &scale);
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    if (!ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) &&
        !ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
      so.linear_solver_type = ceres::DENSE_QR;
    }
    so.max_num_iterations = 50;
    so.num_threads = std::max(1, options.ceres_threads);
    so.logging_type = ceres::SILENT;
    {
      std::vector<double*> f;
      for (int k = 0; k < nf; ++k) {
        f.push_back(pb[k].data());
        f.push_back(v[k].data());
      }
      f.push_back(g_G.data());
      f.push_back(ba.data());
      f.push_back(&scale);
      so.linear_solver_ordering = DeterministicOrdering(problem, {}, f);
    }
    // Linear least squares first (g free: the global minimum), then with
    // |g| = 9.80665 from there.
    ceres::ResidualBlockId gravity_block = nullptr;
    auto align = [&]() -> Status {
      for (int phase = 0; phase < 2; ++phase) {
        if (phase == 0 && gravity_block != nullptr) {
          problem.RemoveResidualBlock(gravity_block);
          gravity_block = nullptr;
        }
        if (phase == 1) {
          gravity_block = problem.AddResidualBlock(
              new ceres::AutoDiffCostFunction<GravityNormCost, 1, 3>(new GravityNormCost), nullptr,
              g_G.data());
        }
        ceres::Solver::Summary summary;
        ceres::Solve(so, &problem, &summary);
        LogCeresSummary("init: inertial alignment B", summary);
        if (summary.termination_type == ceres::FAILURE) {
          return Status::Fail("initialisation (inertial alignment): " + summary.message);
        }
        if (phase == 0) rep->gravity_norm = g_G.norm();
      }
      return Status::Ok();
    };
    if (Status st = align(); !st.ok()) return st;
    {
      // Far-off windows (issue 13: an accelerometer glitch): a window's
      // chi-square (6 dof, whitened velocity / position rows) over
      // kInitWindowRejectFactor x the median over the windows (scale-free:
      // the IMU noise may be 5x its datasheet here) is left out, here and in
      // stage C, and the alignment solved again. The factor is chi-square_6
      // at 1 - 1e-6 over its median (38.26 / 5.348).
      constexpr double kInitWindowRejectFactor = 7.15;
      std::vector<double> chi(win_blocks.size(), 0.0);
      for (size_t i = 0; i < win_blocks.size(); ++i) {
        double cost = 0;
        problem.EvaluateResidualBlock(win_blocks[i].second, false, &cost, nullptr, nullptr);
        chi[i] = 2.0 * cost;
      }
      std::vector<double> sorted = chi;
      double med = 0;
      if (sorted.size() >= 8) {
        std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
        med = sorted[sorted.size() / 2];
      }
      std::vector<int> off;
      for (size_t i = 0; i < win_blocks.size() && med > 0; ++i) {
        if (chi[i] > kInitWindowRejectFactor * med) {
          problem.RemoveResidualBlock(win_blocks[i].second);
          use_win[win_blocks[i].first] = false;
          off.push_back(win_blocks[i].first);
          if (win_blocks[i].first < int(sol->window_off.size())) {
            sol->window_off[win_blocks[i].first] = true;
          }
        }
      }
      if (!off.empty()) {
        std::string m = "init: " + std::to_string(off.size()) +
                        " IMU windows far off in the inertial alignment (chi-square over " +
                        std::to_string(kInitWindowRejectFactor) + " x the median) left out: frames";
        for (size_t i = 0; i < off.size() && i < 10; ++i) {
          m += " " + std::to_string(input.frames[off[i]].frame) + "-" +
               std::to_string(input.frames[off[i] + 1].frame);
        }
        rep->warnings.push_back(m);
        if (Status st = align(); !st.ok()) return st;
      }
    }
    if (!(scale > 1e-3) || !std::isfinite(scale)) {
      rep->warnings.push_back("init: inertial alignment found no positive scale (" +
                              std::to_string(scale) + "); the vision scale is kept");
      scale = 1.0;
    }
    const double s = scale;
    rep->scale = s;
    // Scaled vision solution; frames without a tie take the aligned values.
    for (int k = 0; k < nf; ++k) p[k] = in_b[k] ? pb[k] : Vec3(s * p[k]);
    for (int j = 0; j < nl; ++j) rho[j] /= s;

    // Stage C: joint refinement, rotations fixed.
    const std::vector<Vec3> pB = p, vB = v;
    const Vec3 gB = g_G, baB = ba;
    const std::vector<double> rhoB = rho;
    ceres::Problem::Options popt;
    popt.loss_function_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem joint(popt);
    ForEachConstraint(input, rays, [&](size_t i, int j, int kf, int k) {
      if (!has_point[j]) return;  // not in the init's subset (InitLandmarkSubset)
      joint.AddResidualBlock(
          new InitRayCostAnalytic(InitRayCost{Geometry(input, rays, i, sigma), R[kf], R[k]}),
          new ceres::HuberLoss(huber), &rho[j], p[kf].data(), p[k].data());
    });
    AddDepthPriors(has_point, d0, &rho, &joint);
    for (int k = 0; k + 1 < nf; ++k) {
      if (!use_win[k]) continue;
      ceres::CostFunction* cost = MakeInitImuCost(R[k], win.pim[k]);
      if (cost == nullptr) continue;
      joint.AddResidualBlock(cost, nullptr, p[k].data(), v[k].data(), p[k + 1].data(),
                             v[k + 1].data(), g_G.data(), ba.data());
    }
    joint.AddResidualBlock(
        new ceres::AutoDiffCostFunction<GravityNormCost, 1, 3>(new GravityNormCost), nullptr,
        g_G.data());
    joint.AddResidualBlock(new ceres::AutoDiffCostFunction<VectorPrior<3>, 3, 3>(new VectorPrior<3>{
                               Vec3::Constant(1.0 / options.model.accel_bias_prior_sigma)}),
                           nullptr, ba.data());
    if (joint.HasParameterBlock(p[0].data())) joint.SetParameterBlockConstant(p[0].data());
    ceres::Solver::Options jo = SchurOptions(options, 30);
    std::vector<double*> e, f;
    for (int j = 0; j < nl; ++j) {
      if (has_point[j]) e.push_back(&rho[j]);
    }
    for (int k = 0; k < nf; ++k) {
      f.push_back(p[k].data());
      f.push_back(v[k].data());
    }
    f.push_back(g_G.data());
    f.push_back(ba.data());
    jo.linear_solver_ordering = DeterministicOrdering(joint, e, f);
    ceres::Solver::Summary js;
    ceres::Solve(jo, &joint, &js);
    LogCeresSummary("init: joint stage C", js);
    rep->joint_sigma_px = RayRobustSigmaPx(input, rays, R, p, rho, has_point);
    const bool bad = js.termination_type == ceres::FAILURE || !g_G.allFinite() ||
                     rep->joint_sigma_px > 1.5 * rep->vision_sigma_px + 0.5 * sigma;
    if (bad) {
      rep->joint_rejected = true;
      rep->warnings.push_back("init: joint visual-inertial refinement rejected (ray sigma " +
                              std::to_string(rep->joint_sigma_px) + " px vs " +
                              std::to_string(rep->vision_sigma_px) +
                              " px after the vision stage); using the inertial alignment");
      p = pB;
      v = vB;
      g_G = gB;
      ba = baB;
      rho = rhoB;
    }
  }
  return Status::Ok();
}

}  // namespace pt
