#include "solver/residuals.h"

#include <cstdlib>
#include <string>
#include <iostream>

#include "lie/manifold.h"

namespace pt {

bool ReprojectionCostAnalytic::Evaluate(double const* const* parameters, double* residuals,
                                        double** jacobians) const {
  const SE3d T_W_B = SE3d::FromData(parameters[0]);
  const Eigen::Map<const Eigen::Vector3d> p_W(parameters[1]);
  const Eigen::Matrix3d R_B_W = T_W_B.so3().inverse().matrix();
  const Eigen::Vector3d p_B = R_B_W * (p_W - T_W_B.translation());
  const Eigen::Matrix3d R_C_B = T_C_B_.so3().matrix();
  const Eigen::Vector3d p_C = R_C_B * p_B + T_C_B_.translation();
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> J_uv_p;
  if (!camera_->Project(p_C, &uv, jacobians ? &J_uv_p : nullptr)) return false;
  residuals[0] = (uv.x() - uv_.x()) * inv_sigma_;
  residuals[1] = (uv.y() - uv_.y()) * inv_sigma_;
  if (!jacobians) return true;
  const Eigen::Matrix<double, 2, 3> J_r_pB = inv_sigma_ * J_uv_p * R_C_B;
  if (jacobians[0]) {
    Eigen::Matrix<double, 2, 6> J_tan;
    J_tan.leftCols<3>() = -J_r_pB;
    J_tan.rightCols<3>() = J_r_pB * SO3d::hat(p_B);
    Eigen::Matrix<double, 6, 7, Eigen::RowMajor> M;
    SE3Manifold().MinusJacobian(parameters[0], M.data());
    Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J0(jacobians[0]);
    J0 = J_tan * M;
  }
  if (jacobians[1]) {
    Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J1(jacobians[1]);
    J1 = J_r_pB * R_B_W;
  }
  return true;
}

bool ReprojectionSimilarityCost::Evaluate(double const* const* parameters, double* residuals,
                                          double** jacobians) const {
  const double* x = parameters[1];
  const Eigen::Vector3d q = SimilarityTransformPoint(x, c_, p_);
  const double* inner_params[2] = {parameters[0], q.data()};
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> G;
  double* inner_jac[2] = {jacobians ? jacobians[0] : nullptr,
                          (jacobians && jacobians[1]) ? G.data() : nullptr};
  if (!inner_.Evaluate(inner_params, residuals, jacobians ? inner_jac : nullptr)) return false;
  if (jacobians && jacobians[1]) {
    const Eigen::Vector3d w(x[1], x[2], 0.0);
    const Eigen::Vector3d Rd = SO3d::exp(w) * (p_ - c_);
    Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(jacobians[1]);
    J.col(0) = G * Rd;
    J.rightCols<2>() =
        -G * SO3d::hat(x[0] * Rd) * SO3d::leftJacobian(w).leftCols<2>();
  }
  return true;
}

void LogCeresSummary(const char* stage, const ceres::Solver::Summary& summary) {
  const char* env = std::getenv("PUPILTRACK_CERES_REPORT");
  if (env == nullptr) return;
  std::cerr << "=== Ceres: " << stage << " ===\n" << summary.FullReport() << "\n";
  if (std::string(env) == "iterations") {
    // Each iteration: cost, its change, the step's norm, the trust region
    // radius, the linear solver's time and whether the step was taken.
    for (const ceres::IterationSummary& it : summary.iterations) {
      std::cerr << "  iter " << it.iteration << " cost " << it.cost << " change " << it.cost_change
                << " |step| " << it.step_norm << " radius " << it.trust_region_radius
                << " linear " << it.linear_solver_iterations << " in " << it.step_solver_time_in_seconds
                << " s" << (it.step_is_successful ? "" : " (rejected)") << "\n";
    }
  }
}

}  // namespace pt
