// Tests of pt::SE3<T> for double, float and ceres::Jet<double, 6>.
//
// Independent references: 4x4 matrix products, the matrix exponential of
// hat(xi) (unsupported/Eigen/MatrixFunctions), central differences and the
// algebraic identities of the adjoint.
#include "lie/se3.h"

#include <gtest/gtest.h>

#include <random>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "ceres/jet.h"
#include "tests/lie/lie_test_utils.h"

namespace pt {
namespace {

using lie_test::Eps;
using lie_test::kPi;
using lie_test::kTrials;
using lie_test::NumericJacobian;
using lie_test::RandomPoint;
using lie_test::RandomQuaternion;
using lie_test::RandomRotationVector;
using lie_test::RandomUnitVector;
using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat4 = Eigen::Matrix4d;
using Mat6 = Eigen::Matrix<double, 6, 6>;

Vec6 RandomTwist(std::mt19937& rng, double max_angle, double max_trans) {
  Vec6 xi;
  xi << RandomPoint(rng, max_trans), RandomRotationVector(rng, max_angle);
  return xi;
}

SE3d RandomPose(std::mt19937& rng) { return SE3d(RandomQuaternion(rng), RandomPoint(rng, 10)); }

template <typename T>
class SE3Typed : public ::testing::Test {};
using Scalars = ::testing::Types<double, float>;
TYPED_TEST_SUITE(SE3Typed, Scalars);

template <typename T>
Eigen::Matrix<T, 6, 1> C6(const Vec6& v) {
  return v.cast<T>();
}

TYPED_TEST(SE3Typed, ExpLogRoundTrip) {
  using T = TypeParam;
  std::mt19937 rng(101);
  for (int i = 0; i < kTrials; ++i) {
    const Vec6 xi = RandomTwist(rng, kPi - 1e-3, 5.0);
    const Vec6 back = SE3<T>::exp(C6<T>(xi)).log().template cast<double>();
    // V^-1 amplifies rounding of t by |V^-1| <= 1 + pi/2 + pi^2/8 < 4 near pi.
    EXPECT_LT((back - xi).norm(), 64 * Eps<T>() * (1 + xi.norm())) << xi.transpose();
  }
}

TYPED_TEST(SE3Typed, ExpMatchesMatrixExponential) {
  using T = TypeParam;
  std::mt19937 rng(102);
  for (int i = 0; i < 200; ++i) {
    const Vec6 xi = RandomTwist(rng, 2 * kPi, 5.0);
    const Mat4 ref = SE3d::hat(xi).exp();  // Eigen's Pade matrix exponential
    const Mat4 got = SE3<T>::exp(C6<T>(xi)).matrix().template cast<double>();
    EXPECT_LT((got - ref).norm(), 32 * Eps<T>() * (1 + xi.norm()) + 1e-12) << xi.transpose();
  }
}

TYPED_TEST(SE3Typed, HatVee) {
  using T = TypeParam;
  std::mt19937 rng(103);
  for (int i = 0; i < kTrials; ++i) {
    const Eigen::Matrix<T, 6, 1> xi = C6<T>(RandomTwist(rng, 5.0, 5.0));
    const Eigen::Matrix<T, 4, 4> M = SE3<T>::hat(xi);
    EXPECT_EQ(SE3<T>::vee(M), xi);
    EXPECT_EQ(M.row(3), (Eigen::Matrix<T, 1, 4>::Zero()));
    // hat(xi) [p; 1] = omega x p + upsilon.
    const Eigen::Matrix<T, 3, 1> p = RandomPoint(rng, 3).cast<T>();
    const Eigen::Matrix<T, 3, 1> expect = xi.template tail<3>().cross(p) + xi.template head<3>();
    EXPECT_LT((M.template topLeftCorner<3, 3>() * p + M.template topRightCorner<3, 1>() - expect)
                  .template cast<double>()
                  .norm(),
              64 * Eps<T>());
  }
}

TYPED_TEST(SE3Typed, CompositionActionInverseMatchMatrices) {
  using T = TypeParam;
  std::mt19937 rng(104);
  for (int i = 0; i < kTrials; ++i) {
    const SE3<T> A = RandomPose(rng).cast<T>();
    const SE3<T> B = RandomPose(rng).cast<T>();
    const Mat4 Am = A.matrix().template cast<double>();
    const Mat4 Bm = B.matrix().template cast<double>();
    // Translations up to ~20: errors scale with them.
    const double tol = 64 * Eps<T>() * 20;
    EXPECT_LT(((A * B).matrix().template cast<double>() - Am * Bm).norm(), tol);
    EXPECT_LT((A.inverse().matrix().template cast<double>() - Am.inverse()).norm(), tol);
    EXPECT_LT((A * A.inverse()).log().template cast<double>().norm(), tol);
    const Vec3 p = RandomPoint(rng, 10);
    const Vec3 got = (A * p.cast<T>()).template cast<double>();
    EXPECT_LT((got - (Am * p.homogeneous()).head<3>()).norm(), tol);
    EXPECT_LT(((A.inverse() * (A * p.cast<T>())).template cast<double>() - p).norm(), tol);
    EXPECT_EQ(A.matrix3x4(), A.matrix().template topRows<3>());
    EXPECT_EQ(A.rotationMatrix(), A.so3().matrix());
  }
}

TYPED_TEST(SE3Typed, AdjointIdentities) {
  using T = TypeParam;
  std::mt19937 rng(105);
  for (int i = 0; i < kTrials; ++i) {
    const SE3<T> A = RandomPose(rng).cast<T>();
    const SE3<T> B = RandomPose(rng).cast<T>();
    const Eigen::Matrix<T, 6, 1> xi = C6<T>(RandomTwist(rng, kPi - 1e-3, 2.0));
    const double tol = 64 * Eps<T>() * 100;  // |t| up to ~17 enters squared in hat(t) R terms
    // A exp(xi) A^-1 = exp(Adj(A) xi).
    const Mat4 lhs = (A * SE3<T>::exp(xi) * A.inverse()).matrix().template cast<double>();
    const Mat4 rhs = SE3<T>::exp(A.Adj() * xi).matrix().template cast<double>();
    EXPECT_LT((lhs - rhs).norm(), tol);
    // hat(Adj xi) = A hat(xi) A^-1 (Lie algebra form, no exp involved).
    const Mat4 h1 = SE3<T>::hat(A.Adj() * xi).template cast<double>();
    const Mat4 h2 = (A.matrix() * SE3<T>::hat(xi) * A.inverse().matrix()).template cast<double>();
    EXPECT_LT((h1 - h2).norm(), tol);
    // Adj is a homomorphism.
    EXPECT_LT(((A * B).Adj() - A.Adj() * B.Adj()).template cast<double>().norm(), tol);
    EXPECT_LT((A.inverse().Adj() * A.Adj() - Eigen::Matrix<T, 6, 6>::Identity())
                  .template cast<double>()
                  .norm(),
              tol);
  }
}

TYPED_TEST(SE3Typed, EdgeCaseAngles) {
  using T = TypeParam;
  std::mt19937 rng(106);
  const double thr = std::sqrt(std::sqrt(Eps<T>()));
  for (double angle :
       {0.0, 1e-10, 1e-6, thr * (1 - 1e-6), thr * (1 + 1e-6), 1.0, kPi - 1e-3, kPi - 1e-6, kPi}) {
    for (int k = 0; k < 20; ++k) {
      const Vec3 axis = RandomUnitVector(rng);
      Vec6 xi;
      xi << RandomPoint(rng, 3), angle * axis;
      const SE3<T> X = SE3<T>::exp(C6<T>(xi));
      const Vec6 back = X.log().template cast<double>();
      const bool float_near_pi = std::is_same<T, float>::value && angle > kPi - 1e-3;
      if (angle == kPi || float_near_pi) {
        // Axis sign undefined at pi (and float cannot resolve pi - 1e-6):
        // the angle must be right and exp(log(X)) must give X back.
        EXPECT_NEAR(back.tail<3>().norm(), angle, 8 * Eps<T>() * kPi);
        EXPECT_LT((SE3<T>::exp(C6<T>(back)).matrix() - X.matrix()).template cast<double>().norm(),
                  64 * Eps<T>() * 10);
      } else {
        // log(exp(xi)) = xi; the rotation part keeps relative accuracy.
        EXPECT_LT((back - xi).norm(), 64 * Eps<T>() * (1 + xi.norm())) << angle;
        EXPECT_LE((back.tail<3>() - xi.tail<3>()).norm(), 16 * Eps<T>() * angle) << angle;
      }
      if (angle == 0.0) {
        // Pure translation: exp is exactly (I, upsilon).
        EXPECT_EQ(X.translation(), xi.head<3>().cast<T>());
      }
    }
  }
}

TYPED_TEST(SE3Typed, DataLayoutFromMatrixAndCast) {
  using T = TypeParam;
  std::mt19937 rng(107);
  for (int i = 0; i < 100; ++i) {
    const SE3d Xd = RandomPose(rng);
    const SE3<T> X = Xd.cast<T>();
    const Eigen::Matrix<T, 7, 1> p = X.params();
    EXPECT_EQ(p[0], X.unit_quaternion().x());
    EXPECT_EQ(p[1], X.unit_quaternion().y());
    EXPECT_EQ(p[2], X.unit_quaternion().z());
    EXPECT_EQ(p[3], X.unit_quaternion().w());
    EXPECT_EQ(p.template tail<3>(), X.translation());
    T out[7];
    X.WriteData(out);
    using Vec7T = Eigen::Matrix<T, 7, 1>;
    EXPECT_EQ(Vec7T(Eigen::Map<const Vec7T>(out)), p);
    const SE3<T> Y = SE3<T>::FromData(p.data());
    // FromData renormalises the (already unit) quaternion: each of the 9
    // rotation entries may move by a couple of ulps.
    EXPECT_LT((Y.matrix() - X.matrix()).template cast<double>().norm(), 16 * Eps<T>());
    EXPECT_LT((X.matrix().template cast<double>() - Xd.matrix()).norm(), 16 * Eps<T>() * 10);
    EXPECT_LT((SE3<T>::FromMatrix(X.matrix()).matrix() - X.matrix()).template cast<double>().norm(),
              16 * Eps<T>() * 10);
    const SE3<T> Z(X.rotationMatrix(), X.translation());
    EXPECT_LT((Z.matrix() - X.matrix()).template cast<double>().norm(), 16 * Eps<T>() * 10);
  }
  // Mutable accessors.
  SE3<T> X;
  X.translation() = Eigen::Matrix<T, 3, 1>(T(1), T(2), T(3));
  X.so3() = SO3<T>::exp(Eigen::Matrix<T, 3, 1>(T(0), T(0), T(0.5)));
  EXPECT_EQ(X.matrix()(1, 3), T(2));
  EXPECT_NEAR(X.matrix()(0, 0), std::cos(0.5), 4 * Eps<T>());
}

// ---------------------------------------------------------------------------
// Jets: derivatives of exp and log against central differences.

using J6 = ceres::Jet<double, 6>;
using Vec6J = Eigen::Matrix<J6, 6, 1>;

Vec6J Seeded(const Vec6& v) {
  Vec6J out;
  for (int i = 0; i < 6; ++i) out[i] = J6(v[i], i);
  return out;
}

// h = 1e-6: truncation O(h^2) ~ 1e-12, rounding O(eps |f| / h) ~ 1e-9 for
// |f| ~ 10; tolerance 1e-7 on a 3x6 or 6x6 block.
constexpr double kH = 1e-6;
constexpr double kNumTol = 1e-7;

TEST(SE3Jet, ExpActionDerivativeMatchesNumericIncludingZero) {
  std::mt19937 rng(110);
  std::vector<Vec6> xis = {Vec6::Zero()};
  for (double a : {1e-10, 1e-6, 1e-4, kPi - 1e-6, kPi}) {
    Vec6 xi;
    xi << RandomPoint(rng, 2), a * RandomUnitVector(rng);
    xis.push_back(xi);
  }
  for (int i = 0; i < kTrials; ++i) xis.push_back(RandomTwist(rng, kPi, 3.0));
  for (const Vec6& xi : xis) {
    const Vec3 p = RandomPoint(rng, 5);
    const Eigen::Matrix<J6, 3, 1> pj = SE3<J6>::exp(Seeded(xi)) * p.cast<J6>();
    Eigen::Matrix<double, 3, 6> D;
    for (int r = 0; r < 3; ++r) D.row(r) = pj[r].v.transpose();
    ASSERT_TRUE(D.allFinite()) << xi.transpose();
    const std::function<Vec3(const Vec6&)> f = [&](const Vec6& x) { return SE3d::exp(x) * p; };
    EXPECT_LT((D - NumericJacobian<3, 6>(f, xi, kH)).norm(), kNumTol) << xi.transpose();
    if (xi.isZero()) {
      // d(exp(xi) p)/dxi at 0 = [I, -hat(p)].
      Eigen::Matrix<double, 3, 6> expect;
      expect << Eigen::Matrix3d::Identity(), -SO3d::hat(p);
      EXPECT_LT((D - expect).norm(), 4 * Eps<double>());
    }
  }
}

TEST(SE3Jet, LogDerivativeMatchesNumericIncludingIdentity) {
  std::mt19937 rng(111);
  std::vector<SE3d> poses = {SE3d()};
  for (int i = 0; i < kTrials; ++i) poses.push_back(SE3d::exp(RandomTwist(rng, kPi - 1e-3, 3.0)));
  for (const SE3d& X : poses) {
    // d/dd log(X exp(d)) at d = 0.
    const Eigen::Matrix<J6, 6, 1> l = (X.cast<J6>() * SE3<J6>::exp(Seeded(Vec6::Zero()))).log();
    Mat6 D;
    for (int r = 0; r < 6; ++r) D.row(r) = l[r].v.transpose();
    ASSERT_TRUE(D.allFinite());
    const std::function<Vec6(const Vec6&)> f = [&](const Vec6& d) {
      return (X * SE3d::exp(d)).log();
    };
    const double scale = 1.0 + 1.0 / (kPi - X.so3().log().norm());
    EXPECT_LT((D - NumericJacobian<6, 6>(f, Vec6::Zero(), kH)).norm(), kNumTol * scale);
    if (X.log().isZero()) {
      EXPECT_LT((D - Mat6::Identity()).norm(), 4 * Eps<double>());
    }
  }
}

}  // namespace
}  // namespace pt
