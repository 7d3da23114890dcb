// Tests of pt::SO3Manifold / pt::SE3Manifold (and their AutoDiffManifold
// twins): Ceres' own invariant checks (ceres/manifold_test_utils.h), our own
// central-difference checks of PlusJacobian / MinusJacobian, and small Ceres
// problems solved on the manifolds.
#include "lie/manifold.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <memory>
#include <random>

#include "ceres/autodiff_cost_function.h"
#include "ceres/manifold_test_utils.h"
#include "ceres/problem.h"
#include "ceres/solver.h"
#include "tests/lie/lie_test_utils.h"

namespace pt {
namespace {

using ceres::Matrix;
using ceres::Vector;
// Matchers used by EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD (unqualified there).
using ceres::HasCorrectMinusJacobianAt;
using ceres::HasCorrectPlusJacobianAt;
using ceres::HasCorrectRightMultiplyByPlusJacobianAt;
using ceres::MinusPlusIsIdentityAt;
using ceres::MinusPlusJacobianIsIdentityAt;
using ceres::PlusMinusIsIdentityAt;
using ceres::XMinusXIsZeroAt;
using ceres::XPlusZeroIsXAt;
using lie_test::kPi;
using lie_test::kTrials;
using lie_test::RandomPoint;
using lie_test::RandomQuaternion;
using lie_test::RandomRotationVector;

// Ceres' tolerance for its own quaternion manifold tests.
constexpr double kCeresTolerance = 1e-9;

Vector So3Ambient(const Eigen::Quaterniond& q) {
  Vector x(4);
  x << q.x(), q.y(), q.z(), q.w();
  return x;
}

Vector Se3Ambient(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) {
  Vector x(7);
  x << q.x(), q.y(), q.z(), q.w(), t;
  return x;
}

// q and -q are the same rotation; Minus returns the short way (|omega| <= pi),
// so Plus(x, Minus(y, x)) reproduces y only up to that sign. Pick the sign of
// y that makes x^-1 y have w >= 0 (w of x^-1 y is the 4D dot product x . y).
Eigen::Quaterniond SameHemisphere(const Eigen::Quaterniond& y, const Eigen::Quaterniond& x) {
  return (x.coeffs().dot(y.coeffs()) < 0) ? Eigen::Quaterniond(-y.coeffs()) : y;
}

TEST(SO3Manifold, CeresInvariants) {
  std::mt19937 rng(201);
  const SO3Manifold analytic;
  const AutoDiffSO3Manifold autodiff;
  for (int i = 0; i < kTrials; ++i) {
    const Eigen::Quaterniond qx = RandomQuaternion(rng);
    const Eigen::Quaterniond qy = SameHemisphere(RandomQuaternion(rng), qx);
    const Vector x = So3Ambient(qx), y = So3Ambient(qy);
    const Vector delta = RandomRotationVector(rng, kPi - 1e-3);
    { EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(analytic, x, delta, y, kCeresTolerance); }
    { EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(autodiff, x, delta, y, kCeresTolerance); }
  }
}

TEST(SE3Manifold, CeresInvariants) {
  std::mt19937 rng(202);
  const SE3Manifold analytic;
  const AutoDiffSE3Manifold autodiff;
  for (int i = 0; i < kTrials; ++i) {
    const Eigen::Quaterniond qx = RandomQuaternion(rng);
    const Eigen::Quaterniond qy = SameHemisphere(RandomQuaternion(rng), qx);
    const Vector x = Se3Ambient(qx, RandomPoint(rng, 10));
    const Vector y = Se3Ambient(qy, RandomPoint(rng, 10));
    Vector delta(6);
    delta << RandomPoint(rng, 5), RandomRotationVector(rng, kPi - 1e-3);
    { EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(analytic, x, delta, y, kCeresTolerance); }
    { EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(autodiff, x, delta, y, kCeresTolerance); }
  }
}

// Central differences of Plus in delta and of Minus in y (h = 1e-6:
// truncation ~1e-12, rounding ~eps |x| / h ~ 2e-9 for |t| ~ 10).
Matrix NumericPlusJacobian(const ceres::Manifold& m, const Vector& x) {
  const double h = 1e-6;
  Matrix J(m.AmbientSize(), m.TangentSize());
  for (int i = 0; i < m.TangentSize(); ++i) {
    Vector dp = Vector::Zero(m.TangentSize()), dm = dp;
    dp[i] = h;
    dm[i] = -h;
    Vector xp(m.AmbientSize()), xm(m.AmbientSize());
    EXPECT_TRUE(m.Plus(x.data(), dp.data(), xp.data()));
    EXPECT_TRUE(m.Plus(x.data(), dm.data(), xm.data()));
    J.col(i) = (xp - xm) / (2 * h);
  }
  return J;
}

Matrix NumericMinusJacobian(const ceres::Manifold& m, const Vector& x) {
  const double h = 1e-6;
  Matrix J(m.TangentSize(), m.AmbientSize());
  for (int i = 0; i < m.AmbientSize(); ++i) {
    Vector yp = x, ym = x;
    yp[i] += h;
    ym[i] -= h;
    Vector dp(m.TangentSize()), dm(m.TangentSize());
    EXPECT_TRUE(m.Minus(yp.data(), x.data(), dp.data()));
    EXPECT_TRUE(m.Minus(ym.data(), x.data(), dm.data()));
    J.col(i) = (dp - dm) / (2 * h);
  }
  return J;
}

// Row-major Jacobians from the manifold, returned as ordinary matrices.
Matrix PlusJacobianOf(const ceres::Manifold& m, const Vector& x) {
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> J(m.AmbientSize(),
                                                                           m.TangentSize());
  EXPECT_TRUE(m.PlusJacobian(x.data(), J.data()));
  return J;
}
Matrix MinusJacobianOf(const ceres::Manifold& m, const Vector& x) {
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> J(m.TangentSize(),
                                                                           m.AmbientSize());
  EXPECT_TRUE(m.MinusJacobian(x.data(), J.data()));
  return J;
}

void CheckJacobians(const ceres::Manifold& analytic, const ceres::Manifold& autodiff,
                    const Vector& x) {
  const Matrix Jp = PlusJacobianOf(analytic, x);
  const Matrix Jm = MinusJacobianOf(analytic, x);
  EXPECT_LT((Jp - NumericPlusJacobian(analytic, x)).norm(), 1e-8) << x.transpose();
  EXPECT_LT((Jm - NumericMinusJacobian(analytic, x)).norm(), 1e-8) << x.transpose();
  // Same operations differentiated by Jets (AutoDiffManifold).
  EXPECT_LT((Jp - PlusJacobianOf(autodiff, x)).norm(), 1e-14) << x.transpose();
  EXPECT_LT((Jm - MinusJacobianOf(autodiff, x)).norm(), 1e-14) << x.transpose();
}

TEST(SO3Manifold, JacobiansMatchNumericAndAutodiffIncludingNonUnitX) {
  std::mt19937 rng(203);
  const SO3Manifold analytic;
  const AutoDiffSO3Manifold autodiff;
  for (int i = 0; i < kTrials; ++i) {
    Vector x = So3Ambient(RandomQuaternion(rng));
    CheckJacobians(analytic, autodiff, x);
    // A slightly non-unit x (as a solver may hand over) is the same rotation.
    if (i % 10 == 0) {
      x *= 1.7;
      CheckJacobians(analytic, autodiff, x);
    }
  }
  // Identity and a rotation by pi.
  CheckJacobians(analytic, autodiff, So3Ambient(Eigen::Quaterniond::Identity()));
  CheckJacobians(analytic, autodiff, So3Ambient(Eigen::Quaterniond(0, 1, 0, 0)));
}

TEST(SE3Manifold, JacobiansMatchNumericAndAutodiffIncludingNonUnitX) {
  std::mt19937 rng(204);
  const SE3Manifold analytic;
  const AutoDiffSE3Manifold autodiff;
  for (int i = 0; i < kTrials; ++i) {
    Vector x = Se3Ambient(RandomQuaternion(rng), RandomPoint(rng, 10));
    CheckJacobians(analytic, autodiff, x);
    if (i % 10 == 0) {
      x.head<4>() *= 0.6;
      CheckJacobians(analytic, autodiff, x);
    }
  }
  CheckJacobians(analytic, autodiff,
                 Se3Ambient(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero()));
}

TEST(Manifolds, PlusIsRightPerturbationAndWritesUnitQuaternion) {
  std::mt19937 rng(205);
  const SO3Manifold so3m;
  const SE3Manifold se3m;
  for (int i = 0; i < kTrials; ++i) {
    const Eigen::Quaterniond q = RandomQuaternion(rng);
    const Eigen::Vector3d t = RandomPoint(rng, 10);
    Eigen::Matrix<double, 6, 1> d;
    d << RandomPoint(rng, 2), RandomRotationVector(rng, 3.0);
    // SO3: x * exp(omega), checked with rotation matrices.
    const Vector x4 = So3Ambient(q) * 1.3;  // non-unit input is normalised
    Vector out4(4);
    ASSERT_TRUE(so3m.Plus(x4.data(), d.data() + 3, out4.data()));
    EXPECT_NEAR(out4.norm(), 1.0, 4e-16);
    const Eigen::Matrix3d R_expect =
        q.toRotationMatrix() *
        Eigen::AngleAxisd(d.tail<3>().norm(), d.tail<3>().normalized()).toRotationMatrix();
    const Eigen::Quaterniond qo(out4[3], out4[0], out4[1], out4[2]);
    EXPECT_LT((qo.toRotationMatrix() - R_expect).norm(), 1e-14);
    // SE3: x * exp(xi), checked with 4x4 matrices.
    const Vector x7 = Se3Ambient(q, t);
    Vector out7(7);
    ASSERT_TRUE(se3m.Plus(x7.data(), d.data(), out7.data()));
    EXPECT_NEAR(out7.head<4>().norm(), 1.0, 4e-16);
    const Eigen::Matrix4d M_expect = SE3d(q, t).matrix() * SE3d::exp(d).matrix();
    EXPECT_LT((SE3d::FromData(out7.data()).matrix() - M_expect).norm(), 1e-13);
  }
}

// A rotation seen through noiseless direction pairs b_i = R a_i, solved with
// the SO3 manifold from a 1 rad wrong start: must land on R.
struct DirectionResidual {
  DirectionResidual(const Eigen::Vector3d& a, const Eigen::Vector3d& b) : a_(a), b_(b) {}
  template <typename T>
  bool operator()(const T* q, T* r) const {
    const Eigen::Matrix<T, 3, 1> e = SO3<T>::FromData(q) * a_.cast<T>() - b_.cast<T>();
    for (int i = 0; i < 3; ++i) r[i] = e[i];
    return true;
  }
  Eigen::Vector3d a_, b_;
};

// Points p_W = T_W_B p_B, solved for T_W_B with the SE3 manifold.
struct PointResidual {
  PointResidual(const Eigen::Vector3d& p_B, const Eigen::Vector3d& p_W) : p_B_(p_B), p_W_(p_W) {}
  template <typename T>
  bool operator()(const T* x, T* r) const {
    const Eigen::Matrix<T, 3, 1> e = SE3<T>::FromData(x) * p_B_.cast<T>() - p_W_.cast<T>();
    for (int i = 0; i < 3; ++i) r[i] = e[i];
    return true;
  }
  Eigen::Vector3d p_B_, p_W_;
};

TEST(Manifolds, SolvesSmallProblems) {
  std::mt19937 rng(206);
  for (int trial = 0; trial < 10; ++trial) {
    const SE3d T_true(RandomQuaternion(rng), RandomPoint(rng, 5));
    const SE3d T_start = T_true * SE3d::exp((Eigen::Matrix<double, 6, 1>() << RandomPoint(rng, 1),
                                             RandomRotationVector(rng, 1.0))
                                                .finished());
    Eigen::Matrix<double, 4, 1> q = T_start.params().head<4>();
    Eigen::Matrix<double, 7, 1> x = T_start.params();
    ceres::Problem problem;
    for (int i = 0; i < 20; ++i) {
      const Eigen::Vector3d a = RandomPoint(rng, 3);
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<DirectionResidual, 3, 4>(
                                   new DirectionResidual(a, T_true.so3() * a)),
                               nullptr, q.data());
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<PointResidual, 3, 7>(new PointResidual(a, T_true * a)),
          nullptr, x.data());
    }
    problem.SetManifold(q.data(), new SO3Manifold);
    problem.SetManifold(x.data(), new SE3Manifold);
    // Levenberg-Marquardt converges quadratically here; stop on the gradient
    // (|x - Plus(x, -g)| < 1e-14) before the cost reaches exactly 0 (where
    // Ceres' relative decrease would be 0 / 0 and the step counted invalid).
    ceres::Solver::Options options;
    options.function_tolerance = 1e-15;
    options.parameter_tolerance = 1e-15;
    options.gradient_tolerance = 1e-14;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    EXPECT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
    // Noiseless data: the error is limited by rounding of the residuals.
    EXPECT_LT((SO3d::FromData(q.data()).inverse() * T_true.so3()).log().norm(), 1e-9);
    EXPECT_LT((SE3d::FromData(x.data()).inverse() * T_true).log().norm(), 1e-9);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_NEAR(x.head<4>().norm(), 1.0, 1e-15);
  }
}

}  // namespace
}  // namespace pt
