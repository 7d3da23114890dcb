#include "solver/verdict.h"

#include "solver/solve.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace pt {

const char* VerdictName(VerdictLevel level) {
  switch (level) {
    case VerdictLevel::kGood:
      return "good";
    case VerdictLevel::kDegraded:
      return "degraded";
    case VerdictLevel::kFailed:
      return "failed";
  }
  return "failed";
}

int VerdictExitCode(VerdictLevel level) {
  switch (level) {
    case VerdictLevel::kGood:
      return 0;
    case VerdictLevel::kDegraded:
      return 2;
    case VerdictLevel::kFailed:
      return 3;
  }
  return 3;
}

namespace {

std::string Fmt(double v, int precision = 3) {
  std::ostringstream m;
  m.precision(precision);
  m << v;
  return m.str();
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + long(h), v.end());
  return v[h];
}

// Frame list "1001, 1002, ... (N frames)" for a message, at most 8 named.
std::string FrameList(const std::vector<long long>& f) {
  std::string s;
  for (size_t i = 0; i < f.size() && i < 8; ++i) s += (i ? ", " : "") + std::to_string(f[i]);
  if (f.size() > 8) s += ", ... (" + std::to_string(f.size()) + " frames)";
  return s;
}

}  // namespace

// ~245 lines on purpose: the verdict's figures, then a flat list of checks,
// each a few lines with its figure, its bound (VerdictOptions) and its
// reason (solver/verdict.h); split up they would only pass the verdict
// around.
SolveVerdict AssessSolve(const SolverInput& in, const SolveResult& res, bool use_imu,
                         const VerdictOptions& o) {
  SolveVerdict v;
  auto add = [&](const std::string& check, VerdictLevel level, const std::string& message,
                 std::vector<long long> frames = {}) {
    v.reasons.push_back({check, level, message, std::move(frames)});
    v.level = std::max(v.level, level);
  };
  const int nf = int(res.frames.size());
  v.frames_total = nf;
  std::vector<long long> unsolved;
  for (const FrameReport& f : res.frames) {
    if (f.solved) {
      ++v.frames_solved;
    } else {
      unsolved.push_back(f.frame);
    }
  }
  // Frames.
  if (nf == 0 || v.frames_solved < 2 ||
      double(nf - v.frames_solved) > o.failed_unsolved_fraction * nf) {
    add("frames", VerdictLevel::kFailed,
        std::to_string(nf - v.frames_solved) + " of " + std::to_string(nf) +
            " frames not solved (more than " + Fmt(100 * o.failed_unsolved_fraction) +
            " %): " + FrameList(unsolved),
        unsolved);
  } else if (!unsolved.empty()) {
    add("frames", VerdictLevel::kDegraded,
        std::to_string(nf - v.frames_solved) + " of " + std::to_string(nf) +
            " frames not solved: " + FrameList(unsolved),
        unsolved);
  }
  // Inliers and residuals.
  v.inlier_fraction = res.observations > 0 ? double(res.inliers) / res.observations : 0.0;
  v.rms_px = res.rms_px;
  if (res.observations > 0 && v.inlier_fraction < o.failed_inlier_fraction) {
    add("inliers", VerdictLevel::kFailed,
        "only " + Fmt(100 * v.inlier_fraction) + " % of the observations agree with the solve");
  } else if (res.observations > 0 && v.inlier_fraction < o.degraded_inlier_fraction) {
    add("inliers", VerdictLevel::kDegraded,
        Fmt(100 * v.inlier_fraction) + " % of the observations are inliers (below " +
            Fmt(100 * o.degraded_inlier_fraction) + " %)");
  }
  if (!(res.rms_px <= o.failed_rms_px)) {
    add("residuals", VerdictLevel::kFailed,
        "inlier reprojection RMS " + Fmt(res.rms_px) + " px (above " + Fmt(o.failed_rms_px) +
            " px: the tracks are not explained by one camera moving through a rigid scene)");
  } else if (res.rms_px > o.degraded_rms_px) {
    add("residuals", VerdictLevel::kDegraded,
        "inlier reprojection RMS " + Fmt(res.rms_px) + " px (above " + Fmt(o.degraded_rms_px) +
            " px)");
  }

  // Camera path: jumps and speed.
  std::vector<Eigen::Vector3d> c(nf, Eigen::Vector3d::Zero());
  std::vector<Eigen::Matrix3d> R(nf, Eigen::Matrix3d::Identity());
  std::vector<bool> valid(nf, false);
  for (int k = 0; k < nf && k < int(in.frames.size()); ++k) {
    if (!res.frames[k].solved || k >= int(res.state.T_W_B.size())) continue;
    const SE3d T = CameraPose(in, res.state, k);
    c[k] = T.translation();
    R[k] = T.so3().matrix();
    valid[k] = c[k].allFinite() && R[k].allFinite();
  }
  std::vector<double> steps;
  std::vector<std::pair<int, int>> pairs;
  for (int k = 0, prev = -1; k < nf; ++k) {
    if (!valid[k]) continue;
    if (prev >= 0) {
      steps.push_back((c[k] - c[prev]).norm());
      pairs.emplace_back(prev, k);
    }
    prev = k;
  }
  for (double s : steps) v.path_length_m += s;
  const double med_step = Median(steps);
  std::vector<long long> jumps, too_fast;
  for (size_t i = 0; i < steps.size(); ++i) {
    const auto [a, b] = pairs[i];
    const double dt = double(in.frames[b].poll_ns - in.frames[a].poll_ns) * 1e-9;
    if (dt > 0) v.max_speed_mps = std::max(v.max_speed_mps, steps[i] / dt);
    if (dt > 0 && steps[i] / dt > o.max_speed_mps) {
      too_fast.push_back(in.frames[b].frame);
    } else if (steps[i] > o.jump_min_m && steps[i] > o.jump_factor * med_step) {
      jumps.push_back(in.frames[b].frame);
    }
  }
  if (!too_fast.empty()) {
    add("jump", VerdictLevel::kFailed,
        "the camera moves faster than " + Fmt(o.max_speed_mps) + " m/s into frame(s) " +
            FrameList(too_fast) + " (fastest " + Fmt(v.max_speed_mps) + " m/s)",
        too_fast);
  }
  if (!jumps.empty()) {
    add("jump", VerdictLevel::kDegraded,
        "the camera jumps (a step over " + Fmt(o.jump_factor) + "x the median step of " +
            Fmt(med_step) + " m) into frame(s) " + FrameList(jumps),
        jumps);
  }

  // A camera that does not move: td needs motion (the inertial increments
  // change with td only through the signal's change at the window bounds,
  // which at rest is the sensor noise: the solve's td sigma is then the
  // noise's, not a measurement), and the tilt rests on the accelerometer-bias
  // prior (one orientation against gravity).
  {
    int ref = -1;
    double rot_span = 0, pos_span = 0;
    for (int k = 0; k < nf; ++k) {
      if (!valid[k]) continue;
      if (ref < 0) {
        ref = k;
        continue;
      }
      const Eigen::AngleAxisd d(R[ref].transpose() * R[k]);
      rot_span = std::max(rot_span, std::abs(d.angle()) * 180.0 / M_PI);
      pos_span = std::max(pos_span, (c[k] - c[ref]).norm());
    }
    v.rotation_span_deg = rot_span;
    v.position_span_m = pos_span;
    if (ref >= 0 && v.frames_solved >= 2 && rot_span < o.static_rotation_deg &&
        pos_span < o.static_position_m) {
      v.static_camera = true;
      if (use_imu) v.not_determined.push_back("td");
      add("static", VerdictLevel::kDegraded,
          "the camera does not move (rotation within " + Fmt(rot_span) + " deg, position within " +
              Fmt(1000 * pos_span) + " mm over the shot)" +
              std::string(use_imu ? ": td is not determined (its reported sigma is the sensor "
                                    "noise's, not a measurement) and the tilt of gravity only "
                                    "to the accelerometer-bias prior"
                                  : ""));
    }
  }

  // Structure: parallax and depths from the inlier observations.
  const int np = int(res.state.points.size());
  std::vector<int> first_frame(np, -1);
  std::vector<double> max_angle(np, 0.0);
  std::vector<bool> behind(np, false);
  for (size_t i = 0; i < in.observations.size() && i < res.inlier.size(); ++i) {
    if (!res.inlier[i]) continue;
    const Observation& ob = in.observations[i];
    const int j = ob.landmark_index, k = ob.frame_index;
    if (j >= np || !res.state.point_valid[j] || k >= nf || !valid[k]) continue;
    const Eigen::Vector3d p(res.state.points[j].data());
    const Eigen::Vector3d d = p - c[k];
    // Behind the camera: the point in the camera frame has z <= 0 (the
    // Cooke lenses here are rectilinear, field under 180 deg).
    if ((R[k].transpose() * d).z() <= 0) behind[j] = true;
    if (first_frame[j] < 0) {
      first_frame[j] = k;
      continue;
    }
    const Eigen::Vector3d d0 = p - c[first_frame[j]];
    const double cosang = d.dot(d0) / std::max(1e-300, d.norm() * d0.norm());
    max_angle[j] = std::max(max_angle[j], std::acos(std::clamp(cosang, -1.0, 1.0)));
  }
  std::vector<double> angles;
  for (int j = 0; j < np; ++j) {
    if (first_frame[j] < 0) continue;
    ++v.points_checked;
    const double deg = max_angle[j] * 180.0 / M_PI;
    angles.push_back(deg);
    if (behind[j]) {
      ++v.points_behind;
    } else if (deg < o.depth_undetermined_deg) {
      ++v.points_depth_undetermined;
      if (size_t(j) < in.track_ids.size()) v.depth_undetermined_ids.push_back(in.track_ids[j]);
    }
  }
  v.median_parallax_deg = angles.empty() ? -1.0 : Median(angles);
  if (!angles.empty() && v.median_parallax_deg < o.min_parallax_deg) {
    v.not_determined.push_back("structure");
    if (!use_imu) v.not_determined.push_back("positions");
    add("parallax", VerdictLevel::kDegraded,
        "no parallax: the median point is seen over " + Fmt(v.median_parallax_deg) +
            " deg (below " + Fmt(o.min_parallax_deg) +
            " deg), so the point depths" + std::string(use_imu ? "" : " and camera positions") +
            " are not determined by the tracks" +
            std::string(use_imu ? " (positions rest on the IMU alone)" : "") +
            "; the rotations" +
            std::string(use_imu && !v.static_camera ? ", td and biases" : "") +
            " are what this solve determines");
  }
  std::sort(v.depth_undetermined_ids.begin(), v.depth_undetermined_ids.end());
  if (v.points_checked > 0 && v.points_behind > o.max_bad_point_fraction * v.points_checked &&
      !(v.median_parallax_deg < o.min_parallax_deg)) {
    add("depths", VerdictLevel::kDegraded,
        std::to_string(v.points_behind) + " of " + std::to_string(v.points_checked) +
            " points lie behind a camera that sees them");
  }

  // Uncertainty and the inertial part.
  if (use_imu && !res.uncertainty.covariance_ok) {  // vision-only solves report no sigmas
    add("uncertainty", VerdictLevel::kDegraded,
        "the uncertainties could not be computed (covariance not positive definite): the "
        "reported sigmas are missing");
  }
  if (use_imu && res.imu_noise_estimated) {
    const double fa = res.imu_noise_estimate_accel, fg = res.imu_noise_estimate_gyro;
    auto unsettled = [](double est, double used, double rel) {
      return used > 0 && std::abs(est / used - 1.0) > std::max(0.1, 3.0 * rel);
    };
    if (unsettled(fa, res.imu_noise_scale_accel, res.imu_noise_scale_rel_sigma_accel) ||
        unsettled(fg, res.imu_noise_scale_gyro, res.imu_noise_scale_rel_sigma_gyro)) {
      add("imu_noise", VerdictLevel::kDegraded,
          "the IMU noise estimate did not settle (variance factors accel " + Fmt(fa) + " / gyro " +
              Fmt(fg) + " from the residuals, the final solve used " +
              Fmt(res.imu_noise_scale_accel) + " / " + Fmt(res.imu_noise_scale_gyro) +
              "): the sigmas are at the wrong noise");
    }
    if (std::max(res.imu_noise_scale_accel, res.imu_noise_scale_gyro) >
        o.max_imu_variance_factor) {
      add("imu_noise", VerdictLevel::kDegraded,
          "the inertial residuals are " +
              Fmt(std::sqrt(std::max(res.imu_noise_scale_accel, res.imu_noise_scale_gyro)), 3) +
              "x the IMU class's noise (sigma): the IMU contributes little, or the stream is "
              "mistimed");
    }
  }
  if (use_imu && res.uncertainty.covariance_ok &&
      res.uncertainty.scale_sigma_rel > o.max_scale_rel_sigma) {
    v.not_determined.push_back("scale");
    add("scale", VerdictLevel::kDegraded,
        "the metric scale is weakly determined (relative sigma " +
            Fmt(100 * res.uncertainty.scale_sigma_rel) + " %)");
  }
  // Several independent signs that the solution disagrees with the tracks
  // (frames dropped, inliers lost, residuals high, the path jumping): each
  // alone may be a hard shot, together they are a failed solve (issue 15: a
  // 2 s IMU gap and a saturated gyro gave rotation errors of 60-75 deg with
  // three of them at "degraded").
  int signs = 0;
  for (const char* check : {"frames", "inliers", "residuals", "jump"}) {
    signs += std::any_of(v.reasons.begin(), v.reasons.end(), [&](const VerdictReason& r) {
      return r.check == check;
    });
  }
  if (signs >= 3 && v.level < VerdictLevel::kFailed) {
    add("consistency", VerdictLevel::kFailed,
        std::to_string(signs) +
            " independent signs that the solution disagrees with the tracks (frames, inliers, "
            "residuals, jumps above): not a camera solve");
  }
  return v;
}

void ApplyVerdictToDetermination(const SolveVerdict& v, SolveUncertainty* u) {
  auto named = [&](const char* n) {
    return std::find(v.not_determined.begin(), v.not_determined.end(), n) != v.not_determined.end();
  };
  for (ParameterDetermination& d : u->determination) {
    if (d.name == "td_s" && named("td") && d.status != "not determined") {
      d.status = "not determined";
      d.status_note = v.static_camera ? "static camera: td needs motion (verdict \"static\")"
                                      : "the verdict names td not determined";
    } else if (d.name == "scale_relative" && named("scale") && d.status == "determined") {
      d.status = "weak";
      d.status_note = "relative sigma above the verdict's bound (verdict \"scale\")";
    }
  }
}

}  // namespace pt
