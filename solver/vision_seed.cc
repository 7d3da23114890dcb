#include "solver/vision_seed.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

#include "ceres/ceres.h"
#include "lie/so3.h"
#include "solver/epipolar_pose.h"
#include "solver/median.h"
#include "solver/ordering.h"
#include "solver/residuals.h"
#include "solver/triangulate.h"

namespace pt {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

std::vector<Mat3> ChainWahba(const SolverInput& in, const Rays& rays,
                             std::vector<std::string>* warnings) {
  const int nf = int(in.frames.size());
  std::vector<std::vector<int>> obs_of_frame(nf);
  for (size_t i = 0; i < in.observations.size(); ++i) {
    if (rays.ok[i]) obs_of_frame[in.observations[i].frame_index].push_back(int(i));
  }
  std::vector<Mat3> R(nf, Mat3::Identity());
  std::vector<int> in_prev(in.track_ids.size(), -1);
  int weak = 0;
  for (int k = 0; k + 1 < nf; ++k) {
    for (int i : obs_of_frame[k]) in_prev[in.observations[i].landmark_index] = i;
    std::vector<Vec3> a, b;
    for (int i : obs_of_frame[k + 1]) {
      const int prev = in_prev[in.observations[i].landmark_index];
      if (prev < 0 || in.observations[prev].frame_index != k) continue;
      a.push_back(rays.d_B[prev]);
      b.push_back(rays.d_B[i]);
    }
    Mat3 Rk = Mat3::Identity();
    if (a.size() >= 5) {
      std::vector<double> w(a.size(), 1.0);
      for (int round = 0; round < 3; ++round) {
        Rk = WahbaRotation(a, b, w);
        if (round == 2) break;
        std::vector<double> ang(a.size());
        for (size_t m = 0; m < a.size(); ++m) {
          ang[m] = std::acos(std::clamp(a[m].dot(Rk * b[m]), -1.0, 1.0));
        }
        const double thr = 3.0 * std::max(MedianOf(ang), 1e-6);
        for (size_t m = 0; m < a.size(); ++m) w[m] = ang[m] <= thr ? 1.0 : 0.0;
      }
    } else {
      ++weak;
    }
    R[k + 1] = R[k] * Rk;
    for (int i : obs_of_frame[k]) in_prev[in.observations[i].landmark_index] = -1;
  }
  if (weak > 0) {
    warnings->push_back("--no-imu init: " + std::to_string(weak) +
                        " frame pair(s) with fewer than 5 common tracks (rotation seeded as "
                        "unchanged)");
  }
  return R;
}

namespace {

// Angle between two vectors (rad), robust near 0 and pi.
double AngleBetween(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// Ray residual against a world point (seed bundle adjustment and resection).
// Frame rotation R = R0 Exp(phi) (world from body), position p, body ray
// (d_B, o_B), point P (world):
//   d = R d_B,  o = p + R o_B,  r = weight * d x (P - o) / |P - o|,
// |r| / weight the sine of the angle between the observed ray and the
// direction to the point (rad; weight = f_px / sigma_px: track-noise sigmas).
// Returns false when P coincides with the ray origin.
template <typename T>
bool PointRayResidual(const Eigen::Matrix<T, 3, 3>& R, const T* p, const Vec3& d_B, const Vec3& o_B,
                      const T* P, double weight, T* r) {
  using V = Eigen::Matrix<T, 3, 1>;
  const V d = R * d_B.cast<T>();
  const V m = V(P[0] - p[0], P[1] - p[1], P[2] - p[2]) - R * o_B.cast<T>();
  const T n = m.norm();
  if (!(n > T(1e-12))) return false;
  const V c = d.cross(m) / n;
  for (int i = 0; i < 3; ++i) r[i] = T(weight) * c[i];
  return true;
}

// Blocks: phi (3), p (3), P (3).
struct SeedRayCost {
  Mat3 R0;
  Vec3 d_B, o_B;
  double weight;
  template <typename T>
  bool operator()(const T* phi, const T* p, const T* P, T* r) const {
    using V = Eigen::Matrix<T, 3, 1>;
    const Eigen::Matrix<T, 3, 3> R = R0.cast<T>() * SO3<T>::exp(V(phi[0], phi[1], phi[2])).matrix();
    return PointRayResidual<T>(R, p, d_B, o_B, P, weight, r);
  }
};

}  // namespace

// Pair choice: frames (a, a + s), s in a geometric set of strides, with at
// least 20 common tracks; parallax = median angle between the common
// bearings after the best rotation (Wahba) is removed: the flow rotation
// cannot explain, i.e. translation seen against depth variation (a lateral
// translation over a flat scene is partly absorbed into the rotation, so
// this under-counts, never over-counts). Score = n min(parallax / 2 deg, 1).
VisionSeed::Pair VisionSeed::ChoosePair() const {
  Pair best;
  std::vector<int> strides;
  for (double s = 1; s < nf_; s *= 1.5) {
    const int si = int(std::lround(s));
    if (strides.empty() || si != strides.back()) strides.push_back(si);
  }
  const double good = 2.0 * M_PI / 180.0;
  for (int s : strides) {
    for (int a = 0; a + s < nf_; ++a) {
      const int b = a + s;
      const auto c = Common(a, b);
      if (c.size() < 20) continue;
      std::vector<Vec3> da, db;
      for (const auto& [ia, ib] : c) {
        da.push_back(rays_.d_B[ia]);
        db.push_back(rays_.d_B[ib]);
      }
      const Mat3 Rw = WahbaRotation(da, db);
      std::vector<double> ang(da.size());
      for (size_t m = 0; m < da.size(); ++m) {
        ang[m] = std::acos(std::clamp(da[m].dot(Rw * db[m]), -1.0, 1.0));
      }
      Pair pr;
      pr.a = a;
      pr.b = b;
      pr.n = int(c.size());
      pr.parallax = MedianOf(ang);
      pr.score = pr.n * std::min(pr.parallax / good, 1.0);
      if (pr.score > best.score) best = pr;
    }
  }
  return best;
}

// Relative pose of a frame pair from the epipolar residual (RefineEpipolarPose,
// Huber at 3 sigma), several starts: the rotation guess (chained Wahba) with
// the linear baseline direction for it (the unit t minimising
// sum ((d_a x R d_b) . t)^2) and with each coordinate axis, plus the
// rotations of the essential matrix from the linear 8-point solve. Every
// refined solution is checked with both baseline signs for cheirality
// (triangulated depths positive in both frames); the lowest cost among those
// with >= 90% of the points in front wins.
bool VisionSeed::RelativePose(const Pair& pr, const Mat3& R_guess, Mat3* R_ab, Vec3* t_ab) const {
  const auto c = Common(pr.a, pr.b);
  std::vector<Vec3> da, db;
  std::vector<double> w;
  for (const auto& [ia, ib] : c) {
    da.push_back(rays_.d_B[ia]);
    db.push_back(rays_.d_B[ib]);
    w.push_back(0.5 * (Weight(ia) + Weight(ib)));
  }
  const size_t n = da.size();
  std::vector<Mat3> R_starts = {R_guess, WahbaRotation(da, db)};
  {
    // 8-point: d_a^T E d_b = 0, E = [t]x R.
    Eigen::MatrixXd A(n, 9);
    for (size_t m = 0; m < n; ++m) {
      for (int r = 0; r < 3; ++r) {
        for (int s = 0; s < 3; ++s) A(Eigen::Index(m), 3 * r + s) = da[m][r] * db[m][s];
      }
    }
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
    const Eigen::VectorXd e = svd.matrixV().col(8);
    Mat3 E;
    E << e[0], e[1], e[2], e[3], e[4], e[5], e[6], e[7], e[8];
    Eigen::JacobiSVD<Mat3> se(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Mat3 U = se.matrixU(), V = se.matrixV();
    if (U.determinant() < 0) U = -U;
    if (V.determinant() < 0) V = -V;
    Mat3 W;
    W << 0, -1, 0, 1, 0, 0, 0, 0, 1;
    R_starts.push_back(U * W * V.transpose());
    R_starts.push_back(U * W.transpose() * V.transpose());
  }
  double best_cost = std::numeric_limits<double>::infinity();
  bool found = false;
  for (const Mat3& R0 : R_starts) {
    std::vector<Vec3> t_starts = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
    t_starts.push_back(LinearBaseline(R0, da, db));
    for (const Vec3& t0 : t_starts) {
      Vec3 phi = Vec3::Zero(), t = t0.normalized();
      EpipolarPoseOptions eo;
      eo.max_iterations = 50;
      const EpipolarPoseSummary summary = RefineEpipolarPose(R0, da, db, w, &phi, &t, eo);
      if (!summary.usable) continue;
      const Mat3 R = R0 * SO3d::exp(phi).matrix();
      for (double sign : {1.0, -1.0}) {
        const Vec3 ts = sign * t;
        int front = 0, tot = 0;
        for (size_t m = 0; m < n; ++m) {
          // Depths (la, lb) along d_a and R d_b with la d_a = ts + lb R d_b.
          const Vec3 b = R * db[m];
          Eigen::Matrix<double, 3, 2> J;
          J << da[m], -b;
          const Eigen::Vector2d l = J.colPivHouseholderQr().solve(ts);
          if (std::abs(std::acos(std::clamp(da[m].dot(b), -1.0, 1.0))) < 1e-4) continue;
          ++tot;
          if (l[0] > 0 && l[1] > 0) ++front;
        }
        if (tot < 10 || front < 0.9 * tot) continue;
        if (summary.final_cost < best_cost) {
          best_cost = summary.final_cost;
          *R_ab = R;
          *t_ab = ts;
          found = true;
        }
      }
    }
  }
  return found;
}

// Triangulates landmark j from its observations in added frames if the
// widest angle between two of its rays is at least min_angle_rad and the
// point is in front of every one of them.
bool VisionSeed::Triangulate(int j, double min_angle_rad) {
  std::vector<Vec3> o, d;
  for (int i : obs_of_point_[j]) {
    if (!added_[in_.observations[i].frame_index]) continue;
    o.push_back(WorldOrigin(i));
    d.push_back(WorldDir(i));
  }
  if (d.size() < 2) return false;
  double widest = 0;
  for (size_t a = 0; a < d.size(); ++a) {
    widest = std::max(widest, std::acos(std::clamp(d[a].dot(d.front()), -1.0, 1.0)));
    widest = std::max(widest, std::acos(std::clamp(d[a].dot(d.back()), -1.0, 1.0)));
  }
  if (widest < min_angle_rad) return false;
  Vec3 P;
  // The seed's conditioning (solver/triangulate.h).
  if (!TriangulateMidpoint(o, d, MidpointConditioning{1e-10, 1.0}, &P)) return false;
  if (!InFrontOfRays(o, d, P)) return false;
  // The parallax at the point itself: the widest angle P subtends between
  // the ray origins (the angle between the observed directions above is not
  // it: two rays 0.1 deg apart that miss each other meet far away, and such
  // a point, 1000x the median depth on crane_long, dragged the linear
  // resection of the next frame by 2000 baselines).
  double subtended = 0;
  for (size_t a = 0; a < o.size(); ++a) {
    subtended = std::max(subtended, AngleBetween(P - o[a], P - o.front()));
    subtended = std::max(subtended, AngleBetween(P - o[a], P - o.back()));
  }
  if (subtended < min_angle_rad) return false;
  P_[j] = P;
  has_P_[j] = true;
  return true;
}

void VisionSeed::TriangulateNew(double min_angle_rad) {
  for (int j = 0; j < nl_; ++j) {
    if (!has_P_[j]) Triangulate(j, min_angle_rad);
  }
}

// Resection of frame k against the triangulated points. The rotation starts
// from the chain relative to the nearest added frame `ref` (already in
// R_[k]); the position from two starts, the cheaper (robust ray cost) kept:
//   - the reference frame's position;
//   - the position by iteratively reweighted least squares on the angles,
//     c = argmin sum w_i |(I - d_i d_i^T)(P_i - c - R o_i)|^2,
//     w_i = h_i / |P_i - c_prev|^2 (the perpendicular distance over the
//     depth is the angle; h_i the Huber weight of that angle at 3 sigma),
//     three rounds from the reference's position, the rotation re-fitted to
//     the directions to the points (Wahba) after each;
//   (the plain linear position, unweighted, let one far point 1000x the
//   median depth carry a 0.45 deg rotation error into a 2000-baseline jump on
//   crane_long at 2000 frames, and the refinement below into a 32 deg one).
// Then pose refinement (SeedRayCost, points fixed, Huber at 3 sigma). The
// resection fails (false, pose unspecified) unless at least half of the
// frame's known points, and at least 6, fit within 5 sigmas after it.
bool VisionSeed::Resect(int k, int ref) {
  std::vector<int> obs;
  for (int i : obs_of_frame_[k]) {
    if (has_P_[in_.observations[i].landmark_index]) obs.push_back(i);
  }
  if (obs.size() < 6) return false;
  const double huber = 3.0;
  // Robust cost (Huber at 3 sigma) and the inlier count of a pose.
  auto robust_cost = [&](const Mat3& R, const Vec3& c, int* inliers) {
    double cost = 0;
    int n_in = 0;
    for (int i : obs) {
      const int j = in_.observations[i].landmark_index;
      double r[3];
      if (!PointRayResidual<double>(R, c.data(), rays_.d_B[i], rays_.o_B[i], P_[j].data(),
                                    Weight(i), r)) {
        cost += 1e30;
        continue;
      }
      const double e = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
      cost += e <= huber ? 0.5 * e * e : huber * (e - 0.5 * huber);
      n_in += e <= 5.0 ? 1 : 0;
    }
    if (inliers) *inliers = n_in;
    return cost;
  };
  Mat3 R_w = R_[k];
  Vec3 c = p_[ref];
  for (int round = 0; round < 3; ++round) {
    Mat3 A = Mat3::Zero();
    Vec3 b = Vec3::Zero();
    for (int i : obs) {
      const int j = in_.observations[i].landmark_index;
      const Vec3 d = R_w * rays_.d_B[i];
      const Vec3 m = P_[j] - c - R_w * rays_.o_B[i];
      const double depth2 = std::max(m.squaredNorm(), 1e-24);
      const double ang = (m - m.dot(d) * d).norm() / std::sqrt(depth2);
      const double e = ang * Weight(i);
      const double h = e <= huber ? 1.0 : huber / e;
      const Mat3 Q = (Mat3::Identity() - d * d.transpose()) * (h / depth2);
      A += Q;
      b += Q * (P_[j] - R_w * rays_.o_B[i]);
    }
    const Vec3 c_new = A.ldlt().solve(b);
    if (!c_new.allFinite()) break;
    c = c_new;
    std::vector<Vec3> u, db;
    for (int i : obs) {
      const int j = in_.observations[i].landmark_index;
      u.push_back((P_[j] - c - R_w * rays_.o_B[i]).normalized());
      db.push_back(rays_.d_B[i]);
    }
    R_w = WahbaRotation(u, db);
  }
  if (robust_cost(R_w, c, nullptr) < robust_cost(R_[k], p_[ref], nullptr)) {
    R_[k] = R_w;
    p_[k] = c;
  } else {
    p_[k] = p_[ref];
  }
  Vec3 phi = Vec3::Zero();
  ceres::Problem::Options popt;
  popt.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(popt);
  for (int i : obs) {
    const int j = in_.observations[i].landmark_index;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<SeedRayCost, 3, 3, 3, 3>(
                                 new SeedRayCost{R_[k], rays_.d_B[i], rays_.o_B[i], Weight(i)}),
                             new ceres::HuberLoss(huber), phi.data(), p_[k].data(), P_[j].data());
    problem.SetParameterBlockConstant(P_[j].data());
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 30;
  so.logging_type = ceres::SILENT;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  LogCeresSummary("init: seed resection", summary);
  R_[k] = R_[k] * SO3d::exp(phi).matrix();
  if (!summary.IsSolutionUsable() || !p_[k].allFinite()) return false;
  int inliers = 0;
  robust_cost(R_[k], p_[k], &inliers);
  return inliers >= 6 && 2 * inliers >= int(obs.size());
}

// Bundle adjustment over the added frames and triangulated points
// (SeedRayCost, Huber at 3 sigma); `fixed_frame` constant (the gauge; the
// scale is left to the damping).
void VisionSeed::Adjust(int fixed_frame, int iterations) {
  std::vector<Vec3> phi(nf_, Vec3::Zero());
  ceres::Problem::Options popt;
  popt.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(popt);
  for (int k = 0; k < nf_; ++k) {
    if (!added_[k]) continue;
    for (int i : obs_of_frame_[k]) {
      const int j = in_.observations[i].landmark_index;
      if (!has_P_[j]) continue;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<SeedRayCost, 3, 3, 3, 3>(
                                   new SeedRayCost{R_[k], rays_.d_B[i], rays_.o_B[i], Weight(i)}),
                               new ceres::HuberLoss(3.0), phi[k].data(), p_[k].data(),
                               P_[j].data());
    }
  }
  if (problem.NumResidualBlocks() == 0) return;
  if (problem.HasParameterBlock(phi[fixed_frame].data())) {
    problem.SetParameterBlockConstant(phi[fixed_frame].data());
    problem.SetParameterBlockConstant(p_[fixed_frame].data());
  }
  ceres::Solver::Options so = SchurOptions(options_, iterations);
  std::vector<double*> e, f;
  for (int j = 0; j < nl_; ++j) {
    if (has_P_[j]) e.push_back(P_[j].data());
  }
  for (int k = 0; k < nf_; ++k) {
    f.push_back(phi[k].data());
    f.push_back(p_[k].data());
  }
  so.linear_solver_ordering = DeterministicOrdering(problem, e, f);
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  LogCeresSummary("init: seed adjustment", summary);
  for (int k = 0; k < nf_; ++k) {
    if (added_[k]) R_[k] = R_[k] * SO3d::exp(phi[k]).matrix();
  }
}

bool VisionSeed::Run(const std::vector<Mat3>& chain, std::vector<Mat3>* R, std::vector<Vec3>* p,
                     std::vector<double>* rho, double d0, std::string* why) {
  const Pair pr = ChoosePair();
  const double min_parallax = std::max(20.0 * sigma_ / f_px_, 0.05 * M_PI / 180.0);
  if (pr.a < 0 || pr.parallax < min_parallax) {
    *why =
        "no frame pair with parallax (best " + std::to_string(pr.parallax * 180.0 / M_PI) + " deg)";
    return false;
  }
  Mat3 R_ab;
  Vec3 t_ab;
  if (!RelativePose(pr, chain[pr.a].transpose() * chain[pr.b], &R_ab, &t_ab)) {
    *why = "no relative pose of frames " + std::to_string(in_.frames[pr.a].frame) + " and " +
           std::to_string(in_.frames[pr.b].frame) + " passes the cheirality check";
    return false;
  }
  R_.assign(nf_, Mat3::Identity());
  p_.assign(nf_, Vec3::Zero());
  added_.assign(nf_, false);
  P_.assign(nl_, Vec3::Zero());
  has_P_.assign(nl_, false);
  R_[pr.a] = Mat3::Identity();
  R_[pr.b] = R_ab;
  p_[pr.b] = t_ab;
  added_[pr.a] = added_[pr.b] = true;
  const double min_angle = std::max(10.0 * sigma_ / f_px_, 0.1 * M_PI / 180.0);
  TriangulateNew(min_angle);
  Adjust(pr.a, 20);
  int n_added = 2, since_ba = 0, rejected = 0;
  // Frames whose resection failed wait for the model to grow (cleared at
  // each adjustment); those still failing when nothing else can be added
  // are left unreached.
  std::vector<bool> failed(nf_, false);
  for (;;) {
    int k_best = -1, n_best = 0;
    for (int k = 0; k < nf_; ++k) {
      if (added_[k] || failed[k]) continue;
      const int n = CountKnown(k);
      if (n > n_best) {
        n_best = n;
        k_best = k;
      }
    }
    if (k_best < 0 || n_best < 6) {
      if (since_ba == 0) break;
      // Frames were added since the last adjustment: adjust, and give the
      // failed frames another try against the adjusted model.
      Adjust(pr.a, 10);
      since_ba = 0;
      std::fill(failed.begin(), failed.end(), false);
      continue;
    }
    int ref = -1;
    for (int d = 1; d < nf_ && ref < 0; ++d) {
      if (k_best - d >= 0 && added_[k_best - d])
        ref = k_best - d;
      else if (k_best + d < nf_ && added_[k_best + d])
        ref = k_best + d;
    }
    R_[k_best] = R_[ref] * chain[ref].transpose() * chain[k_best];
    p_[k_best] = p_[ref];
    if (!Resect(k_best, ref)) {
      failed[k_best] = true;
      ++rejected;
      continue;
    }
    added_[k_best] = true;
    ++n_added;
    ++since_ba;
    TriangulateNew(min_angle);
    if (since_ba >= std::max(1, n_added / 5)) {
      Adjust(pr.a, 10);
      since_ba = 0;
      std::fill(failed.begin(), failed.end(), false);
    }
  }
  Adjust(pr.a, 30);
  // Frames not reached: rotation from the chain, position of the nearest
  // added frame.
  int unreached = 0;
  for (int k = 0; k < nf_; ++k) {
    if (added_[k]) continue;
    ++unreached;
    int ref = -1;
    for (int d = 1; d < nf_ && ref < 0; ++d) {
      if (k - d >= 0 && added_[k - d])
        ref = k - d;
      else if (k + d < nf_ && added_[k + d])
        ref = k + d;
    }
    R_[k] = R_[ref] * chain[ref].transpose() * chain[k];
    p_[k] = p_[ref];
  }
  // Into the first body frame, scaled so that the median depth is d0.
  const Mat3 R0t = R_[0].transpose();
  const Vec3 p0 = p_[0];
  std::vector<double> depths;
  for (size_t i = 0; i < in_.observations.size(); ++i) {
    const int j = in_.observations[i].landmark_index;
    if (!rays_.ok[i] || !has_P_[j]) continue;
    depths.push_back((P_[j] - WorldOrigin(int(i))).norm());
  }
  const double s = depths.empty() ? 1.0 : d0 / std::max(MedianOf(depths), 1e-9);
  for (int k = 0; k < nf_; ++k) {
    (*R)[k] = R0t * R_[k];
    (*p)[k] = s * (R0t * (p_[k] - p0));
  }
  for (int j = 0; j < nl_; ++j) {
    const int f = rays_.first_obs[j];
    if (f < 0) continue;
    (*rho)[j] = 1.0 / d0;
    if (!has_P_[j]) continue;
    const Vec3 P = s * (R0t * (P_[j] - p0));
    const int kf = in_.observations[f].frame_index;
    const double depth = (P - (*p)[kf] - (*R)[kf] * rays_.o_B[f]).dot((*R)[kf] * rays_.d_B[f]);
    if (depth > 0) (*rho)[j] = std::max(1.0 / depth, kMinRho);
  }
  *why = "pair " + std::to_string(in_.frames[pr.a].frame) + "-" +
         std::to_string(in_.frames[pr.b].frame) + " (" + std::to_string(pr.n) + " tracks, " +
         std::to_string(pr.parallax * 180.0 / M_PI) + " deg), " + std::to_string(n_added) +
         " frames resected, " + std::to_string(unreached) + " not reached (" +
         std::to_string(rejected) + " resection(s) rejected)";
  return true;
}

}  // namespace pt
