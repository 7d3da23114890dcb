// The marginal covariance (solver/covariance.h) on linear least-squares
// problems built here, against a reference that never forms the normal
// equations: the Householder QR of the whole Jacobian with the landmark
// columns first, whose trailing triangle R_xx gives the marginal information
// of the others, R_xx^T R_xx (backward stable in J, so its accuracy does not
// depend on the condition of the landmarks' 3x3 normal matrices).
// - well conditioned: equal to the reference to 1e-10;
// - nodal-pan-like landmarks (one direction determined 1e-7 as well as the
//   others, in a rotated basis): equal to the reference to 1e-6, where the
//   textbook A - B C^-1 B^T is off by more than 1e-3 (so the test can tell);
// - an undetermined direction: the scalars in it flagged, the others exact;
// - a landmark with no information along one direction: left out, the result
//   equal to the reference without its rows;
// - DetermineParameter / WeakDirections on constructed covariances.
#include "solver/covariance.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>

#include "ceres/ceres.h"
#include "tests/solver/solver_test_util.h"

namespace pt {
namespace {

// r = sum_i J_i x_i - b (fixed Jacobians).
class LinearCost : public ceres::CostFunction {
 public:
  LinearCost(std::vector<Eigen::MatrixXd> J, Eigen::VectorXd b)
      : J_(std::move(J)), b_(std::move(b)) {
    set_num_residuals(int(b_.size()));
    for (const auto& m : J_) mutable_parameter_block_sizes()->push_back(int(m.cols()));
  }
  bool Evaluate(double const* const* x, double* residuals, double** jac) const override {
    Eigen::Map<Eigen::VectorXd> r(residuals, b_.size());
    r = -b_;
    for (size_t i = 0; i < J_.size(); ++i) {
      r += J_[i] * Eigen::Map<const Eigen::VectorXd>(x[i], J_[i].cols());
      if (jac && jac[i]) {
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
            jac[i], J_[i].rows(), J_[i].cols()) = J_[i];
      }
    }
    return true;
  }

 private:
  std::vector<Eigen::MatrixXd> J_;
  Eigen::VectorXd b_;
};

Eigen::MatrixXd Gaussian(std::mt19937& rng, int r, int c) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::MatrixXd m(r, c);
  for (int i = 0; i < r; ++i) {
    for (int k = 0; k < c; ++k) m(i, k) = n(rng);
  }
  return m;
}

Eigen::Matrix3d RandomRotation(std::mt19937& rng) {
  const Eigen::Vector4d q = Gaussian(rng, 4, 1);
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}

// K "frame" blocks of 3, one scalar block shared by every observation, L
// landmarks of 3 seen by every frame (2 rows each), and a unit prior on every
// frame block. weak > 0: each landmark's columns are M diag(1, 1, weak) R
// (one direction determined `weak` times as well, in a rotated basis).
struct LinearBa {
  int K = 5, L = 12;
  std::vector<std::vector<double>> x, p;
  std::vector<double> s{0.0};
  Eigen::MatrixXd J;  // dense: columns [landmarks (3L), frames (3K), scalar]
  std::vector<int> rows_of_landmark_end;
  ceres::Problem problem;

  LinearBa(double weak, uint32_t seed, int zero_landmark = -1) {
    std::mt19937 rng(seed);
    x.assign(K, std::vector<double>(3, 0.0));
    p.assign(L, std::vector<double>(3, 0.0));
    const int nx = 3 * K + 1, np = 3 * L;
    std::vector<Eigen::MatrixXd> rows;
    for (int j = 0; j < L; ++j) {
      const Eigen::Matrix3d R = RandomRotation(rng);
      for (int k = 0; k < K; ++k) {
        Eigen::MatrixXd Bp = Gaussian(rng, 2, 3);
        if (weak > 0) Bp = Bp * Eigen::Vector3d(1, 1, weak).asDiagonal() * R;
        if (j == zero_landmark) Bp.col(2).setZero();
        const Eigen::MatrixXd Ax = Gaussian(rng, 2, 3), As = Gaussian(rng, 2, 1);
        const Eigen::VectorXd b = Gaussian(rng, 2, 1);
        problem.AddResidualBlock(new LinearCost({Bp, Ax, As}, b), nullptr, p[j].data(), x[k].data(),
                                 s.data());
        Eigen::MatrixXd row = Eigen::MatrixXd::Zero(2, np + nx);
        row.middleCols(3 * j, 3) = Bp;
        row.middleCols(np + 3 * k, 3) = Ax;
        row.col(np + 3 * K) = As;
        rows.push_back(row);
      }
    }
    for (int k = 0; k < K; ++k) {
      problem.AddResidualBlock(
          new LinearCost({Eigen::Matrix3d::Identity()}, Eigen::Vector3d::Zero()), nullptr,
          x[k].data());
      Eigen::MatrixXd row = Eigen::MatrixXd::Zero(3, np + nx);
      row.middleCols(np + 3 * k, 3) = Eigen::Matrix3d::Identity();
      rows.push_back(row);
    }
    int n = 0;
    for (const auto& r : rows) n += int(r.rows());
    J.resize(n, np + nx);
    n = 0;
    for (const auto& r : rows) {
      J.middleRows(n, r.rows()) = r;
      n += int(r.rows());
    }
  }
  std::vector<double*> Others() {
    std::vector<double*> o;
    for (auto& v : x) o.push_back(v.data());
    o.push_back(s.data());
    return o;
  }
  std::vector<double*> Points() {
    std::vector<double*> o;
    for (auto& v : p) o.push_back(v.data());
    return o;
  }
  // Reference: QR of J (landmarks first), Cov = (R_xx^T R_xx)^-1.
  Eigen::MatrixXd Reference(const Eigen::MatrixXd& Jm) const {
    const int nx = 3 * K + 1, np = int(Jm.cols()) - nx;
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(Jm);
    const Eigen::MatrixXd R = qr.matrixQR().triangularView<Eigen::Upper>();
    const Eigen::MatrixXd Rxx = R.block(np, np, nx, nx);
    return (Rxx.transpose() * Rxx).inverse();
  }
  // The textbook Schur complement on the normal equations.
  Eigen::MatrixXd Textbook() const {
    const int nx = 3 * K + 1, np = 3 * L;
    const Eigen::MatrixXd H = J.transpose() * J;
    Eigen::MatrixXd S = H.bottomRightCorner(nx, nx);
    for (int j = 0; j < L; ++j) {
      const Eigen::Matrix3d C = H.block(3 * j, 3 * j, 3, 3);
      const Eigen::MatrixXd B = H.block(np, 3 * j, nx, 3);
      S -= B * C.inverse() * B.transpose();
    }
    return S.inverse();
  }
};

double RelDiff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / b.norm();
}

MarginalCovarianceResult Compute(LinearBa& ba, MarginalCovarianceOptions o = {}) {
  std::vector<double*> others = ba.Others();
  std::vector<const double*> wanted(others.begin(), others.end());
  return ComputeMarginalCovariance(&ba.problem, others, ba.Points(), wanted, o);
}

TEST(MarginalCovariance, WellConditionedEqualsReference) {
  LinearBa ba(0.0, 1);
  const MarginalCovarianceResult r = Compute(ba);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.rank_deficiency, 0);
  EXPECT_EQ(r.landmarks_left_out, 0);
  EXPECT_FALSE(r.pseudo_inverse);
  EXPECT_LT(RelDiff(r.cov, ba.Reference(ba.J)), 1e-10);
  EXPECT_LT(RelDiff(ba.Textbook(), ba.Reference(ba.J)), 1e-10);  // both fine here
}

TEST(MarginalCovariance, WeakLandmarkDirectionStable) {
  for (uint32_t seed : {2u, 3u, 4u}) {
    LinearBa ba(1e-7, seed);
    const MarginalCovarianceResult r = Compute(ba);
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_EQ(r.landmarks_left_out, 0);
    const Eigen::MatrixXd ref = ba.Reference(ba.J);
    const double ours = RelDiff(r.cov, ref), textbook = RelDiff(ba.Textbook(), ref);
    std::cerr << "seed " << seed << ": relative error ours " << ours << ", textbook " << textbook
              << "\n";
    EXPECT_LT(ours, 1e-6);
    EXPECT_GT(textbook, 1e-3);
  }
}

TEST(MarginalCovariance, UndeterminedLandmarkLeftOut) {
  LinearBa ba(0.0, 5, /*zero_landmark=*/3);
  const MarginalCovarianceResult r = Compute(ba);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.landmarks_left_out, 1);
  // Reference without landmark 3's rows (5 observations x 2, the first rows
  // after landmarks 0-2) and columns.
  const int r0 = 3 * ba.K * 2, nr = ba.K * 2;
  Eigen::MatrixXd Jm(ba.J.rows() - nr, ba.J.cols() - 3);
  Eigen::MatrixXd rowsKept(ba.J.rows() - nr, ba.J.cols());
  rowsKept << ba.J.topRows(r0), ba.J.bottomRows(ba.J.rows() - r0 - nr);
  Jm << rowsKept.leftCols(9), rowsKept.rightCols(ba.J.cols() - 12);
  EXPECT_LT(RelDiff(r.cov, ba.Reference(Jm)), 1e-10);
}

// Selected inversion (solver/selected_inverse.h) on a sparse SPD matrix of
// the noise estimate's shape: a band of frames (each coupled to the next
// `band` ones, a track's life) and a few global unknowns coupled to all (td):
// every entry it returns equal to the dense inverse (to 1e-10 of the
// diagonal's scale), present on every entry of A's own pattern, and absent
// somewhere (it is not the dense inverse).
TEST(SelectedInverse, EqualsTheDenseInverseOnThePattern) {
  for (const int band : {1, 4, 12}) {
    std::mt19937 rng(11 + band);
    const int n = 240, globals = 2;
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < n - globals; ++i) {
      for (int k = std::max(0, i - band); k <= i; ++k) {
        const double v = Gaussian(rng, 1, 1)(0, 0);
        A(i, k) += v;
        A(k, i) += i == k ? 0.0 : v;
      }
    }
    for (int g = n - globals; g < n; ++g) {
      const Eigen::MatrixXd row = 0.1 * Gaussian(rng, 1, n);
      A.row(g) += row;
      A.col(g) += row.transpose();
    }
    // SPD by diagonal dominance, keeping the pattern.
    for (int i = 0; i < n; ++i) A(i, i) = A.row(i).cwiseAbs().sum() + 1.0;
    Eigen::SparseMatrix<double> lower(n, n);
    std::vector<Eigen::Triplet<double>> t;
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k <= i; ++k) {
        if (A(i, k) != 0.0) t.emplace_back(i, k, A(i, k));
      }
    }
    lower.setFromTriplets(t.begin(), t.end());
    const SelectedInverse::Factor ldlt(lower);
    ASSERT_EQ(ldlt.info(), Eigen::Success);
    const SelectedInverse z(ldlt);
    const Eigen::MatrixXd inv = A.inverse();
    const double scale = inv.diagonal().cwiseAbs().maxCoeff();
    int present = 0, absent = 0;
    double worst = 0;
    for (int a = 0; a < n; ++a) {
      for (int b = 0; b < n; ++b) {
        const std::optional<double> v = z.At(a, b);
        if (A(a, b) != 0.0) {
          EXPECT_TRUE(v.has_value()) << a << ", " << b;
        }
        if (!v) {
          ++absent;
          continue;
        }
        ++present;
        worst = std::max(worst, std::abs(*v - inv(a, b)) / scale);
      }
    }
    std::cerr << "band " << band << ": " << present << " entries present, " << absent
              << " absent, largest error " << worst << " of the diagonal's scale\n";
    EXPECT_LT(worst, 1e-10);
    EXPECT_GT(absent, 0);
    EXPECT_FALSE(z.At(-1, 0).has_value());
    EXPECT_FALSE(z.At(0, n).has_value());
  }
}

// The marginal covariance's selected inverse (the IMU noise estimate's
// input) against the reference on every pair, with the well conditioned and
// the weak landmarks.
TEST(MarginalCovariance, SelectedInverseEqualsReference) {
  for (const double weak : {0.0, 1e-7}) {
    LinearBa ba(weak, 21);
    MarginalCovarianceOptions o;
    o.selected_inverse = true;
    const MarginalCovarianceResult r = Compute(ba, o);
    ASSERT_TRUE(r.ok) << r.message;
    ASSERT_TRUE(r.selected != nullptr);
    const Eigen::MatrixXd ref = ba.Reference(ba.J);
    Eigen::MatrixXd got(ref.rows(), ref.cols());
    for (int a = 0; a < ref.rows(); ++a) {
      for (int b = 0; b < ref.cols(); ++b) {
        const std::optional<double> v = r.InverseAt(a, b);
        ASSERT_TRUE(v.has_value())
            << a << ", " << b;  // S is dense here (every frame sees every landmark)
        got(a, b) = *v;
      }
    }
    EXPECT_LT(RelDiff(got, ref), weak > 0 ? 1e-6 : 1e-10) << "weak " << weak;
  }
}

// Residuals depending on x0 - x1 only (the first components of frames 0
// and 1, no prior on them): x0 + x1 undetermined.
TEST(MarginalCovariance, UndeterminedDirectionFlagged) {
  std::vector<double> a(1, 0.0), b(1, 0.0), c(1, 0.0);
  ceres::Problem problem;
  std::mt19937 rng(7);
  for (int i = 0; i < 10; ++i) {
    const double w = Gaussian(rng, 1, 1)(0, 0);
    problem.AddResidualBlock(
        new LinearCost({Eigen::MatrixXd::Constant(1, 1, w), Eigen::MatrixXd::Constant(1, 1, -w)},
                       Eigen::VectorXd::Zero(1)),
        nullptr, a.data(), b.data());
    problem.AddResidualBlock(
        new LinearCost({Eigen::MatrixXd::Constant(1, 1, 2.0)}, Eigen::VectorXd::Zero(1)), nullptr,
        c.data());
  }
  std::vector<double*> others = {a.data(), b.data(), c.data()};
  std::vector<const double*> wanted(others.begin(), others.end());
  const MarginalCovarianceResult r =
      ComputeMarginalCovariance(&problem, others, {}, wanted, MarginalCovarianceOptions{});
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_TRUE(r.pseudo_inverse);
  EXPECT_EQ(r.rank_deficiency, 1);
  ASSERT_EQ(r.undetermined.size(), 3u);
  EXPECT_TRUE(r.undetermined[0]);
  EXPECT_TRUE(r.undetermined[1]);
  EXPECT_FALSE(r.undetermined[2]);
  EXPECT_NEAR(r.cov(2, 2), 1.0 / 40.0, 1e-12);  // 10 rows of 2
}

TEST(Determination, StatusFromThePrior) {
  // sigma = prior / sqrt(1 + ratio)
  EXPECT_EQ(DetermineParameter("a", 1.0 / (1 + 10.0), 1.0, false).status, "determined");
  EXPECT_EQ(DetermineParameter("a", 1.0 / (1 + 2.0), 1.0, false).status, "weak");
  EXPECT_EQ(DetermineParameter("a", 1.0 / (1 + 0.05), 1.0, false).status, "not determined");
  EXPECT_NEAR(DetermineParameter("a", 1.0 / (1 + 2.0), 1.0, false).data_information_ratio, 2.0,
              1e-12);
  EXPECT_EQ(DetermineParameter("a", 0.01, 0.0, false).status, "determined");
  EXPECT_EQ(DetermineParameter("a", 0.01, 0.0, true).status, "not determined");
  EXPECT_FALSE(std::isfinite(DetermineParameter("a", 0.01, 0.0, true).sigma));
}

TEST(Determination, WeakDirectionNamed) {
  // b (prior 2) and c (prior 1) nearly degenerate: well determined b - 2c,
  // b + 2c left at 0.8 of the prior; a well determined.
  const std::vector<std::string> names = {"a", "b", "c", "no_prior"};
  Eigen::VectorXd prior(4);
  prior << 1.0, 2.0, 1.0, 0.0;
  Eigen::Matrix2d V;  // in prior units: u = (1, 1)/sqrt2 weak, (1, -1)/sqrt2 strong
  V << 1, 1, 1, -1;
  V /= std::sqrt(2.0);
  const Eigen::Matrix2d Cn = V * Eigen::Vector2d(0.64, 1e-4).asDiagonal() * V.transpose();
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(4, 4);
  C(0, 0) = 1e-4;
  C(3, 3) = 5.0;
  for (int i = 0; i < 2; ++i) {
    for (int k = 0; k < 2; ++k) C(1 + i, 1 + k) = Cn(i, k) * prior[1 + i] * prior[1 + k];
  }
  const auto w = WeakDirections(names, prior, C);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NEAR(w[0].sigma_over_prior, 0.8, 1e-9);
  EXPECT_NEAR(w[0].data_information_ratio, 1 / 0.64 - 1, 1e-9);
  ASSERT_EQ(w[0].components.size(), 2u);
  EXPECT_EQ(w[0].components[0].first, "b");
  EXPECT_NEAR(w[0].components[0].second, std::sqrt(0.5), 1e-9);
  EXPECT_NEAR(w[0].components[1].second, std::sqrt(0.5), 1e-9);
}

// The output check of the solver tests finds non-finite values, not words.
TEST(SolverTestUtil, FileHasNonFiniteFindsValuesNotWords) {
  const std::string dir = std::string(PT_BINARY_DIR) + "/test_scratch/solver_test_util";
  std::filesystem::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir + "/" + name) << text;
    return dir + "/" + name;
  };
  EXPECT_FALSE(
      FileHasNonFinite(write("ok.json", "{\"note\": \"information, infinite\", \"x\": 1.5}")));
  EXPECT_TRUE(FileHasNonFinite(write("nan.json", "{\"x\": NaN}")));
  EXPECT_FALSE(FileHasNonFinite(write("ok.csv", "frame,x\n1,0.5\n2,-3e-4\n")));
  EXPECT_TRUE(FileHasNonFinite(write("nan.csv", "frame,x\n1,nan\n")));
  EXPECT_TRUE(FileHasNonFinite(write("inf.csv", "frame,x\n1,-inf\n")));
  EXPECT_TRUE(FileHasNonFinite(dir + "/missing.csv"));
}

}  // namespace
}  // namespace pt
