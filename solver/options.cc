#include "solver/options.h"

#include <cmath>
#include <sstream>

namespace pt {
namespace {

// Appends "name = value (must be cond)" to *why for the first failing check.
class Checker {
 public:
  explicit Checker(std::string* why) : why_(why) {}
  void Require(bool ok, const char* name, double value, const char* cond) {
    if (ok || failed_) return;
    failed_ = true;
    if (why_) {
      std::ostringstream m;
      m << "SolveOptions::" << name << " = " << value << " (must be " << cond << ")";
      *why_ = m.str();
    }
  }
  bool ok() const { return !failed_; }

 private:
  std::string* why_;
  bool failed_ = false;
};

bool Finite(double x) { return std::isfinite(x); }

}  // namespace

SolverInputOptions SolveOptions::LoadOptions() const {
  SolverInputOptions io;
  io.lens.camera.pupil_shift = input.pupil_shift;
  io.lens.fixed_focus = input.fixed_focus;
  io.load_imu = use_imu;  // --no-imu: kdi.bin is not read at all
  io.tracks_path = input.tracks_path;
  return io;
}

bool SolveOptions::Check(std::string* why) const {
  Checker c(why);
  c.Require(num_threads >= 0, "num_threads", num_threads, ">= 0; 0 and 1: one thread");
  c.Require(ceres_threads >= 0, "ceres_threads", ceres_threads, ">= 0; 0 and 1: one thread");
  c.Require(Finite(init.default_depth_m) && init.default_depth_m > 0, "init.default_depth_m",
            init.default_depth_m, "> 0");
  c.Require(Finite(init.restart_above_sigmas) && init.restart_above_sigmas >= 0,
            "init.restart_above_sigmas", init.restart_above_sigmas, ">= 0");
  c.Require(Finite(model.noise_px) && model.noise_px >= 0, "model.noise_px", model.noise_px,
            ">= 0; 0: estimated");
  c.Require(Finite(model.initial_noise_px) && model.initial_noise_px > 0, "model.initial_noise_px",
            model.initial_noise_px, "> 0");
  c.Require(Finite(model.accel_bias_prior_sigma) && model.accel_bias_prior_sigma > 0,
            "model.accel_bias_prior_sigma", model.accel_bias_prior_sigma, "> 0");
  c.Require(Finite(model.gyro_bias_prior_sigma) && model.gyro_bias_prior_sigma > 0,
            "model.gyro_bias_prior_sigma", model.gyro_bias_prior_sigma, "> 0");
  c.Require(Finite(model.td_prior_sigma_s) && model.td_prior_sigma_s > 0, "model.td_prior_sigma_s",
            model.td_prior_sigma_s, "> 0");
  c.Require(Finite(ba.huber_sigmas) && ba.huber_sigmas > 0, "ba.huber_sigmas", ba.huber_sigmas,
            "> 0");
  c.Require(Finite(ba.imu_cauchy_chi2) && ba.imu_cauchy_chi2 >= 0, "ba.imu_cauchy_chi2",
            ba.imu_cauchy_chi2, ">= 0; 0: no loss");
  c.Require(Finite(ba.first_solve_imu_cauchy_chi2) && ba.first_solve_imu_cauchy_chi2 >= 0,
            "ba.first_solve_imu_cauchy_chi2", ba.first_solve_imu_cauchy_chi2, ">= 0; 0: no loss");
  c.Require(ba.max_iterations >= 0, "ba.max_iterations", ba.max_iterations, ">= 0");
  c.Require(Finite(ba.function_tolerance) && ba.function_tolerance >= 0, "ba.function_tolerance",
            ba.function_tolerance, ">= 0");
  c.Require(Finite(ba.gradient_tolerance) && ba.gradient_tolerance >= 0, "ba.gradient_tolerance",
            ba.gradient_tolerance, ">= 0");
  c.Require(Finite(ba.parameter_tolerance) && ba.parameter_tolerance >= 0, "ba.parameter_tolerance",
            ba.parameter_tolerance, ">= 0");
  c.Require(Finite(outliers.threshold) && outliers.threshold > 0, "outliers.threshold",
            outliers.threshold, "> 0");
  c.Require(outliers.rounds >= 0, "outliers.rounds", outliers.rounds, ">= 0; 0 and 1: one round");
  c.Require(outliers.min_observations_per_frame >= 0, "outliers.min_observations_per_frame",
            outliers.min_observations_per_frame, ">= 0");
  c.Require(outliers.min_inlier_fraction >= 0 && outliers.min_inlier_fraction <= 1,
            "outliers.min_inlier_fraction", outliers.min_inlier_fraction, "in [0, 1]");
  c.Require(outliers.degraded_inlier_fraction >= 0 && outliers.degraded_inlier_fraction <= 1,
            "outliers.degraded_inlier_fraction", outliers.degraded_inlier_fraction, "in [0, 1]");
  c.Require(imu_noise_estimation.iterations >= 0, "imu_noise_estimation.iterations",
            imu_noise_estimation.iterations, ">= 0");
  c.Require(Finite(imu_noise_estimation.tolerance) && imu_noise_estimation.tolerance >= 0,
            "imu_noise_estimation.tolerance", imu_noise_estimation.tolerance, ">= 0");
  c.Require(Finite(imu_noise_estimation.scale_min) && imu_noise_estimation.scale_min > 0,
            "imu_noise_estimation.scale_min", imu_noise_estimation.scale_min, "> 0");
  c.Require(Finite(imu_noise_estimation.scale_max) &&
                imu_noise_estimation.scale_max >= imu_noise_estimation.scale_min,
            "imu_noise_estimation.scale_max", imu_noise_estimation.scale_max, ">= scale_min");
  c.Require(keyframes.stride >= 0, "keyframes.stride", keyframes.stride, ">= 0; 0: automatic");
  c.Require(keyframes.auto_frames >= 0, "keyframes.auto_frames", keyframes.auto_frames, ">= 0");
  c.Require(Finite(keyframes.track_span) && keyframes.track_span > 0, "keyframes.track_span",
            keyframes.track_span, "> 0");
  c.Require(keyframes.densify_rounds >= 0, "keyframes.densify_rounds", keyframes.densify_rounds,
            ">= 0; 0 and 1: one round");
  return c.ok();
}

}  // namespace pt
