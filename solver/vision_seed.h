// The vision-only seed of the initialisation (--no-imu; solver/vi_init.h,
// "Vision only", steps 1-2): the frame-to-frame rotation chain from the
// bearings of common tracks (ChainWahba) and the incremental structure from
// motion from a well-conditioned frame pair (VisionSeed). Stage A of
// solver/vi_init.cc refines the seed into the init's solution.
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "solver/init_rays.h"
#include "solver/options.h"
#include "solver/shot_input.h"

namespace pt {

// Frame-to-frame rotation seeds from the bearings of common tracks (vision
// only; vi_init.h).
std::vector<Eigen::Matrix3d> ChainWahba(const SolverInput& in, const Rays& rays,
                                        std::vector<std::string>* warnings);

// The incremental seed (vi_init.h "Vision only" step 2, a-e): Run fills the
// rotations R, positions p (first body frame, scaled so that the median
// observation depth is d0) and the inverse depths rho along each track's
// first ray.
class VisionSeed {
 public:
  // taken: the landmarks the seed uses (nullptr: all); the IMU-aided init's
  // subset (InitLandmarkSubset) when the seed is its vision-only restart.
  VisionSeed(const SolverInput& in, const Rays& rays, double sigma, const SolveOptions& options,
             const std::vector<bool>* taken = nullptr)
      : in_(in), rays_(rays), sigma_(sigma), options_(options) {
    nf_ = int(in.frames.size());
    nl_ = int(in.track_ids.size());
    obs_of_frame_.resize(nf_);
    obs_of_point_.resize(nl_);
    for (size_t i = 0; i < in.observations.size(); ++i) {
      if (!rays.ok[i]) continue;
      if (taken && !(*taken)[in.observations[i].landmark_index]) continue;
      obs_of_frame_[in.observations[i].frame_index].push_back(int(i));
      obs_of_point_[in.observations[i].landmark_index].push_back(int(i));
    }
    for (auto& v : obs_of_frame_) {
      std::sort(v.begin(), v.end(), [&](int a, int b) {
        return in.observations[a].landmark_index < in.observations[b].landmark_index;
      });
    }
    double f = 0;
    for (int k = 0; k < nf_; ++k) f += in.cameras[k].f_px();
    f_px_ = nf_ > 0 ? f / nf_ : 1.0;
  }

  // Runs the seed; false (with a reason) when no frame pair has the parallax
  // for it (the caller keeps the rotation-only seed).
  bool Run(const std::vector<Eigen::Matrix3d>& chain, std::vector<Eigen::Matrix3d>* R,
           std::vector<Eigen::Vector3d>* p, std::vector<double>* rho, double d0, std::string* why);

 private:
  struct Pair {
    int a = -1, b = -1, n = 0;
    double parallax = 0, score = 0;
  };
  // Common observations (index in a, index in b) of frames a and b.
  std::vector<std::pair<int, int>> Common(int a, int b) const {
    return CommonObservations(in_, obs_of_frame_, a, b);
  }
  Pair ChoosePair() const;
  bool RelativePose(const Pair& pr, const Eigen::Matrix3d& R_guess, Eigen::Matrix3d* R_ab,
                    Eigen::Vector3d* t_ab) const;
  double Weight(int i) const {
    return in_.cameras[in_.observations[i].frame_index].f_px() / sigma_;
  }
  Eigen::Vector3d WorldDir(int i) const {
    return R_[in_.observations[i].frame_index] * rays_.d_B[i];
  }
  Eigen::Vector3d WorldOrigin(int i) const {
    const int k = in_.observations[i].frame_index;
    return p_[k] + R_[k] * rays_.o_B[i];
  }
  bool Triangulate(int j, double min_angle_rad);
  void TriangulateNew(double min_angle_rad);
  bool Resect(int k, int ref);
  void Adjust(int fixed_frame, int iterations);
  int CountKnown(int k) const {
    int n = 0;
    for (int i : obs_of_frame_[k]) n += has_P_[in_.observations[i].landmark_index] ? 1 : 0;
    return n;
  }

  const SolverInput& in_;
  const Rays& rays_;
  double sigma_;
  const SolveOptions& options_;
  int nf_ = 0, nl_ = 0;
  double f_px_ = 1;
  std::vector<std::vector<int>> obs_of_frame_, obs_of_point_;
  // Model.
  std::vector<Eigen::Matrix3d> R_;
  std::vector<Eigen::Vector3d> p_;
  std::vector<bool> added_;
  std::vector<Eigen::Vector3d> P_;
  std::vector<bool> has_P_;
};

}  // namespace pt
