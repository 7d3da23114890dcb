#include "solver/solve_frames.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "solver/bundle_adjust.h"
#include "solver/finalize.h"
#include "solver/frame_windows.h"
#include "solver/imu_weights.h"
#include "solver/outliers.h"
#include "solver/resect.h"
#include "solver/vi_init.h"

namespace pt {

namespace {

// The progress line of the initialisation's figures.
void ProgressInit(const SolveOptions& opt, const InitReport& init) {
  std::ostringstream m;
  m << "init: vision ray sigma " << init.vision_sigma_px << " px (robust)";
  if (opt.use_imu) {
    m << ", joint " << init.joint_sigma_px << " px; " << init.imu_windows << " IMU windows ("
      << init.uncovered_windows << " not covered), scale " << init.scale << ", |g| "
      << init.gravity_norm << ", b_a " << init.accel_bias.transpose() << " m/s^2";
  }
  m << ", median depth " << init.median_depth_m << " m, median parallax " << init.parallax_deg
    << " deg";
  Progress(opt, m.str());
}

}  // namespace

Result<SolveResult> SolveEveryFrame(const SolverInput& in, const SolveOptions& opt) {
  SolveResult res;
  const auto t_all = SolveClock::now();
  const int nf = int(in.frames.size());
  const size_t no = in.observations.size();
  for (const auto& w : in.warnings) res.warnings.push_back(w);
  if (opt.use_imu && !in.has_imu) {
    return Result<SolveResult>::Fail("solve: the shot has no inertial stream; use --no-imu");
  }

  // Initialisation.
  auto t0 = SolveClock::now();
  Progress(opt, opt.use_imu ? "init: gyro rotations, vision structure, inertial alignment"
                            : "init: vision only (chained rotations, ray bundle adjustment)");
  InitReport init;
  SolveState& s = res.state;
  const Status st = InitializeStates(in, opt, &s, &init);
  if (!st.ok()) return Result<SolveResult>::Fail(st.error());
  for (const auto& w : init.warnings) res.warnings.push_back(w);
  res.timings.push_back({"init", SecondsSince(t0)});
  ProgressInit(opt, init);
  if (init.parallax_deg < 0.5) {
    res.warnings.push_back("little parallax (median " + std::to_string(init.parallax_deg) +
                           " deg): depths and translation are weakly observed");
  }

  // Frames that cannot be solved: no IMU link and too few observations.
  std::vector<int> nobs_frame(nf, 0);
  for (const auto& o : in.observations) ++nobs_frame[o.frame_index];
  const std::vector<bool> linked = ImuLinked(in, opt);
  res.frames.resize(nf);
  for (int k = 0; k < nf; ++k) {
    res.frames[k].frame = in.frames[k].frame;
    if (nobs_frame[k] < opt.outliers.min_observations_per_frame && !linked[k]) {
      s.frame_valid[k] = false;
      res.frames[k].note = "too few observations and no inertial link";
    }
  }

  // Frames the inertial chain does not reach from their predecessor (the
  // last frame; after a gap): resected on the init's points (solver/resect.h).
  if (opt.use_imu) {
    const FrameWindows w =
        PreintegrateFrameWindows(in, opt.model.imu_noise, s.td_s, WindowBiases(s));
    std::vector<bool> needs(nf, false);
    for (int k = 1; k < nf; ++k) needs[k] = !w.valid[k - 1];
    const ResectOutcome ro = ResectFrames(in, opt, needs, init.joint_sigma_px, &s);
    if (ro.frames_tried > 0) {
      Progress(opt, "resection of the frames without a preceding IMU window: " +
                        std::to_string(ro.frames_replaced) + " of " +
                        std::to_string(ro.frames_tried) + " replaced");
      for (const auto& l : ro.lines) Progress(opt, "resection: " + l);
    }
  }

  // Observations usable at the initial state.
  std::vector<Eigen::Vector2d> r;
  std::vector<bool> ok;
  ComputeResiduals(in, s, &r, &ok);
  std::vector<bool> use = ok;

  double sigma = opt.model.StartNoisePx();
  // Stage 1: solve from the initialisation (the outlier rounds below rebuild
  // the problem, i.e. relinearise the preintegration at the new biases and td).
  t0 = SolveClock::now();
  for (int pass = 0; pass < 1; ++pass) {
    // Robust on the inertial windows (SolveOptions::first_solve_imu_cauchy_chi2):
    // one window far off must not bend the whole first solve.
    SolveOptions first_opt = opt;
    first_opt.ba.imu_cauchy_chi2 = opt.ba.first_solve_imu_cauchy_chi2;
    const BaOutcome o =
        BundleAdjust(in, first_opt, sigma, use, BundleAdjustConfig{}, &s, &res.warnings);
    res.ceres_iterations += o.iterations;
    Progress(opt, "solve " + std::to_string(pass + 1) + ": " + o.message);
    if (!o.usable) return Result<SolveResult>::Fail("solve: Ceres failed: " + o.message);
    ComputeResiduals(in, s, &r, &ok);
    for (size_t i = 0; i < no; ++i) use[i] = use[i] && ok[i];
  }
  res.timings.push_back({"bundle_adjustment", SecondsSince(t0)});

  // Stage 2: outlier rejection rounds, then (IMU noise estimation) re-solves
  // at the estimated noise until the factors settle (solver/imu_weights.h).
  // Every solve from the last outlier round on may be the final one: each
  // computes the covariance.
  t0 = SolveClock::now();
  BaOutcome last;
  const int rounds = std::max(1, opt.outliers.rounds);
  const bool vce = opt.use_imu && opt.imu_noise_estimation.enabled;
  WindowRejection windows_off;  // the last round's
  ImuNoiseScale scale;          // factors of the next solve
  VceUpdate est;                // the estimate from the last solve
  SolveOptions ropt = opt;      // opt with the scaled IMU noise
  for (int round = 0; round < rounds + (vce ? std::max(0, opt.imu_noise_estimation.iterations) : 0);
       ++round) {
    if (round < rounds) {
      if (opt.use_imu) ProgressInertialChi2(in, ropt, s, "");
      RejectOutliers(in, s, opt, &use, &sigma);
      if (opt.use_imu)
        windows_off = ProgressWindowRejection(opt, RejectImuWindows(in, ropt, &s), "");
    } else if (!est.ok ||
               (std::abs(est.scale.accel / scale.accel - 1.0) <
                    opt.imu_noise_estimation.tolerance &&
                std::abs(est.scale.gyro / scale.gyro - 1.0) < opt.imu_noise_estimation.tolerance)) {
      break;  // settled: the last solve's noise is the estimate
    }
    if (est.ok) scale = est.scale;
    ropt.model.imu_noise = ScaledImuNoise(opt.model.imu_noise, scale);
    // Estimated from the last outlier round on (the final inliers; each
    // estimate needs the whole marginal covariance).
    VceSums sums;
    const bool estimate = vce && round + 1 >= rounds;
    BundleAdjustConfig bc;
    bc.covariance = round + 1 >= rounds && opt.ba.compute_covariance;
    bc.vce = estimate ? &sums : nullptr;
    last = BundleAdjust(in, ropt, sigma, use, bc, &s, &res.warnings);
    res.ceres_iterations += last.iterations;
    Progress(opt, "re-solve " + std::to_string(round + 1) + ": " + last.message);
    if (!last.usable) return Result<SolveResult>::Fail("solve: Ceres failed: " + last.message);
    if (estimate && sums.blocks > 0) {
      est = UpdateVarianceFactors(scale, sums, opt.imu_noise_estimation.scale_min,
                                  opt.imu_noise_estimation.scale_max);
      Progress(opt, "IMU noise variance factors (solved with accel " + std::to_string(scale.accel) +
                        ", gyro " + std::to_string(scale.gyro) + "): " + DescribeVceUpdate(est));
    } else if (estimate) {
      est = VceUpdate{};
    }
  }
  res.imu_noise_estimated = vce && est.ok;
  res.imu_noise_scale_accel = scale.accel;
  res.imu_noise_scale_gyro = scale.gyro;
  res.imu_noise_scale_rel_sigma_accel = est.rel_sigma.accel;
  res.imu_noise_scale_rel_sigma_gyro = est.rel_sigma.gyro;
  if (est.ok) {
    res.imu_noise_estimate_accel = est.scale.accel;
    res.imu_noise_estimate_gyro = est.scale.gyro;
  }
  res.timings.push_back({"outliers_and_resolve", SecondsSince(t0)});
  res.final_cost = last.cost;
  res.uncertainty = last.uncertainty;
  res.noise_px = sigma;

  WarnWindowRejection(windows_off, "", &res.warnings);
  FinalizeResult(in, opt, linked, use, &res);
  res.timings.push_back({"total", SecondsSince(t_all)});
  return res;
}

}  // namespace pt
