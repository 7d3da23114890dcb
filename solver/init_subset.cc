// InitLandmarkSubset, FillUntakenDepths (init_subset.h).
#include "solver/init_subset.h"

#include <algorithm>

#include "solver/triangulate.h"

namespace pt {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

std::vector<bool> InitLandmarkSubset(const SolverInput& input, const Rays& rays,
                                     const std::vector<bool>& has_point) {
  const int nf = int(input.frames.size());
  const int nl = int(has_point.size());
  std::vector<std::vector<int>> frames_of(nl);
  for (size_t i = 0; i < input.observations.size(); ++i) {
    const int j = input.observations[i].landmark_index;
    if (has_point[j] && rays.ok[i]) frames_of[j].push_back(input.observations[i].frame_index);
  }
  size_t n_obs = 0;
  for (const auto& f : frames_of) n_obs += f.size();
  if (nf == 0 || n_obs < size_t(2 * kInitPointsPerFrame) * size_t(nf)) return has_point;
  std::vector<int> order;
  for (int j = 0; j < nl; ++j) {
    if (has_point[j]) order.push_back(j);
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return frames_of[a].size() > frames_of[b].size();
  });
  std::vector<int> taken(nf, 0);
  std::vector<bool> use(nl, false);
  for (int j : order) {
    bool needed = false;
    for (int k : frames_of[j]) needed = needed || taken[k] < kInitPointsPerFrame;
    if (!needed) continue;
    use[j] = true;
    for (int k : frames_of[j]) ++taken[k];
  }
  return use;
}

// Inverse depths of the landmarks the stages did not use (has_point but not
// taken), from the init's poses: the midpoint of their rays (triangulate.h,
// the keyframed pass's conditioning), in front of every ray; else the
// default depth, as the depth prior leaves a point without parallax.
void FillUntakenDepths(const SolverInput& input, const Rays& rays,
                       const std::vector<bool>& has_point, const std::vector<bool>& taken,
                       const std::vector<Mat3>& R, const std::vector<Vec3>& p, double d0,
                       std::vector<double>* rho) {
  const int nl = int(has_point.size());
  std::vector<std::vector<Vec3>> o(nl), d(nl);
  for (size_t i = 0; i < input.observations.size(); ++i) {
    const int j = input.observations[i].landmark_index;
    if (!has_point[j] || taken[j] || !rays.ok[i]) continue;
    const int k = input.observations[i].frame_index;
    o[j].push_back(p[k] + R[k] * rays.o_B[i]);
    d[j].push_back(R[k] * rays.d_B[i]);
  }
  for (int j = 0; j < nl; ++j) {
    if (!has_point[j] || taken[j]) continue;
    (*rho)[j] = 1.0 / d0;
    const int f = rays.first_obs[j];
    if (f < 0 || o[j].size() < 2) continue;
    Vec3 P;
    if (!TriangulateMidpoint(o[j], d[j], MidpointConditioning{}, &P) ||
        !InFrontOfRays(o[j], d[j], P)) {
      continue;
    }
    const int kf = input.observations[f].frame_index;
    const double depth = (P - p[kf] - R[kf] * rays.o_B[f]).dot(R[kf] * rays.d_B[f]);
    if (depth > 0) (*rho)[j] = std::max(1.0 / depth, kMinRho);
  }
}

}  // namespace pt
