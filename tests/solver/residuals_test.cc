// Residuals and gauge of the solve (solver/residuals.h), on the real camera
// model of the sample shot handheld_48 (its lens files; truth/ not read):
// - the analytic reprojection Jacobian against autodiff, autodiff against
//   central differences, both in the SE3 tangent space;
// - the first-pose gauge manifold: Ceres' manifold invariants, position and
//   yaw unchanged by Plus;
// - a small synthetic bundle adjustment (points projected through the real
//   camera, seeded 0.3 px noise) converging from a perturbed start, with the
//   gauge holding the first position and yaw exactly.
#include "solver/residuals.h"

#include <gtest/gtest.h>

#include <memory>
#include <random>

#include "ceres/ceres.h"
#include "ceres/manifold_test_utils.h"
#include "lensmodel/shot_lens.h"
#include "lie/manifold.h"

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

const std::string kShot = std::string(PT_SHARED_DIR) + "/reference/sample_shots/handheld_48";

struct Fixture {
  CookeCamera camera;
  SE3d T_B_C;
};

Fixture MakeCamera(int index = 0) {
  auto lens = ShotLens::Load(kShot);
  if (!lens.ok()) throw std::runtime_error(lens.error());
  CookeCamera cam = lens->CameraAtIndex(index);
  const Eigen::Isometry3d T = cam.T_B_C();
  return {cam, SE3d(Eigen::Matrix3d(T.linear()), Eigen::Vector3d(T.translation()))};
}

// A random pose and a point in front of the camera, inside the image.
void RandomConfig(std::mt19937* rng, const Fixture& fx, std::array<double, 7>* T_W_B,
                  Eigen::Vector3d* p_W) {
  std::uniform_real_distribution<double> u(-1, 1);
  const SE3d T(SO3d::exp(Eigen::Vector3d(u(*rng), u(*rng), u(*rng)) * 2.0),
               Eigen::Vector3d(u(*rng), u(*rng), u(*rng)));
  T.WriteData(T_W_B->data());
  const double z = 0.5 + 3.0 * (u(*rng) + 1);
  const Eigen::Vector3d p_C(0.4 * z * u(*rng), 0.2 * z * u(*rng), z);
  *p_W = T * (fx.T_B_C * p_C);
}

// Tangent Jacobian 2 x 6 of a cost's pose block = ambient (2 x 7) * PlusJacobian (7 x 6).
void Evaluate(const ceres::CostFunction& cost, const std::array<double, 7>& T,
              const Eigen::Vector3d& p, Eigen::Vector2d* r, Eigen::Matrix<double, 2, 6>* J_pose,
              Eigen::Matrix<double, 2, 3>* J_point) {
  const double* params[2] = {T.data(), p.data()};
  Eigen::Matrix<double, 2, 7, Eigen::RowMajor> Ja;
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> Jp;
  double* jac[2] = {Ja.data(), Jp.data()};
  ASSERT_TRUE(cost.Evaluate(params, r->data(), jac));
  Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P;
  SE3Manifold().PlusJacobian(T.data(), P.data());
  *J_pose = Ja * P;
  *J_point = Jp;
}

TEST(Reprojection, AnalyticJacobianMatchesAutodiff) {
  const Fixture fx = MakeCamera();
  std::mt19937 rng(11);
  const SE3d T_C_B = fx.T_B_C.inverse();
  for (int trial = 0; trial < 200; ++trial) {
    std::array<double, 7> T;
    Eigen::Vector3d p;
    RandomConfig(&rng, fx, &T, &p);
    const Eigen::Vector2d uv(900 + trial, 500 - trial);
    std::unique_ptr<ceres::CostFunction> ad(
        ReprojectionResidual::CreateAutoDiff(&fx.camera, T_C_B, uv, 0.3));
    ReprojectionCostAnalytic an(&fx.camera, T_C_B, uv, 0.3);
    Eigen::Vector2d r1, r2;
    Eigen::Matrix<double, 2, 6> Jt1, Jt2;
    Eigen::Matrix<double, 2, 3> Jp1, Jp2;
    Evaluate(*ad, T, p, &r1, &Jt1, &Jp1);
    Evaluate(an, T, p, &r2, &Jt2, &Jp2);
    EXPECT_LT((r1 - r2).norm(), 1e-9 * (1 + r1.norm())) << trial;
    EXPECT_LT((Jt1 - Jt2).norm(), 1e-8 * Jt1.norm()) << trial << "\n" << Jt1 << "\n" << Jt2;
    EXPECT_LT((Jp1 - Jp2).norm(), 1e-8 * Jp1.norm()) << trial;
  }
}

TEST(Reprojection, AutodiffMatchesCentralDifferences) {
  const Fixture fx = MakeCamera();
  std::mt19937 rng(12);
  const SE3d T_C_B = fx.T_B_C.inverse();
  SE3Manifold m;
  for (int trial = 0; trial < 50; ++trial) {
    std::array<double, 7> T;
    Eigen::Vector3d p;
    RandomConfig(&rng, fx, &T, &p);
    std::unique_ptr<ceres::CostFunction> ad(
        ReprojectionResidual::CreateAutoDiff(&fx.camera, T_C_B, Eigen::Vector2d(960, 540), 0.3));
    Eigen::Vector2d r;
    Eigen::Matrix<double, 2, 6> Jt;
    Eigen::Matrix<double, 2, 3> Jp;
    Evaluate(*ad, T, p, &r, &Jt, &Jp);
    auto res = [&](const std::array<double, 7>& Tx, const Eigen::Vector3d& px) {
      const double* params[2] = {Tx.data(), px.data()};
      Eigen::Vector2d out;
      EXPECT_TRUE(ad->Evaluate(params, out.data(), nullptr));
      return out;
    };
    const double h = 1e-6;
    for (int i = 0; i < 6; ++i) {
      Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
      d[i] = h;
      std::array<double, 7> Tp, Tm;
      m.Plus(T.data(), d.data(), Tp.data());
      d[i] = -h;
      m.Plus(T.data(), d.data(), Tm.data());
      const Eigen::Vector2d num = (res(Tp, p) - res(Tm, p)) / (2 * h);
      EXPECT_LT((num - Jt.col(i)).norm(), 1e-5 * (1 + Jt.norm())) << trial << " col " << i;
    }
    for (int i = 0; i < 3; ++i) {
      Eigen::Vector3d pp = p, pm = p;
      pp[i] += h;
      pm[i] -= h;
      const Eigen::Vector2d num = (res(T, pp) - res(T, pm)) / (2 * h);
      EXPECT_LT((num - Jp.col(i)).norm(), 1e-5 * (1 + Jp.norm())) << trial << " point " << i;
    }
  }
}

TEST(Gauge, ManifoldInvariantsAndFixedPositionYaw) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::Quaterniond q_ref(
        SO3d::exp(Eigen::Vector3d(u(rng), u(rng), u(rng)) * 2.5).unit_quaternion());
    const Eigen::Vector3d t_ref(u(rng), u(rng), u(rng));
    FirstPoseGaugeManifold manifold(new FirstPoseGaugeChart(q_ref, t_ref));
    // A point x of the manifold (tilted reference) and increments.
    std::array<double, 7> ref, x, y;
    SE3d(SO3d(q_ref), t_ref).WriteData(ref.data());
    const double h0[2] = {0.3 * u(rng), 0.3 * u(rng)};
    manifold.Plus(ref.data(), h0, x.data());
    const Eigen::Vector2d delta(0.2 * u(rng), 0.2 * u(rng));
    manifold.Plus(x.data(), delta.data(), y.data());
    const Vector xv = Eigen::Map<Eigen::Matrix<double, 7, 1>>(x.data());
    const Vector yv = Eigen::Map<Eigen::Matrix<double, 7, 1>>(y.data());
    const Vector dv = delta;
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, xv, dv, yv, 1e-9);
    // Position and yaw (twist about world z relative to the reference) fixed.
    for (const auto* z : {&x, &y}) {
      const SE3d T = SE3d::FromData(z->data());
      EXPECT_LT((T.translation() - t_ref).norm(), 1e-15);
      const Eigen::Quaterniond rel = T.unit_quaternion() * q_ref.conjugate();
      EXPECT_LT(std::abs(TwistAboutZ(rel)), 1e-12);
    }
  }
}

// Prior on the world vertical seen in a pose's body frame, R^T e_z (what
// gravity gives a visual-inertial solve): (R^T e_z - g0) / 1e-4. Invariant to
// a rotation about world z and to a translation, like the solve's own cost.
struct VerticalPrior {
  Eigen::Vector3d g0;
  template <typename S>
  bool operator()(const S* x, S* r) const {
    const Eigen::Matrix<S, 3, 1> g =
        SO3<S>::FromData(x).inverse() * Eigen::Matrix<S, 3, 1>(S(0), S(0), S(1));
    for (int i = 0; i < 3; ++i) r[i] = (g[i] - S(g0[i])) / S(1e-4);
    return true;
  }
};

// A small bundle adjustment: 10 frames on an arc, 150 points 1-5 m away.
TEST(SyntheticBa, ConvergesFromPerturbedStartWithGaugeHeld) {
  const Fixture fx = MakeCamera();
  std::mt19937 rng(14);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::uniform_real_distribution<double> u(-1, 1);
  const int nf = 10, np = 150;
  // Truth: camera looking along +y of W (C z forward), body from T_B_C.
  Eigen::Matrix3d R_W_C0;
  R_W_C0 << 1, 0, 0, 0, 0, 1, 0, -1, 0;  // C x = W x, C y = -W z, C z = W y
  std::vector<SE3d> T_W_B_true(nf);
  for (int k = 0; k < nf; ++k) {
    const SE3d T_W_C(SO3d::exp(Eigen::Vector3d(0.02 * k, 0.01 * std::sin(k), 0.03 * k)) *
                         SO3d::FromMatrix(R_W_C0),
                     Eigen::Vector3d(0.05 * k, 0.01 * k * k, 0.02 * std::sin(k)));
    T_W_B_true[k] = T_W_C * fx.T_B_C.inverse();
  }
  std::vector<Eigen::Vector3d> pts_true(np);
  for (auto& p : pts_true) {
    const double z = 1.0 + 2.0 * (u(rng) + 1);
    p = (T_W_B_true[0] * fx.T_B_C) * Eigen::Vector3d(0.4 * z * u(rng), 0.25 * z * u(rng), z);
  }
  struct Obs {
    int k, j;
    Eigen::Vector2d uv;
  };
  std::vector<Obs> obs;
  for (int k = 0; k < nf; ++k) {
    const SE3d T_C_W = (T_W_B_true[k] * fx.T_B_C).inverse();
    for (int j = 0; j < np; ++j) {
      Eigen::Vector2d uv;
      if (!fx.camera.Project(T_C_W * pts_true[j], &uv)) continue;
      if (uv.x() < 0 || uv.y() < 0 || uv.x() > 1919 || uv.y() > 1079) continue;
      obs.push_back({k, j, uv + Eigen::Vector2d(noise(rng), noise(rng))});
    }
  }
  ASSERT_GT(obs.size(), size_t(nf * np / 2));

  // Perturbed start: 1 cm / 0.5 deg on poses (not the first), 5 cm on points.
  std::vector<std::array<double, 7>> T(nf);
  std::vector<std::array<double, 3>> P(np);
  for (int k = 0; k < nf; ++k) {
    SE3d Tk = T_W_B_true[k];
    if (k > 0) {
      Tk = Tk * SE3d::exp((Eigen::Matrix<double, 6, 1>() << 0.01 * u(rng), 0.01 * u(rng),
                           0.01 * u(rng), 0.009 * u(rng), 0.009 * u(rng), 0.009 * u(rng))
                              .finished());
    }
    Tk.WriteData(T[k].data());
  }
  for (int j = 0; j < np; ++j) {
    for (int i = 0; i < 3; ++i) P[j][i] = pts_true[j][i] + 0.05 * u(rng);
  }

  const std::vector<std::array<double, 7>> T_start = T;
  const std::vector<std::array<double, 3>> P_start = P;
  // gauge_by_prior: the first pose on SE3Manifold with GaugePriorResidual
  // (what the bundle adjustment does, solver/bundle_adjust.cc) instead of
  // FirstPoseGaugeManifold.
  auto build = [&](ceres::Problem* problem, std::vector<std::array<double, 7>>* Tv,
                   std::vector<std::array<double, 3>>* Pv, bool gauge_by_prior = false) {
    const SE3d T0 = SE3d::FromData((*Tv)[0].data());
    if (gauge_by_prior) {
      problem->AddParameterBlock((*Tv)[0].data(), 7, new SE3Manifold);
      problem->AddResidualBlock(
          new ceres::AutoDiffCostFunction<GaugePriorResidual, 4, 7>(
              new GaugePriorResidual(T0.unit_quaternion(), T0.translation(), 1e-6, 1e-6)),
          nullptr, (*Tv)[0].data());
    } else {
      problem->AddParameterBlock((*Tv)[0].data(), 7,
                                 new FirstPoseGaugeManifold(new FirstPoseGaugeChart(
                                     T0.unit_quaternion(), T0.translation())));
    }
    for (int k = 1; k < nf; ++k) problem->AddParameterBlock((*Tv)[k].data(), 7, new SE3Manifold);
    for (const Obs& o : obs) {
      problem->AddResidualBlock(
          new ReprojectionCostAnalytic(&fx.camera, fx.T_B_C.inverse(), o.uv, 0.3), nullptr,
          (*Tv)[o.k].data(), (*Pv)[o.j].data());
    }
    // Vision only: two tilts and the scale remain; hold the scale by the
    // first-last distance and the tilt by the last frame's vertical, priors
    // that, like gravity and the IMU, leave the yaw and the position a gauge
    // (the gauge test is about the first frame only).
    const Eigen::Vector3d g_last = T_W_B_true[nf - 1].so3().inverse() * Eigen::Vector3d::UnitZ();
    problem->AddResidualBlock(
        new ceres::AutoDiffCostFunction<VerticalPrior, 3, 7>(new VerticalPrior{g_last}), nullptr,
        (*Tv)[nf - 1].data());
    const double d_true = (T_W_B_true[nf - 1].translation() - T_W_B_true[0].translation()).norm();
    problem->AddResidualBlock(new ceres::AutoDiffCostFunction<DistancePriorResidual, 1, 7, 7>(
                                  new DistancePriorResidual(d_true, 1e-4)),
                              nullptr, (*Tv)[0].data(), (*Tv)[nf - 1].data());
  };
  ceres::Problem problem;
  build(&problem, &T, &P);
  ceres::Solver::Options opt;
  opt.linear_solver_type = ceres::DENSE_SCHUR;
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (auto& p : P) ordering->AddElementToGroup(p.data(), 0);
  for (auto& t : T) ordering->AddElementToGroup(t.data(), 1);
  opt.linear_solver_ordering = ordering;
  opt.max_num_iterations = 100;
  opt.function_tolerance = 1e-12;
  ceres::Solver::Summary summary;
  ceres::Solve(opt, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();

  // The cost at the truth (same residuals): the optimum can only be lower.
  std::vector<std::array<double, 7>> Tt(nf);
  std::vector<std::array<double, 3>> Pt(np);
  for (int k = 0; k < nf; ++k) T_W_B_true[k].WriteData(Tt[k].data());
  for (int j = 0; j < np; ++j) {
    for (int i = 0; i < 3; ++i) Pt[j][i] = pts_true[j][i];
  }
  ceres::Problem truth_problem;
  build(&truth_problem, &Tt, &Pt);
  double cost_truth = 0;
  truth_problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost_truth, nullptr, nullptr, nullptr);
  EXPECT_LE(summary.final_cost, cost_truth * (1 + 1e-9));
  // Whitened residuals: the final cost is ~ (m - n) / 2 for m residuals and n
  // free parameters; 5 sigma of the chi-square spread sqrt(2 (m - n)) / 2.
  const double m = 2.0 * obs.size(), n = 6.0 * (nf - 1) + 2 + 3.0 * np;
  EXPECT_NEAR(summary.final_cost, (m - n) / 2, 5 * std::sqrt(2 * (m - n)) / 2);

  // Gauge: first position and yaw exactly as before.
  const SE3d T0 = SE3d::FromData(T[0].data());
  EXPECT_LT((T0.translation() - T_W_B_true[0].translation()).norm(), 1e-12);
  EXPECT_LT(
      std::abs(TwistAboutZ(T0.unit_quaternion() * T_W_B_true[0].unit_quaternion().conjugate())),
      1e-12);
  // Poses relative to the first frame (the vision-only problem keeps a free
  // tilt about the first position; relative poses do not see it): 0.3 px
  // over ~100 points at f ~ 1500 px -> ~2e-5 rad per pose; the bounds below
  // are ~25x that (positions: times the 1-5 m depths).
  const SE3d T0_est = SE3d::FromData(T[0].data());
  for (int k = 1; k < nf; ++k) {
    const SE3d rel_true = T_W_B_true[0].inverse() * T_W_B_true[k];
    const SE3d rel_est = T0_est.inverse() * SE3d::FromData(T[k].data());
    const SE3d e = rel_true.inverse() * rel_est;
    EXPECT_LT(e.so3().log().norm() * 180 / M_PI, 0.03) << k;
    EXPECT_LT(e.translation().norm(), 2e-3) << k;
  }

  // The gauge held by the prior instead: the same optimum. The prior's 1e-6
  // sigmas against the ~2e-5 rad / ~1e-4 m of a pose's own noise leave the
  // first pose within ~1e-9 of its start, so the solutions agree to far
  // below the noise (bounds 1e-7 rad / 1e-7 m, the solver's tolerance).
  std::vector<std::array<double, 7>> T2 = T_start;
  std::vector<std::array<double, 3>> P2 = P_start;
  ceres::Problem problem2;
  build(&problem2, &T2, &P2, /*gauge_by_prior=*/true);
  ASSERT_EQ(problem2.ParameterBlockTangentSize(T2[0].data()), 6);
  auto ordering2 = std::make_shared<ceres::ParameterBlockOrdering>();
  for (auto& p : P2) ordering2->AddElementToGroup(p.data(), 0);
  for (auto& t : T2) ordering2->AddElementToGroup(t.data(), 1);
  opt.linear_solver_ordering = ordering2;
  ceres::Solver::Summary summary2;
  ceres::Solve(opt, &problem2, &summary2);
  ASSERT_TRUE(summary2.IsSolutionUsable()) << summary2.FullReport();
  for (int k = 0; k < nf; ++k) {
    const SE3d e = SE3d::FromData(T[k].data()).inverse() * SE3d::FromData(T2[k].data());
    EXPECT_LT(e.so3().log().norm(), 1e-7) << k;
    EXPECT_LT(e.translation().norm(), 1e-7) << k;
  }
  for (int j = 0; j < np; ++j) {
    EXPECT_LT((Eigen::Vector3d(P[j].data()) - Eigen::Vector3d(P2[j].data())).norm(), 1e-7) << j;
  }
}

// GaugePriorResidual: zero for a pure swing (a rotation about a horizontal
// world axis) and for the reference; the twist about world z and the
// translation, whitened, otherwise; q and -q the same.
TEST(Gauge, PriorMeasuresTwistAndTranslationOnly) {
  std::mt19937 rng(15);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::Quaterniond q_ref(
        SO3d::exp(Eigen::Vector3d(u(rng), u(rng), u(rng)) * 2.5).unit_quaternion());
    const Eigen::Vector3d t_ref(u(rng), u(rng), u(rng));
    const double sr = 1e-3, sm = 2e-3;
    const GaugePriorResidual prior(q_ref, t_ref, sr, sm);
    const double c = 2.0 * u(rng);  // twist, |c| < pi
    const Eigen::Vector3d dt(u(rng), u(rng), u(rng));
    const SO3d swing = SO3d::exp(Eigen::Vector3d(u(rng), u(rng), 0.0));
    const SO3d twist = SO3d::exp(Eigen::Vector3d(0.0, 0.0, c));
    for (int sign : {1, -1}) {
      for (bool with_twist : {false, true}) {
        const SO3d R = (with_twist ? swing * twist : swing) * SO3d(q_ref);
        std::array<double, 7> x;
        SE3d(R, t_ref + dt).WriteData(x.data());
        if (sign < 0) {
          for (int i = 0; i < 4; ++i) x[i] = -x[i];
        }
        double r[4];
        ASSERT_TRUE(prior(x.data(), r));
        EXPECT_NEAR(r[0], with_twist ? c / sr : 0.0, 1e-9) << trial;
        for (int i = 0; i < 3; ++i) EXPECT_NEAR(r[1 + i], dt[i] / sm, 1e-9) << trial;
      }
    }
  }
}

}  // namespace
}  // namespace pt
