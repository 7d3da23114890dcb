// The keyframed solve's pieces (solver/keyframes.h, solver/residuals.h), on
// the real camera model of the sample shot handheld_48 (its lens files; truth/
// not read):
// - ReprojectionSimilarityCost: analytic Jacobians against the autodiff twin
//   (pose block in the SE3 tangent space, similarity block as is), at scales
//   and tilts away from the identity;
// - SimilarityTransformPoint at the identity and its inverse direction;
// - RefinePoint: from a start 20 % off in depth, back to the point that
//   generated exact observations; with 0.3 px noise, within the spread the
//   noise allows; an outlier down-weighted by the Huber loss;
// - TriangulateObservations: exact rays -> the point; parallel rays refused;
// - SelectKeyframes / SubsetFrames: indices, renumbered observations;
// - PropagateState against the closed form of constant acceleration and
//   rotation rate.
#include "solver/keyframes.h"

#include <gtest/gtest.h>

#include <memory>
#include <random>

#include "ceres/ceres.h"
#include "lensmodel/shot_lens.h"
#include "lie/manifold.h"
#include "solver/residuals.h"

namespace pt {
namespace {

const std::string kShot = std::string(PT_SHARED_DIR) + "/reference/sample_shots/handheld_48";

CookeCamera LoadCamera() {
  auto lens = ShotLens::Load(kShot);
  if (!lens.ok()) throw std::runtime_error(lens.error());
  return lens->CameraAtIndex(0);
}

SE3d ToSE3(const Eigen::Isometry3d& T) {
  return SE3d(Eigen::Matrix3d(T.linear()), Eigen::Vector3d(T.translation()));
}

TEST(Similarity, TransformPointIdentityAndScale) {
  const Eigen::Vector3d c(1, 2, 3), p(4, -1, 7);
  const double id[3] = {1, 0, 0};
  EXPECT_LT((SimilarityTransformPoint(id, c, p) - p).norm(), 1e-15);
  const double twice[3] = {2, 0, 0};
  EXPECT_LT((SimilarityTransformPoint(twice, c, p) - (c + 2 * (p - c))).norm(), 1e-14);
  // A tilt about world x by a: the x coordinate relative to c is unchanged,
  // the distance to c too.
  const double tilt[3] = {1, 0.1, 0};
  const Eigen::Vector3d q = SimilarityTransformPoint(tilt, c, p);
  EXPECT_NEAR(q.x(), p.x(), 1e-14);
  EXPECT_NEAR((q - c).norm(), (p - c).norm(), 1e-13);
  EXPECT_GT((q - p).norm(), 0.1);
}

TEST(Similarity, AnalyticJacobianMatchesAutodiff) {
  const CookeCamera cam = LoadCamera();
  const SE3d T_B_C = ToSE3(cam.T_B_C());
  const SE3d T_C_B = T_B_C.inverse();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  int evaluated = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const SE3d T(SO3d::exp(Eigen::Vector3d(u(rng), u(rng), u(rng))),
                 Eigen::Vector3d(u(rng), u(rng), u(rng)));
    std::array<double, 7> Td;
    T.WriteData(Td.data());
    const double x[3] = {1.0 + 0.2 * u(rng), 0.3 * u(rng), 0.3 * u(rng)};
    const Eigen::Vector3d c(u(rng), u(rng), u(rng));
    // The point whose transform lies in front of the camera.
    const double z = 1.0 + 4.0 * (u(rng) + 1);
    const Eigen::Vector3d q_W = T * (T_B_C * Eigen::Vector3d(0.3 * z * u(rng), 0.2 * z * u(rng), z));
    const Eigen::Vector3d p_W =
        c + (SO3d::exp(Eigen::Vector3d(x[1], x[2], 0)).inverse() * (q_W - c)) / x[0];
    const Eigen::Vector2d uv(800 + trial, 600 - trial);
    ceres::AutoDiffCostFunction<ReprojectionSimilarityResidual, 2, 7, 3> ad(
        new ReprojectionSimilarityResidual(&cam, T_C_B, uv, 0.3, p_W, c));
    ReprojectionSimilarityCost an(&cam, T_C_B, uv, 0.3, p_W, c);
    const double* params[2] = {Td.data(), x};
    Eigen::Vector2d r1, r2;
    Eigen::Matrix<double, 2, 7, Eigen::RowMajor> Ja1, Ja2;
    Eigen::Matrix<double, 2, 3, Eigen::RowMajor> Js1, Js2;
    double* j1[2] = {Ja1.data(), Js1.data()};
    double* j2[2] = {Ja2.data(), Js2.data()};
    const bool ok1 = ad.Evaluate(params, r1.data(), j1);
    const bool ok2 = an.Evaluate(params, r2.data(), j2);
    ASSERT_EQ(ok1, ok2) << trial;
    if (!ok1) continue;
    ++evaluated;
    Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P;
    SE3Manifold().PlusJacobian(Td.data(), P.data());
    const Eigen::Matrix<double, 2, 6> Jt1 = Ja1 * P, Jt2 = Ja2 * P;
    EXPECT_LT((r1 - r2).norm(), 1e-9 * (1 + r1.norm())) << trial;
    EXPECT_LT((Jt1 - Jt2).norm(), 1e-8 * Jt1.norm()) << trial;
    EXPECT_LT((Js1 - Js2).norm(), 1e-8 * Js1.norm()) << trial << "\n" << Js1 << "\n" << Js2;
  }
  EXPECT_GT(evaluated, 150);
}

// A small scene: nf camera poses on an arc looking at a point, the point's
// observations through the real camera.
struct Scene {
  SolverInput in;
  std::vector<SE3d> T_W_C;
  Eigen::Vector3d P;
};

Scene MakeScene(int nf, double noise_px, unsigned seed) {
  Scene s;
  const CookeCamera cam = LoadCamera();
  const SE3d T_B_C = ToSE3(cam.T_B_C());
  s.P = Eigen::Vector3d(0.2, -0.1, 5.0);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, noise_px);
  s.in.track_ids = {7};
  for (int k = 0; k < nf; ++k) {
    const double a = 0.3 * (double(k) / std::max(1, nf - 1) - 0.5);  // +-0.15 rad about y
    const SE3d T_W_C(SO3d::exp(Eigen::Vector3d(0, a, 0)),
                     Eigen::Vector3d(-5.0 * std::sin(a), 0, 5.0 - 5.0 * std::cos(a)));
    s.T_W_C.push_back(T_W_C);
    FrameInput f;
    f.frame = 1000 + k;
    f.poll_ns = int64_t(k) * 41666667;
    f.poll_interpolated = false;
    f.T_B_C = T_B_C;
    s.in.frames.push_back(f);
    s.in.cameras.push_back(cam);
    Eigen::Vector2d uv;
    if (!cam.Project(T_W_C.inverse() * s.P, &uv)) throw std::runtime_error("scene point");
    Observation o;
    o.frame_index = k;
    o.landmark_index = 0;
    o.uv = uv + Eigen::Vector2d(n(rng), n(rng));
    s.in.observations.push_back(o);
  }
  return s;
}

std::vector<int> AllObs(const Scene& s) {
  std::vector<int> v(s.in.observations.size());
  for (size_t i = 0; i < v.size(); ++i) v[i] = int(i);
  return v;
}

TEST(RefinePoint, ExactObservationsGiveThePoint) {
  const Scene s = MakeScene(12, 0.0, 1);
  Eigen::Vector3d P = s.P * 1.2 + Eigen::Vector3d(0.1, 0.05, 0);
  ASSERT_TRUE(RefinePoint(s.in, s.T_W_C, AllObs(s), 0.3, 2.0, &P));
  EXPECT_LT((P - s.P).norm(), 1e-7) << P.transpose();
}

TEST(RefinePoint, NoiseAndAnOutlier) {
  // 0.3 px noise: the depth spread over seeds is what the geometry allows
  // (baseline 1.5 m at 5 m, f ~ 1900 px: a few mm); one observation moved by
  // 40 px must not pull the point by more than a fraction of that.
  double worst = 0, worst_outlier = 0, worst_ls = 0;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    Scene s = MakeScene(12, 0.3, seed);
    Eigen::Vector3d P = s.P * 0.8;
    ASSERT_TRUE(RefinePoint(s.in, s.T_W_C, AllObs(s), 0.3, 2.0, &P));
    worst = std::max(worst, (P - s.P).norm());
    s.in.observations[5].uv += Eigen::Vector2d(40, -25);
    Eigen::Vector3d Q = s.P * 0.8;
    ASSERT_TRUE(RefinePoint(s.in, s.T_W_C, AllObs(s), 0.3, 2.0, &Q));
    worst_outlier = std::max(worst_outlier, (Q - s.P).norm());
    // Plain least squares (Huber threshold out of reach) is pulled further.
    Eigen::Vector3d L = s.P * 0.8;
    ASSERT_TRUE(RefinePoint(s.in, s.T_W_C, AllObs(s), 0.3, 1e9, &L));
    worst_ls = std::max(worst_ls, (L - s.P).norm());
  }
  std::cerr << "refine: with the outlier and no robust loss " << worst_ls * 1e3 << " mm\n";
  EXPECT_GT(worst_ls, 3.0 * worst_outlier);
  std::cerr << "refine: worst error " << worst * 1e3 << " mm, with an outlier "
            << worst_outlier * 1e3 << " mm\n";
  EXPECT_LT(worst, 0.01);
  EXPECT_LT(worst_outlier, 0.03);
  EXPECT_GT(worst, 0.0);  // the noise is there
}

TEST(RefinePoint, TooFewObservations) {
  const Scene s = MakeScene(1, 0.0, 1);
  Eigen::Vector3d P = s.P;
  EXPECT_FALSE(RefinePoint(s.in, s.T_W_C, AllObs(s), 0.3, 2.0, &P));
}

TEST(Triangulate, RaysGiveThePointAndParallelRaysAreRefused) {
  const Scene s = MakeScene(8, 0.0, 1);
  Eigen::Vector3d P;
  ASSERT_TRUE(TriangulateObservations(s.in, s.T_W_C, AllObs(s), &P));
  // Midpoint triangulation of the non-central rays: exact for exact rays up
  // to the ray model's own accuracy.
  EXPECT_LT((P - s.P).norm(), 1e-5) << P.transpose();
  // All cameras at the same pose: parallel rays.
  Scene t = MakeScene(8, 0.0, 1);
  for (auto& T : t.T_W_C) T = t.T_W_C[0];
  for (auto& o : t.in.observations) o.uv = t.in.observations[0].uv;
  EXPECT_FALSE(TriangulateObservations(t.in, t.T_W_C, AllObs(t), &P));
}

TEST(Keyframes, SelectAndSubset) {
  EXPECT_EQ(SelectKeyframes(10, 4), (std::vector<int>{0, 4, 8, 9}));
  EXPECT_EQ(SelectKeyframes(9, 4), (std::vector<int>{0, 4, 8}));
  EXPECT_EQ(SelectKeyframes(3, 1), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(SelectKeyframes(1, 4), (std::vector<int>{0}));
  EXPECT_TRUE(SelectKeyframes(0, 4).empty());
  const Scene s = MakeScene(10, 0.0, 1);
  const SolverInput k = SubsetFrames(s.in, {0, 4, 8, 9});
  ASSERT_EQ(k.frames.size(), 4u);
  ASSERT_EQ(k.cameras.size(), 4u);
  ASSERT_EQ(k.observations.size(), 4u);
  EXPECT_EQ(k.frames[1].frame, 1004);
  EXPECT_EQ(k.observations[2].frame_index, 2);
  EXPECT_EQ(k.observations[2].uv, s.in.observations[8].uv);
  EXPECT_EQ(k.track_ids, s.in.track_ids);
}

TEST(Keyframes, PropagateStateMatchesClosedForm) {
  // Body rotating at w (constant, body frame), accelerometer reading f
  // constant in the body: with R(t) = R0 Exp(w t), the preintegrated deltas of
  // a window of length T are dR = Exp(w T), dv = int_0^T Exp(w t) f dt,
  // dp = int_0^T int_0^t Exp(w s) f ds dt (evaluated numerically here), and
  // the state at T must equal the direct integration of v' = R f + g, p' = v.
  const Eigen::Vector3d w(0.3, -0.2, 0.5), f(0.5, -1.0, 9.9), g(0, 0, -9.80665);
  const double T = 0.2;
  const int n = 20000;
  const double h = T / n;
  PreintegratedImu pim;
  pim.dt_s = T;
  SO3d R = SO3d();
  Eigen::Vector3d dv = Eigen::Vector3d::Zero(), dp = Eigen::Vector3d::Zero();
  const SE3d T0(SO3d::exp(Eigen::Vector3d(0.1, 0.2, -0.3)), Eigen::Vector3d(1, 2, 3));
  const Eigen::Vector3d v0(0.4, -0.1, 0.2);
  Eigen::Vector3d v = v0, p = T0.translation();
  for (int i = 0; i < n; ++i) {
    // Midpoint rule on both integrations.
    const SO3d Rm = R * SO3d::exp(w * (0.5 * h));
    const Eigen::Vector3d a_body = Rm * f;
    dp += dv * h + 0.5 * a_body * h * h;
    dv += a_body * h;
    const Eigen::Vector3d a_world = T0.so3() * a_body + g;
    p += v * h + 0.5 * a_world * h * h;
    v += a_world * h;
    R = R * SO3d::exp(w * h);
  }
  pim.dR = R;
  pim.dv = dv;
  pim.dp = dp;
  SE3d T1;
  Eigen::Vector3d v1;
  PropagateState(pim, g, T0, v0, &T1, &v1);
  EXPECT_LT((v1 - v).norm(), 1e-9);
  EXPECT_LT((T1.translation() - p).norm(), 1e-9);
  EXPECT_LT((T1.so3().inverse() * (T0.so3() * SO3d::exp(w * T))).log().norm(), 1e-12);
}

}  // namespace
}  // namespace pt
