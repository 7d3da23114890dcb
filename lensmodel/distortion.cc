#include "lensmodel/distortion.h"

#include <algorithm>
#include <cmath>

namespace pt {

namespace {

double CorrectionDet(double r, double angle, const DistortionCoeffs& k) {
  const Eigen::Vector2d d(r * std::cos(angle), r * std::sin(angle));
  return CorrectDistortionJacobian(d, k).determinant();
}

}  // namespace

double ValidRadius(const DistortionCoeffs& k, double cap) {
  double valid = cap;
  for (int a = 0; a < kValidRadiusAngles; ++a) {
    const double angle = 2.0 * M_PI * a / kValidRadiusAngles;
    double lo = 0.0;
    for (double r = kValidRadiusStep; lo < valid; r += kValidRadiusStep) {
      const double r_eval = std::min(r, valid);
      if (CorrectionDet(r_eval, angle, k) < kMinJacobianDet) {
        double hi = r_eval;  // det(lo) >= kMinJacobianDet > det(hi): bisect
        for (int i = 0; i < 60 && hi - lo > 1e-12; ++i) {
          const double mid = 0.5 * (lo + hi);
          (CorrectionDet(mid, angle, k) < kMinJacobianDet ? hi : lo) = mid;
        }
        valid = std::min(valid, lo);
        break;
      }
      lo = r_eval;
    }
  }
  return valid;
}

bool InvertCorrection(const Eigen::Vector2d& undistorted, const DistortionCoeffs& k,
                      double valid_radius, Eigen::Vector2d* distorted,
                      const InvertOptions& options) {
  Eigen::Vector2d d = options.start ? *options.start : undistorted;
  for (int it = 0; it < options.max_iterations; ++it) {
    Eigen::Vector2d c;
    const Eigen::Matrix2d J = CorrectDistortionJacobian(d, k, &c);
    const double det = J.determinant();
    if (!(det > 0.0)) break;
    const Eigen::Vector2d res = c - undistorted;
    // 2x2 inverse written out: step = J^-1 res.
    const Eigen::Vector2d step((J(1, 1) * res.x() - J(0, 1) * res.y()) / det,
                               (-J(1, 0) * res.x() + J(0, 0) * res.y()) / det);
    d -= step;
    if (!(d.squaredNorm() <= 4.0 * valid_radius * valid_radius)) break;
    // Quadratic convergence: after a step below the tolerance the remaining
    // error is O(step^2), i.e. rounding only.
    if (step.norm() < options.step_tolerance) {
      *distorted = d;
      return d.squaredNorm() <= valid_radius * valid_radius * (1.0 + 1e-12) &&
             CorrectDistortionJacobian(d, k).determinant() > 0.0;
    }
  }
  *distorted = d;
  return false;
}

}  // namespace pt
