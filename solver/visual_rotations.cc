#include "solver/visual_rotations.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "ceres/ceres.h"
#include "lie/so3.h"
#include "solver/epipolar_pose.h"
#include "solver/median.h"
#include "solver/residuals.h"

namespace pt {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

namespace {

// Observations of every frame sorted by landmark (rays.ok only).
std::vector<std::vector<int>> ObsByFrameSorted(const SolverInput& in, const Rays& rays) {
  std::vector<std::vector<int>> of(in.frames.size());
  for (size_t i = 0; i < in.observations.size(); ++i) {
    if (rays.ok[i]) of[in.observations[i].frame_index].push_back(int(i));
  }
  for (auto& v : of) {
    std::sort(v.begin(), v.end(), [&](int a, int b) {
      return in.observations[a].landmark_index < in.observations[b].landmark_index;
    });
  }
  return of;
}

// Body-frame bearings of the tracks common to frames a and b.
void CommonBearings(const SolverInput& in, const Rays& rays,
                    const std::vector<std::vector<int>>& of, int a, int b, std::vector<Vec3>* da,
                    std::vector<Vec3>* db) {
  da->clear();
  db->clear();
  for (const auto& [ia, ib] : CommonObservations(in, of, a, b)) {
    da->push_back(rays.d_B[ia]);
    db->push_back(rays.d_B[ib]);
  }
}

}  // namespace

std::vector<RelativeRotation> VisualRelativeRotations(const SolverInput& in, const Rays& rays,
                                                      const std::vector<Mat3>& R_guess,
                                                      double sigma_px, double min_parallax_rad,
                                                      double still_angle_rad,
                                                      std::vector<bool>* frame_still) {
  const int nf = int(in.frames.size());
  const auto of = ObsByFrameSorted(in, rays);
  std::vector<RelativeRotation> out;
  frame_still->assign(std::max(0, nf - 1), false);
  std::vector<Vec3> da, db;
  // Strides 1, 2, 4, 8: the bias's signal grows with the pair's span, the
  // pair's vision error does not (mid_flight cut: stride 1 alone left b_g
  // 0.010 rad/s off, 1-8 within 6e-4).
  for (int stride : {1, 2, 4, 8}) {
    for (int a = 0; a + stride < nf; ++a) {
      const int b = a + stride;
      CommonBearings(in, rays, of, a, b, &da, &db);
      const size_t n = da.size();
      if (n < 20) continue;
      if (stride == 1) {
        std::vector<double> moved(n);
        for (size_t m = 0; m < n; ++m)
          moved[m] = std::acos(std::clamp(da[m].dot(db[m]), -1.0, 1.0));
        (*frame_still)[a] = MedianOf(moved) < still_angle_rad;
      }
      std::vector<double> w(n, 1.0), ang(n);
      Mat3 Rw = Mat3::Identity();
      for (int round = 0; round < 3; ++round) {
        Rw = WahbaRotation(da, db, w);
        for (size_t m = 0; m < n; ++m)
          ang[m] = std::acos(std::clamp(da[m].dot(Rw * db[m]), -1.0, 1.0));
        if (round == 2) break;
        const double thr = 3.0 * std::max(MedianOf(ang), 1e-6);
        for (size_t m = 0; m < n; ++m) w[m] = ang[m] <= thr ? 1.0 : 0.0;
      }
      const double parallax = MedianOf(ang);
      const double f_px = 0.5 * (in.cameras[a].f_px() + in.cameras[b].f_px());
      const double sigma_ang = sigma_px / f_px;
      RelativeRotation rr;
      rr.a = a;
      rr.b = b;
      rr.sigma_rad = std::sqrt(2.0) * sigma_ang / std::sqrt(double(n));
      const Mat3 R0 = R_guess[a].transpose() * R_guess[b];
      if (parallax < min_parallax_rad) {
        rr.R_ab = Rw;
      } else {
        Vec3 phi = Vec3::Zero(), t = LinearBaseline(R0, da, db).normalized();
        const EpipolarPoseSummary summary =
            RefineEpipolarPose(R0, da, db, std::vector<double>(n, 1.0 / sigma_ang), &phi, &t);
        if (!summary.usable || phi.norm() > 5.0 * M_PI / 180.0) continue;
        rr.R_ab = R0 * SO3d::exp(phi).matrix();
        rr.sigma_rad *= 3.0;
        rr.epipolar = true;
      }
      out.push_back(rr);
    }
  }
  return out;
}

}  // namespace pt
