// RefineEpipolarPose (epipolar_pose.h).
#include "solver/epipolar_pose.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>

#include "ceres/jet.h"
#include "lie/so3.h"
#include "solver/init_rays.h"

namespace pt {

namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec5 = Eigen::Matrix<double, 5, 1>;
using Mat5 = Eigen::Matrix<double, 5, 5>;
using J5 = ceres::Jet<double, 5>;

// An orthonormal basis of the plane orthogonal to the unit vector t.
Eigen::Matrix<double, 3, 2> TangentBasis(const Vec3& t) {
  const Vec3 seed = std::abs(t.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 u = t.cross(seed).normalized();
  Eigen::Matrix<double, 3, 2> B;
  B.col(0) = u;
  B.col(1) = t.cross(u);
  return B;
}

double Huber(double s, double delta) {
  return s <= delta * delta ? s : 2.0 * delta * std::sqrt(s) - delta * delta;
}

// 1/2 sum rho(r^2) at (phi, t).
double Cost(const Mat3& R0, const std::vector<Vec3>& a, const std::vector<Vec3>& b,
            const std::vector<double>& w, const Vec3& phi, const Vec3& t, double delta) {
  const Mat3 R = R0 * SO3d::exp(phi).matrix();
  double c = 0;
  for (size_t m = 0; m < a.size(); ++m) {
    const double r = (w.empty() ? 1.0 : w[m]) * EpipolarResidual<double>(R, t, a[m], b[m]);
    c += Huber(r * r, delta);
  }
  return 0.5 * c;
}

}  // namespace

EpipolarPoseSummary RefineEpipolarPose(const Mat3& R0, const std::vector<Vec3>& a,
                                       const std::vector<Vec3>& b, const std::vector<double>& w,
                                       Vec3* phi, Vec3* t, const EpipolarPoseOptions& options) {
  if (a.size() != b.size() || (!w.empty() && w.size() != a.size())) {
    throw std::invalid_argument("RefineEpipolarPose: bearing / weight counts differ");
  }
  EpipolarPoseSummary sum;
  const double delta = options.huber_delta;
  *t = t->normalized();
  double cost = Cost(R0, a, b, w, *phi, *t, delta);
  sum.initial_cost = sum.final_cost = cost;
  if (!std::isfinite(cost)) return sum;
  double lambda = 1e-4;
  for (int it = 0; it < options.max_iterations; ++it) {
    // Linearise: Jets over (dphi, dt) at the current point.
    const Eigen::Matrix<double, 3, 2> B = TangentBasis(*t);
    Eigen::Matrix<J5, 3, 1> phi_j, t_j;
    for (int i = 0; i < 3; ++i) {
      phi_j[i] = J5((*phi)[i], i);
      t_j[i] = J5((*t)[i]);
      t_j[i].v[3] = B(i, 0);
      t_j[i].v[4] = B(i, 1);
    }
    const Eigen::Matrix<J5, 3, 3> R = R0.cast<J5>() * SO3<J5>::exp(phi_j).matrix();
    Mat5 H = Mat5::Zero();
    Vec5 g = Vec5::Zero();
    for (size_t m = 0; m < a.size(); ++m) {
      const double wm = w.empty() ? 1.0 : w[m];
      const J5 r = J5(wm) * EpipolarResidual<J5>(R, t_j, a[m], b[m]);
      const double s = r.a * r.a;
      const double rho1 = s <= delta * delta ? 1.0 : delta / std::sqrt(s);  // rho'(s)
      const Vec5 J = r.v;
      H.noalias() += rho1 * J * J.transpose();
      g.noalias() += rho1 * r.a * J;
    }
    sum.iterations = it + 1;
    if (g.cwiseAbs().maxCoeff() <= 1e-10) break;
    bool stepped = false;
    for (int tries = 0; tries < 10 && !stepped; ++tries) {
      Mat5 A = H;
      A.diagonal() += lambda * H.diagonal().cwiseMax(1e-12);
      const Vec5 dx = A.ldlt().solve(-g);
      if (!dx.allFinite()) {
        lambda *= 4.0;
        continue;
      }
      const Vec3 phi_new = *phi + dx.head<3>();
      const Vec3 t_new = (*t + B * dx.tail<2>()).normalized();
      const double c_new = Cost(R0, a, b, w, phi_new, t_new, delta);
      if (std::isfinite(c_new) && c_new <= cost) {
        const double x_norm = std::sqrt(phi->squaredNorm() + 1.0);
        const bool small_step = dx.norm() <= 1e-8 * (x_norm + 1e-8);
        const bool small_change = cost - c_new <= 1e-6 * cost;
        *phi = phi_new;
        *t = t_new;
        cost = c_new;
        lambda = std::max(lambda / 3.0, 1e-12);
        stepped = true;
        if (small_step || small_change) {
          it = options.max_iterations;  // converged
        }
      } else {
        lambda *= 4.0;
      }
    }
    if (!stepped) break;  // no decrease along any damping: at the minimum
  }
  sum.final_cost = cost;
  sum.usable = std::isfinite(cost) && phi->allFinite() && t->allFinite() &&
               cost <= sum.initial_cost;
  return sum;
}

}  // namespace pt
