// Tests of pt::SO3<T> for double, float and ceres::Jet<double, 3>.
//
// References that do not come from lie/so3.h itself: Eigen::AngleAxis (exp),
// the matrix exponential of unsupported/Eigen/MatrixFunctions, SVD polar
// decomposition (FromMatrix), central differences (Jacobians, Jet derivatives)
// and algebraic identities (inverse * J = I, Jl = R Jr, ...).
#include "lie/so3.h"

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
using lie_test::RandomQuaternion;
using lie_test::RandomRotationVector;
using lie_test::RandomUnitVector;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// Hand-picked angles: exact 0, deep inside the Taylor branch, around the
// branch threshold theta^2 = sqrt(eps) (both sides), ordinary, near and at pi.
template <typename T>
std::vector<double> EdgeAngles() {
  const double thr = std::sqrt(std::sqrt(Eps<T>()));  // theta at the branch switch
  return {0.0,        1e-10,      1e-6, thr * (1 - 1e-6), thr * (1 + 1e-6), 0.1, 1.0, 2.0,
          kPi - 1e-3, kPi - 1e-6, kPi};
}

template <typename T>
class SO3Typed : public ::testing::Test {};
using Scalars = ::testing::Types<double, float>;
TYPED_TEST_SUITE(SO3Typed, Scalars);

template <typename T>
Eigen::Matrix<T, 3, 1> C(const Vec3& v) {
  return v.cast<T>();
}

TYPED_TEST(SO3Typed, ExpLogRoundTrip) {
  using T = TypeParam;
  std::mt19937 rng(1);
  for (int i = 0; i < kTrials; ++i) {
    // Stay 1e-3 away from pi: beyond pi log wraps to the other axis.
    const Vec3 w = RandomRotationVector(rng, kPi - 1e-3);
    const Vec3 back = SO3<T>::exp(C<T>(w)).log().template cast<double>();
    EXPECT_LT((back - w).norm(), 16 * Eps<T>() * (1 + w.norm())) << w.transpose();
  }
}

TYPED_TEST(SO3Typed, LogExpRoundTripAnyQuaternion) {
  using T = TypeParam;
  std::mt19937 rng(2);
  for (int i = 0; i < kTrials; ++i) {
    const Eigen::Quaterniond q = RandomQuaternion(rng);  // w may be negative
    const SO3<T> R(q.cast<T>());
    const Vec3 w = R.log().template cast<double>();
    EXPECT_LE(w.norm(), kPi + 4 * Eps<T>());
    const Mat3 R2 = SO3<T>::exp(C<T>(w)).matrix().template cast<double>();
    EXPECT_LT((R2 - q.toRotationMatrix()).norm(), 16 * Eps<T>());
  }
}

TYPED_TEST(SO3Typed, ExpMatchesAngleAxisAndMatrixExponential) {
  using T = TypeParam;
  std::mt19937 rng(3);
  for (int i = 0; i < kTrials; ++i) {
    const Vec3 w = RandomRotationVector(rng, 3 * kPi);
    const Mat3 R = SO3<T>::exp(C<T>(w)).matrix().template cast<double>();
    const Mat3 ref = w.norm() > 0 ? Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix()
                                  : Mat3::Identity();
    EXPECT_LT((R - ref).norm(), 16 * Eps<T>() * (1 + w.norm()));
    if (i < 100) {  // matrix exponential of hat(w), computed by Eigen (Pade)
      const Mat3 ref2 = SO3d::hat(w).exp();
      EXPECT_LT((R - ref2).norm(), 16 * Eps<T>() * (1 + w.norm()) + 1e-13);
    }
  }
}

TYPED_TEST(SO3Typed, HatVee) {
  using T = TypeParam;
  std::mt19937 rng(4);
  for (int i = 0; i < kTrials; ++i) {
    const Eigen::Matrix<T, 3, 1> v = C<T>(lie_test::RandomPoint(rng, 5));
    const Eigen::Matrix<T, 3, 1> u = C<T>(lie_test::RandomPoint(rng, 5));
    const Eigen::Matrix<T, 3, 3> W = SO3<T>::hat(v);
    EXPECT_EQ(SO3<T>::vee(W), v);
    EXPECT_EQ(W + W.transpose(), (Eigen::Matrix<T, 3, 3>::Zero()));
    EXPECT_LT(((W * u) - v.cross(u)).norm(), 4 * Eps<T>() * 25);
  }
}

TYPED_TEST(SO3Typed, MatrixIsOrthonormal) {
  using T = TypeParam;
  std::mt19937 rng(5);
  for (int i = 0; i < kTrials; ++i) {
    const Mat3 R =
        SO3<T>::exp(C<T>(RandomRotationVector(rng, 10.0))).matrix().template cast<double>();
    EXPECT_LT((R.transpose() * R - Mat3::Identity()).norm(), 16 * Eps<T>());
    EXPECT_NEAR(R.determinant(), 1.0, 16 * Eps<T>());
  }
}

TYPED_TEST(SO3Typed, CompositionActionInverseMatchMatrices) {
  using T = TypeParam;
  std::mt19937 rng(6);
  for (int i = 0; i < kTrials; ++i) {
    const SO3<T> A(RandomQuaternion(rng).cast<T>());
    const SO3<T> B(RandomQuaternion(rng).cast<T>());
    const Mat3 Am = A.matrix().template cast<double>();
    const Mat3 Bm = B.matrix().template cast<double>();
    EXPECT_LT(((A * B).matrix().template cast<double>() - Am * Bm).norm(), 16 * Eps<T>());
    const Vec3 p = lie_test::RandomPoint(rng, 10);
    EXPECT_LT(((A * C<T>(p)).template cast<double>() - Am * p).norm(), 16 * Eps<T>() * 10);
    EXPECT_LT((A.inverse().matrix().template cast<double>() - Am.transpose()).norm(),
              16 * Eps<T>());
    EXPECT_LT((A * A.inverse()).log().template cast<double>().norm(), 16 * Eps<T>());
    EXPECT_LT((A.inverse() * (A * C<T>(p)) - C<T>(p)).template cast<double>().norm(),
              32 * Eps<T>() * 10);
  }
}

TYPED_TEST(SO3Typed, AdjointIdentity) {
  using T = TypeParam;
  std::mt19937 rng(7);
  for (int i = 0; i < kTrials; ++i) {
    const SO3<T> R(RandomQuaternion(rng).cast<T>());
    const Eigen::Matrix<T, 3, 1> w = C<T>(RandomRotationVector(rng, kPi - 1e-3));
    const Mat3 lhs = (R * SO3<T>::exp(w) * R.inverse()).matrix().template cast<double>();
    const Mat3 rhs = SO3<T>::exp(R.Adj() * w).matrix().template cast<double>();
    EXPECT_LT((lhs - rhs).norm(), 32 * Eps<T>());
  }
}

TYPED_TEST(SO3Typed, EdgeCaseAngles) {
  using T = TypeParam;
  std::mt19937 rng(8);
  for (double angle : EdgeAngles<T>()) {
    for (int k = 0; k < 20; ++k) {
      const Vec3 axis = RandomUnitVector(rng);
      const Vec3 w = angle * axis;
      const SO3<T> R = SO3<T>::exp(C<T>(w));
      EXPECT_NEAR(R.unit_quaternion().norm(), 1.0, 4 * Eps<T>());
      T theta;
      const Vec3 back = R.logAndTheta(&theta).template cast<double>();
      EXPECT_NEAR(static_cast<double>(theta), back.norm(), 4 * Eps<T>() * (1 + angle));
      if (angle == 0.0) {
        EXPECT_EQ(back, Vec3::Zero());
        EXPECT_EQ(R.matrix(), (Eigen::Matrix<T, 3, 3>::Identity()));
      } else if (angle == kPi) {
        // At pi the axis sign is not defined; the angle must come back as pi.
        EXPECT_NEAR(back.norm(), kPi, 8 * Eps<T>());
        EXPECT_NEAR(std::abs(back.normalized().dot(axis)), 1.0, 1e3 * Eps<T>());
        EXPECT_LT((SO3<T>::exp(C<T>(back)).matrix() - R.matrix()).template cast<double>().norm(),
                  16 * Eps<T>());
      } else if (std::is_same<T, float>::value && angle > kPi - 1e-3) {
        // In float, pi - 1e-6 is pi within rounding; only the rotation must survive.
        EXPECT_NEAR(back.norm(), angle, 8 * Eps<T>() * kPi);
        EXPECT_LT((SO3<T>::exp(C<T>(back)).matrix() - R.matrix()).template cast<double>().norm(),
                  16 * Eps<T>());
      } else {
        // Relative accuracy even for tiny angles (1e-10 is not swallowed).
        EXPECT_LT((back - w).norm(), 16 * Eps<T>() * angle) << angle;
      }
    }
  }
}

TYPED_TEST(SO3Typed, LogJustBeyondPiWrapsToShortRotation) {
  using T = TypeParam;
  std::mt19937 rng(9);
  for (int k = 0; k < 100; ++k) {
    const Vec3 axis = RandomUnitVector(rng);
    const double angle = kPi + 1e-3;  // quaternion w < 0
    const SO3<T> R = SO3<T>::exp(C<T>(angle * axis));
    const Vec3 back = R.log().template cast<double>();
    EXPECT_LT((back - (angle - 2 * kPi) * axis).norm(), 16 * Eps<T>() * kPi);
  }
}

TYPED_TEST(SO3Typed, QuaternionConstructorNormalisesAndDataOrder) {
  using T = TypeParam;
  std::mt19937 rng(10);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Quaterniond q = RandomQuaternion(rng);
    Eigen::Quaterniond q3 = q;
    q3.coeffs() *= 3.7;
    const SO3<T> R(q3.cast<T>());
    EXPECT_NEAR(static_cast<double>(R.unit_quaternion().norm()), 1.0, 4 * Eps<T>());
    const T* d = R.data();
    EXPECT_NEAR(d[0], q.x(), 4 * Eps<T>());
    EXPECT_NEAR(d[1], q.y(), 4 * Eps<T>());
    EXPECT_NEAR(d[2], q.z(), 4 * Eps<T>());
    EXPECT_NEAR(d[3], q.w(), 4 * Eps<T>());
    const T raw[4] = {T(q.x()), T(q.y()), T(q.z()), T(q.w())};
    EXPECT_LT((SO3<T>::FromData(raw).matrix() - R.matrix()).template cast<double>().norm(),
              8 * Eps<T>());
  }
  EXPECT_THROW(SO3<T>(Eigen::Quaternion<T>(T(0), T(0), T(0), T(0))), std::invalid_argument);
}

TYPED_TEST(SO3Typed, LongProductChainStaysUnit) {
  using T = TypeParam;
  std::mt19937 rng(11);
  SO3<T> R;
  for (int i = 0; i < 100000; ++i) R = R * SO3<T>::exp(C<T>(RandomRotationVector(rng, 0.01)));
  // The renormalisation keeps |q| within a few eps of 1 after 1e5 products.
  EXPECT_NEAR(static_cast<double>(R.unit_quaternion().norm()), 1.0, 32 * Eps<T>());
}

TYPED_TEST(SO3Typed, FromMatrixIsNearestRotation) {
  using T = TypeParam;
  std::mt19937 rng(12);
  std::normal_distribution<double> noise(0.0, 1e-2);
  for (int i = 0; i < 200; ++i) {
    const Mat3 R = RandomQuaternion(rng).toRotationMatrix();
    Mat3 M = R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) M(r, c) += noise(rng);
    // Independent reference: polar factor U V^T from the SVD (det > 0 here).
    Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Mat3 ref = svd.matrixU() * svd.matrixV().transpose();
    const Mat3 got = SO3<T>::FromMatrix(M.cast<T>()).matrix().template cast<double>();
    EXPECT_LT((got - ref).norm(), 64 * Eps<T>());
    // An exact rotation comes back unchanged.
    EXPECT_LT((SO3<T>::FromMatrix(R.cast<T>()).matrix().template cast<double>() - R).norm(),
              16 * Eps<T>());
  }
  Mat3 reflection = Mat3::Identity();
  reflection(2, 2) = -1;
  EXPECT_THROW(SO3<T>::FromMatrix(reflection.cast<T>()), std::invalid_argument);
  EXPECT_THROW(SO3<T>::FromMatrix(Eigen::Matrix<T, 3, 3>::Zero()), std::invalid_argument);
}

TYPED_TEST(SO3Typed, CastRoundTrip) {
  using T = TypeParam;
  std::mt19937 rng(13);
  for (int i = 0; i < 100; ++i) {
    const SO3d R(RandomQuaternion(rng));
    const SO3<T> Rt = R.cast<T>();
    EXPECT_LT((Rt.matrix().template cast<double>() - R.matrix()).norm(), 8 * Eps<T>());
    EXPECT_LT((Rt.template cast<double>().matrix() - R.matrix()).norm(), 8 * Eps<T>());
  }
}

// ---------------------------------------------------------------------------
// Jacobians (double) against central differences.

// Numeric step for the Jacobian checks: h = 1e-6 gives O(h^2) = 1e-12
// truncation and O(eps / h) = 2e-10 rounding; 1e-8 leaves a margin.
constexpr double kH = 1e-6;
constexpr double kNumTol = 1e-8;

std::vector<Vec3> JacobianSamples(std::mt19937& rng, double max_angle) {
  std::vector<Vec3> ws;
  for (double a : EdgeAngles<double>()) {
    if (a <= max_angle) ws.push_back(a * RandomUnitVector(rng));
  }
  for (int i = 0; i < kTrials; ++i) ws.push_back(RandomRotationVector(rng, max_angle));
  return ws;
}

TEST(SO3Jacobians, RightAndLeftJacobianMatchNumeric) {
  std::mt19937 rng(20);
  // exp is smooth everywhere, so angles up to and beyond pi are fine here.
  for (const Vec3& w : JacobianSamples(rng, kPi)) {
    const SO3d R = SO3d::exp(w);
    // Jr: log(exp(w)^-1 exp(w + d)) ~= Jr d.
    const std::function<Vec3(const Vec3&)> fr = [&](const Vec3& d) {
      return (R.inverse() * SO3d::exp(w + d)).log();
    };
    const std::function<Vec3(const Vec3&)> fl = [&](const Vec3& d) {
      return (SO3d::exp(w + d) * R.inverse()).log();
    };
    EXPECT_LT((NumericJacobian<3, 3>(fr, Vec3::Zero(), kH) - SO3d::rightJacobian(w)).norm(),
              kNumTol)
        << w.transpose();
    EXPECT_LT((NumericJacobian<3, 3>(fl, Vec3::Zero(), kH) - SO3d::leftJacobian(w)).norm(), kNumTol)
        << w.transpose();
  }
}

TEST(SO3Jacobians, InverseJacobiansMatchNumeric) {
  std::mt19937 rng(21);
  // log must not wrap within +-h of the sample: stay below pi - 1e-3.
  for (const Vec3& w : JacobianSamples(rng, kPi - 1e-3)) {
    const SO3d R = SO3d::exp(w);
    const std::function<Vec3(const Vec3&)> fr = [&](const Vec3& d) {
      return (R * SO3d::exp(d)).log();
    };
    const std::function<Vec3(const Vec3&)> fl = [&](const Vec3& d) {
      return (SO3d::exp(d) * R).log();
    };
    // Derivatives of log grow like 1/(pi - theta); 1e-8 scaled by that.
    const double scale = 1.0 + 1.0 / (kPi - w.norm());
    EXPECT_LT((NumericJacobian<3, 3>(fr, Vec3::Zero(), kH) - SO3d::rightJacobianInverse(w)).norm(),
              kNumTol * scale)
        << w.transpose();
    EXPECT_LT((NumericJacobian<3, 3>(fl, Vec3::Zero(), kH) - SO3d::leftJacobianInverse(w)).norm(),
              kNumTol * scale)
        << w.transpose();
  }
}

TEST(SO3Jacobians, AlgebraicIdentities) {
  std::mt19937 rng(22);
  for (const Vec3& w : JacobianSamples(rng, kPi)) {
    const Mat3 I = Mat3::Identity();
    const Mat3 Jr = SO3d::rightJacobian(w);
    const Mat3 Jl = SO3d::leftJacobian(w);
    const Mat3 R = SO3d::exp(w).matrix();
    EXPECT_LT((SO3d::rightJacobianInverse(w) * Jr - I).norm(), 32 * Eps<double>());
    EXPECT_LT((SO3d::leftJacobianInverse(w) * Jl - I).norm(), 32 * Eps<double>());
    EXPECT_LT((Jl - R * Jr).norm(), 16 * Eps<double>());
    EXPECT_LT((Jl - Jr.transpose()).norm(), 4 * Eps<double>());
    EXPECT_LT((Jl - SO3d::rightJacobian(-w)).norm(), 4 * Eps<double>());
    // Jr w = w (the rotation axis is left unchanged).
    EXPECT_LT((Jr * w - w).norm(), 16 * Eps<double>() * (1 + w.norm()));
  }
}

TEST(SO3Jacobians, TaylorBranchAccurateAtThreshold) {
  // Just below the switch the double code uses the series, just above the
  // closed form. Both are compared with SO3<long double>, which at this angle
  // (1.2e-4 rad, above its own threshold of 1.8e-5) uses the closed form with
  // 11 more bits: each branch must be accurate to a few double eps.
  using SO3l = SO3<long double>;
  using Vec3l = Eigen::Matrix<long double, 3, 1>;
  std::mt19937 rng(23);
  const double thr = std::sqrt(std::sqrt(Eps<double>()));
  for (int i = 0; i < 100; ++i) {
    const Vec3 axis = RandomUnitVector(rng);
    for (double f : {1 - 1e-9, 1 + 1e-9}) {
      const Vec3 w = thr * f * axis;
      const Vec3l wl = w.cast<long double>();
      const auto D = [](const Mat3& a, const Eigen::Matrix<long double, 3, 3>& b) {
        return (a.cast<long double>() - b).norm();
      };
      EXPECT_LT(D(SO3d::rightJacobian(w), SO3l::rightJacobian(wl)), 4 * Eps<double>());
      EXPECT_LT(D(SO3d::leftJacobian(w), SO3l::leftJacobian(wl)), 4 * Eps<double>());
      EXPECT_LT(D(SO3d::rightJacobianInverse(w), SO3l::rightJacobianInverse(wl)),
                4 * Eps<double>());
      EXPECT_LT(D(SO3d::leftJacobianInverse(w), SO3l::leftJacobianInverse(wl)), 4 * Eps<double>());
      EXPECT_LT(D(SO3d::exp(w).matrix(), SO3l::exp(wl).matrix()), 4 * Eps<double>());
      const Vec3l back = SO3l::exp(wl).cast<double>().log().cast<long double>();
      EXPECT_LT((back - wl).norm(), 4 * Eps<double>() * thr);
    }
  }
}

TEST(SO3Jacobians, FloatMatchesDouble) {
  std::mt19937 rng(24);
  for (const Vec3& w : JacobianSamples(rng, kPi)) {
    const Eigen::Vector3f wf = w.cast<float>();
    const Vec3 wr = wf.cast<double>();  // the exact input the float code saw
    const double tol = 32 * Eps<float>();
    EXPECT_LT((SO3f::rightJacobian(wf).cast<double>() - SO3d::rightJacobian(wr)).norm(), tol);
    EXPECT_LT((SO3f::leftJacobian(wf).cast<double>() - SO3d::leftJacobian(wr)).norm(), tol);
    EXPECT_LT(
        (SO3f::rightJacobianInverse(wf).cast<double>() - SO3d::rightJacobianInverse(wr)).norm(),
        tol);
    EXPECT_LT((SO3f::leftJacobianInverse(wf).cast<double>() - SO3d::leftJacobianInverse(wr)).norm(),
              tol);
  }
}

// ---------------------------------------------------------------------------
// ceres::Jet: derivatives of exp / log / Jacobians against central differences.

using J3 = ceres::Jet<double, 3>;
using Vec3J = Eigen::Matrix<J3, 3, 1>;

Vec3J Seeded(const Vec3& v) {
  Vec3J out;
  for (int i = 0; i < 3; ++i) out[i] = J3(v[i], i);
  return out;
}

// d/dw of the 9 entries of R(w) (column-major), from Jets: 9 x 3.
Eigen::Matrix<double, 9, 3> JetDiffExp(const Vec3& w) {
  const Eigen::Matrix<J3, 3, 3> R = SO3<J3>::exp(Seeded(w)).matrix();
  Eigen::Matrix<double, 9, 3> D;
  for (int k = 0; k < 9; ++k) D.row(k) = R.data()[k].v.transpose();
  return D;
}

TEST(SO3Jet, ExpDerivativeMatchesNumericIncludingZero) {
  std::mt19937 rng(30);
  std::vector<Vec3> ws = {Vec3::Zero()};
  for (const Vec3& w : JacobianSamples(rng, kPi)) ws.push_back(w);
  for (const Vec3& w : ws) {
    const std::function<Eigen::Matrix<double, 9, 1>(const Vec3&)> f =
        [](const Vec3& x) -> Eigen::Matrix<double, 9, 1> {
      const Mat3 R = SO3d::exp(x).matrix();
      return Eigen::Map<const Eigen::Matrix<double, 9, 1>>(R.data());
    };
    const Eigen::Matrix<double, 9, 3> D = JetDiffExp(w);
    ASSERT_TRUE(D.allFinite()) << w.transpose();
    EXPECT_LT((D - NumericJacobian<9, 3>(f, w, kH)).norm(), kNumTol) << w.transpose();
    // Values are those of the double code up to rounding: the two paths round
    // differently (vectorised vs scalar, ~8 operations of 1 ulp each).
    const Mat3 Rd = SO3d::exp(w).matrix();
    const Eigen::Matrix<J3, 3, 3> Rj = SO3<J3>::exp(Seeded(w)).matrix();
    for (int k = 0; k < 9; ++k) EXPECT_NEAR(Rj.data()[k].a, Rd.data()[k], 16 * Eps<double>());
  }
  // At exactly 0: dR/dw_i = hat(e_i).
  const Eigen::Matrix<double, 9, 3> D0 = JetDiffExp(Vec3::Zero());
  for (int i = 0; i < 3; ++i) {
    const Mat3 H = SO3d::hat(Vec3::Unit(i));
    EXPECT_LT((D0.col(i) - Eigen::Map<const Eigen::Matrix<double, 9, 1>>(H.data())).norm(),
              4 * Eps<double>());
  }
}

TEST(SO3Jet, LogDerivativeMatchesNumericAndJrInverse) {
  std::mt19937 rng(31);
  std::vector<Vec3> ws = {Vec3::Zero()};
  for (const Vec3& w : JacobianSamples(rng, kPi - 1e-3)) ws.push_back(w);
  for (const Vec3& w : ws) {
    // d/dd log(exp(w) exp(d)) at d = 0 through Jets = Jr^-1(w).
    const SO3<J3> Rj = SO3d::exp(w).cast<J3>();
    const Vec3J l = (Rj * SO3<J3>::exp(Seeded(Vec3::Zero()))).log();
    Mat3 D;
    for (int r = 0; r < 3; ++r) D.row(r) = l[r].v.transpose();
    ASSERT_TRUE(D.allFinite()) << w.transpose();
    const double scale = 1.0 + 1.0 / (kPi - w.norm());
    EXPECT_LT((D - SO3d::rightJacobianInverse(w)).norm(), 64 * Eps<double>() * scale)
        << w.transpose();
    // And the derivative of log with respect to the quaternion coefficients
    // (through Jets on data()) against central differences.
    const Eigen::Quaterniond q = SO3d::exp(w).unit_quaternion();
    Eigen::Matrix<J3, 4, 1> qj;
    // Perturb x, y, z of the (unnormalised) quaternion; FromData normalises.
    for (int k = 0; k < 3; ++k) qj[k] = J3(q.coeffs()[k], k);
    qj[3] = J3(q.w());
    const Vec3J lq = SO3<J3>::FromData(qj.data()).log();
    Mat3 Dq;
    for (int r = 0; r < 3; ++r) Dq.row(r) = lq[r].v.transpose();
    const std::function<Vec3(const Vec3&)> f = [&](const Vec3& xyz) {
      const double c[4] = {xyz[0], xyz[1], xyz[2], q.w()};
      return SO3d::FromData(c).log();
    };
    EXPECT_LT((Dq - NumericJacobian<3, 3>(f, q.vec(), kH)).norm(), kNumTol * scale)
        << w.transpose();
  }
}

TEST(SO3Jet, JacobianDerivativesFiniteAndCorrectAtZero) {
  std::mt19937 rng(32);
  std::vector<Vec3> ws = {Vec3::Zero()};
  for (const Vec3& w : JacobianSamples(rng, kPi - 1e-3)) ws.push_back(w);
  using Fn = Eigen::Matrix<J3, 3, 3> (*)(const Vec3J&);
  using FnD = Mat3 (*)(const Vec3&);
  const std::vector<std::pair<Fn, FnD>> fns = {
      {&SO3<J3>::rightJacobian, &SO3d::rightJacobian},
      {&SO3<J3>::leftJacobian, &SO3d::leftJacobian},
      {&SO3<J3>::rightJacobianInverse, &SO3d::rightJacobianInverse},
      {&SO3<J3>::leftJacobianInverse, &SO3d::leftJacobianInverse}};
  for (const auto& fn : fns) {
    for (const Vec3& w : ws) {
      const Eigen::Matrix<J3, 3, 3> Jj = fn.first(Seeded(w));
      Eigen::Matrix<double, 9, 3> D;
      for (int k = 0; k < 9; ++k) D.row(k) = Jj.data()[k].v.transpose();
      ASSERT_TRUE(D.allFinite()) << w.transpose();
      const std::function<Eigen::Matrix<double, 9, 1>(const Vec3&)> f =
          [&](const Vec3& x) -> Eigen::Matrix<double, 9, 1> {
        const Mat3 J = fn.second(x);
        return Eigen::Map<const Eigen::Matrix<double, 9, 1>>(J.data());
      };
      const double scale = 1.0 + 1.0 / (kPi - w.norm());
      EXPECT_LT((D - NumericJacobian<9, 3>(f, w, kH)).norm(), kNumTol * scale) << w.transpose();
    }
  }
}

TEST(SO3Jet, FromMatrixWorksWithJets) {
  std::mt19937 rng(33);
  for (int i = 0; i < 50; ++i) {
    const Vec3 w = RandomRotationVector(rng, kPi - 1e-3);
    // Re-orthonormalising an exact rotation keeps value and derivative.
    const Eigen::Matrix<J3, 3, 3> Rj = SO3<J3>::exp(Seeded(w)).matrix();
    const Eigen::Matrix<J3, 3, 3> Rj2 = SO3<J3>::FromMatrix(Rj).matrix();
    for (int k = 0; k < 9; ++k) {
      EXPECT_NEAR(Rj2.data()[k].a, Rj.data()[k].a, 16 * Eps<double>());
      EXPECT_LT((Rj2.data()[k].v - Rj.data()[k].v).norm(), 1e3 * Eps<double>());
    }
  }
}

}  // namespace
}  // namespace pt
