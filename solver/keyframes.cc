#include "solver/keyframes.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

namespace pt {

std::vector<int> SelectKeyframes(int num_frames, int stride) {
  std::vector<int> kf;
  if (num_frames <= 0) return kf;
  const int s = std::max(1, stride);
  for (int k = 0; k < num_frames; k += s) kf.push_back(k);
  if (kf.back() != num_frames - 1) kf.push_back(num_frames - 1);
  return kf;
}

SolverInput SubsetFrames(const SolverInput& in, const std::vector<int>& frames) {
  SolverInput out;
  out.shot_dir = in.shot_dir;
  out.manifest = in.manifest;
  out.track_ids = in.track_ids;
  out.has_imu = in.has_imu;
  out.imu = in.imu;
  std::vector<int> map(in.frames.size(), -1);
  for (size_t n = 0; n < frames.size(); ++n) {
    map[frames[n]] = int(n);
    out.frames.push_back(in.frames[frames[n]]);
    out.cameras.push_back(in.cameras[frames[n]]);
  }
  for (const Observation& o : in.observations) {
    const int k = map[o.frame_index];
    if (k < 0) continue;
    Observation c = o;
    c.frame_index = k;
    out.observations.push_back(c);
  }
  return out;
}

void PropagateState(const PreintegratedImu& pim, const Eigen::Vector3d& g_W, const SE3d& T_i,
                    const Eigen::Vector3d& v_i, SE3d* T_j, Eigen::Vector3d* v_j) {
  const double dt = pim.dt_s;
  const SO3d R_i = T_i.so3();
  const Eigen::Vector3d p_i = T_i.translation();
  *v_j = v_i + g_W * dt + R_i * pim.dv;
  const Eigen::Vector3d p_j = p_i + v_i * dt + 0.5 * g_W * dt * dt + R_i * pim.dp;
  *T_j = SE3d(R_i * pim.dR, p_j);
}

namespace {

// Whitened residual r (2) of observation i and its Jacobian J (2x3) with
// respect to p_W: p_C = T_W_C^-1 p_W, r = (Project(p_C) - uv) / sigma,
// dr/dp_W = (dProject/dp_C) R_C_W / sigma. False if it does not project.
bool PointResidual(const SolverInput& in, const std::vector<SE3d>& T_W_C, int i,
                   const Eigen::Vector3d& p_W, double inv_sigma, Eigen::Vector2d* r,
                   Eigen::Matrix<double, 2, 3>* J) {
  const Observation& o = in.observations[i];
  const SE3d T_C_W = T_W_C[o.frame_index].inverse();
  const Eigen::Vector3d p_C = T_C_W * p_W;
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> J_uv;
  if (!in.cameras[o.frame_index].Project(p_C, &uv, J ? &J_uv : nullptr)) return false;
  *r = (uv - o.uv) * inv_sigma;
  if (J) *J = inv_sigma * J_uv * T_C_W.so3().matrix();
  return r->allFinite();
}

// Huber cost rho(s) of a squared whitened norm s, threshold k: s for s <= k^2,
// 2 k sqrt(s) - k^2 beyond (Ceres' HuberLoss).
double Huber(double s, double k) { return s <= k * k ? s : 2.0 * k * std::sqrt(s) - k * k; }

}  // namespace

bool RefinePoint(const SolverInput& in, const std::vector<SE3d>& T_W_C, const std::vector<int>& obs,
                 double sigma_px, double huber_sigmas, Eigen::Vector3d* p_W) {
  const double inv_sigma = 1.0 / sigma_px;
  const double k = huber_sigmas;
  auto cost = [&](const Eigen::Vector3d& P, int* n) {
    double c = 0;
    *n = 0;
    for (int i : obs) {
      Eigen::Vector2d r;
      if (!PointResidual(in, T_W_C, i, P, inv_sigma, &r, nullptr)) continue;
      c += Huber(r.squaredNorm(), k);
      ++*n;
    }
    return c;
  };
  Eigen::Vector3d P = *p_W;
  int n = 0;
  double c = cost(P, &n);
  if (n < 2) return false;
  double lambda = 1e-4;
  for (int it = 0; it < 20; ++it) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (int i : obs) {
      Eigen::Vector2d r;
      Eigen::Matrix<double, 2, 3> J;
      if (!PointResidual(in, T_W_C, i, P, inv_sigma, &r, &J)) continue;
      const double s = r.norm();
      const double w = s <= k ? 1.0 : k / s;  // IRLS weight of the Huber loss
      H.noalias() += w * J.transpose() * J;
      g.noalias() += w * J.transpose() * r;
    }
    bool stepped = false;
    for (int tries = 0; tries < 10 && !stepped; ++tries) {
      Eigen::Matrix3d A = H;
      A.diagonal() *= 1.0 + lambda;
      const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
      if (ldlt.info() != Eigen::Success) return false;
      const Eigen::Vector3d dx = -ldlt.solve(g);
      if (!dx.allFinite()) return false;
      int n1 = 0;
      const double c1 = cost(P + dx, &n1);
      if (n1 >= n && c1 <= c) {
        const bool small = dx.norm() <= 1e-10 * (1.0 + P.norm());
        P += dx;
        c = c1;
        n = n1;
        lambda = std::max(1e-8, lambda * 0.1);
        stepped = true;
        if (small) {
          *p_W = P;
          return true;
        }
      } else {
        lambda *= 10.0;
      }
    }
    if (!stepped) break;  // no decrease: at the minimum to rounding
  }
  *p_W = P;
  return true;
}

bool TriangulateObservations(const SolverInput& in, const std::vector<SE3d>& T_W_C,
                             const std::vector<int>& obs, Eigen::Vector3d* p_W) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> rays;
  for (int i : obs) {
    const Observation& o = in.observations[i];
    const CameraRay ray = in.cameras[o.frame_index].RayFromPixel(o.uv);
    if (!ray.direction_C.allFinite() || !ray.origin_C.allFinite()) continue;
    const SE3d& T = T_W_C[o.frame_index];
    const Eigen::Vector3d d = (T.so3() * ray.direction_C).normalized();
    const Eigen::Vector3d org = T * ray.origin_C;
    const Eigen::Matrix3d Q = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += Q;
    b += Q * org;
    rays.emplace_back(org, d);
  }
  if (rays.size() < 2) return false;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(A);
  if (es.eigenvalues()[0] < 1e-6 * std::max(1e-300, es.eigenvalues()[2])) return false;
  const Eigen::Vector3d P = A.ldlt().solve(b);
  if (!P.allFinite()) return false;
  for (const auto& [org, d] : rays) {
    if ((P - org).dot(d) <= 0) return false;
  }
  *p_W = P;
  return true;
}

int RefinePoints(const SolverInput& in, const std::vector<SE3d>& T_W_C,
                 const std::vector<bool>& frame_ok, const std::vector<bool>& use, double sigma_px,
                 double huber_sigmas, int threads, std::vector<std::array<double, 3>>* points,
                 std::vector<bool>* valid) {
  const int nl = int(in.track_ids.size());
  std::vector<std::vector<int>> obs(nl);
  for (size_t i = 0; i < in.observations.size(); ++i) {
    const Observation& o = in.observations[i];
    if (use[i] && frame_ok[o.frame_index]) obs[o.landmark_index].push_back(int(i));
  }
  points->resize(nl);
  valid->resize(nl, false);
  std::vector<char> ok(nl, 0);  // not vector<bool>: written by several threads
  std::atomic<int> next{0};
  auto work = [&]() {
    for (int j = next++; j < nl; j = next++) {
      if (obs[j].size() < 2) continue;
      Eigen::Vector3d P((*points)[j][0], (*points)[j][1], (*points)[j][2]);
      if (!(*valid)[j] || !P.allFinite()) {
        if (!TriangulateObservations(in, T_W_C, obs[j], &P)) continue;
      }
      if (!RefinePoint(in, T_W_C, obs[j], sigma_px, huber_sigmas, &P) || !P.allFinite()) continue;
      for (int a = 0; a < 3; ++a) (*points)[j][a] = P[a];
      ok[j] = 1;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::max(1, threads); ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  int n = 0;
  for (int j = 0; j < nl; ++j) {
    (*valid)[j] = ok[j] != 0;
    n += ok[j];
  }
  return n;
}

}  // namespace pt
