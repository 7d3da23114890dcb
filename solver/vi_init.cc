#include "solver/vi_init.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "lie/se3.h"
#include "lie/so3.h"
#include "solver/frame_windows.h"
#include "solver/gyro_bias_init.h"
#include "solver/init_gyro.h"
#include "solver/init_rays.h"
#include "solver/init_stages.h"
#include "solver/init_subset.h"
#include "solver/median.h"
#include "solver/vision_seed.h"

namespace pt {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

namespace {

// Another start when no gyro-bias candidate gives a plausible alignment
// (issue 13: "refuse an implausible alignment and try another start"): the
// rotations of the vision-only structure (the --no-imu init: the Wahba
// chain, the incremental seed, stage A with free rotations) instead of the
// gyro chain, which drifts with a wrong b_g and bridges IMU gaps with the
// pairs' Wahba rotations (a 2 s gap: 2.08 px after stage A against 1.03
// without it, issue 15). The windows at b_g and td (the vision candidate's
// estimate); stages A-C from those rotations (stage A re-solves the
// positions with them fixed). False (nothing to start from) when the vision
// seed found no parallax (rotation-only seed) or a stage failed; the
// reason in *why.
bool VisionStructureStart(const SolverInput& input, const SolveOptions& options, const Rays& rays,
                          const std::vector<bool>& taken, const std::vector<int>& nobs_frame,
                          const Vec3& b_g, double td_s, std::vector<RelativeRotation>* rel,
                          InitSolution* out, GyroChain* chain_out, std::string* why) {
  const int nf = int(input.frames.size());
  SolveOptions vo = options;
  vo.use_imu = false;
  InitSolution vs;
  vs.R = ChainWahba(input, rays, &vs.rep.warnings);
  if (Status st = RunStages(input, vo, rays, taken, nobs_frame, FrameWindows{}, GyroChain{}, &vs);
      !st.ok()) {
    *why = st.error();
    return false;
  }
  if (vs.rep.vision_seed.rfind("incremental", 0) != 0) {
    *why = "the vision-only seed found no parallax (" + vs.rep.vision_seed + ")";
    return false;
  }
  FrameWindows w = WindowsAtGyroBias(input, options.model.imu_noise, td_s, b_g);
  const std::vector<int> flagged =
      options.init.gyro_check ? FlagGyroDisagreement(*rel, &w, nullptr) : std::vector<int>{};
  GyroChain gc = ChainWithRotations(w, vs.R);
  InitSolution s;
  s.R = vs.R;
  s.bg = b_g;
  s.td_s = td_s;
  s.window_off.assign(nf > 0 ? nf - 1 : 0, false);
  for (int k : flagged) s.window_off[k] = true;
  if (Status st = RunStages(input, options, rays, taken, nobs_frame, w, gc, &s); !st.ok()) {
    *why = st.error();
    return false;
  }
  *out = std::move(s);
  *chain_out = std::move(gc);
  return true;
}

}  // namespace

// ~195 lines: the gyro-bias candidates tried in turn (each a full pass of
// RunStages, the first plausible kept), the kept pass's figures into the
// report, then the points from their inverse depths and the state rotated
// into W; one sequence over the same locals (vi_init.h, steps 1-5).
Status InitializeStates(const SolverInput& input, const SolveOptions& options, SolveState* state,
                        InitReport* report) {
  const bool imu = options.use_imu;
  if (imu && !input.has_imu) {
    return Status::Fail("initialisation: the shot has no inertial stream (kdi.bin); use --no-imu");
  }
  const int nf = int(input.frames.size());
  const int nl = int(input.track_ids.size());
  if (nf < 2) return Status::Fail("initialisation: fewer than 2 frames");
  const double sigma = options.model.StartNoisePx();
  const Rays rays = BodyRays(input);

  std::vector<bool> has_point(nl, false);
  ForEachConstraint(input, rays, [&](size_t, int j, int, int) { has_point[j] = true; });
  // The IMU-aided stages on a subset of the landmarks (InitLandmarkSubset).
  const std::vector<bool> taken = imu ? InitLandmarkSubset(input, rays, has_point) : has_point;
  if (options.progress && taken != has_point) {
    const long n_taken = std::count(taken.begin(), taken.end(), true);
    const long n_all = std::count(has_point.begin(), has_point.end(), true);
    options.progress("init: stages A-C on " + std::to_string(n_taken) + " of " +
                     std::to_string(n_all) + " landmarks (the longest tracks, at least " +
                     std::to_string(kInitPointsPerFrame) +
                     " a frame); the others from their poses");
  }
  std::vector<int> nobs_frame(nf, 0);
  ForEachConstraint(input, rays, [&](size_t, int j, int kf, int k) {
    if (!taken[j]) return;
    ++nobs_frame[k];
    ++nobs_frame[kf];
  });

  // Gyro rotations. The gyro bias first (gyro_bias_init.h): candidates from
  // the visual relative rotations of consecutive frames, from a static
  // stretch, and zero (the former init); stages A-C are run from each in
  // turn until the alignment is plausible (PlausibleAlignment), each at its
  // own td (the vision candidate's estimate, else 0; the full solve refines
  // it).
  InitSolution sol;
  GyroChain chain;
  if (imu) {
    const FrameWindows win0 = PreintegrateFrameWindows(input, options.model.imu_noise, 0.0);
    const GyroChain chain0 = ChainGyro(win0, nf);
    if (chain0.windows == 0) {
      return Status::Fail("initialisation: no frame-to-frame window is covered by the IMU samples");
    }
    std::vector<RelativeRotation> rel;
    const std::vector<GyroCandidate> cands =
        GyroBiasCandidates(input, options, rays, win0, chain0, report, &rel);
    bool have = false;
    double best_score = std::numeric_limits<double>::infinity();
    // One attempt's plausibility and report line. Kept if plausible or the
    // least implausible so far; with only_if_closer (the restart from a
    // plausible but rough start), only if plausible and closer to the tracks
    // than the kept one (the line then ends "; kept" / "; not kept").
    // Returns whether it is plausible.
    auto consider = [&](const std::string& label, const Vec3& b_g, InitSolution&& s,
                        const GyroChain& gc, const std::string& source,
                        bool only_if_closer = false) {
      std::string why;
      double score = 0;
      const bool ok = PlausibleAlignment(s.rep, s.ba, sigma, &why, &score);
      std::ostringstream line;
      line << label << " b_g (" << b_g.transpose() << ") rad/s: |g| " << s.rep.gravity_norm
           << " m/s^2, |b_a| " << s.ba.norm() << " m/s^2, ray sigma " << s.rep.vision_sigma_px
           << " / " << s.rep.joint_sigma_px << " px: " << (ok ? "plausible" : why);
      const bool keep = only_if_closer
                            ? ok && KeptRaySigmaPx(s.rep) < KeptRaySigmaPx(sol.rep)
                            : ok || score < best_score;
      if (only_if_closer) line << (keep ? "; kept" : "; not kept");
      report->attempts.push_back(line.str());
      if (keep) {
        best_score = score;
        sol = std::move(s);
        sol.rep.plausible = ok;
        report->gyro_bias_source = source;
        chain = gc;
        have = true;
      }
      return ok;
    };
    for (const GyroCandidate& c : cands) {
      FrameWindows w = c.b_g.isZero() && c.td_s == 0
                           ? win0
                           : WindowsAtGyroBias(input, options.model.imu_noise, c.td_s, c.b_g);
      std::vector<std::string> flag_details;
      const std::vector<int> flagged = options.init.gyro_check
                                           ? FlagGyroDisagreement(rel, &w, &flag_details)
                                           : std::vector<int>{};
      if (options.progress) {
        for (const auto& d : flag_details) options.progress("init: gyro far off the tracks: " + d);
      }
      const GyroChain gc = ChainGyro(w, nf, &rel);
      InitSolution s;
      s.window_off.assign(nf > 0 ? nf - 1 : 0, false);
      for (int k : flagged) s.window_off[k] = true;
      if (!flagged.empty()) {
        std::string m = "init: " + std::to_string(flagged.size()) +
                        " IMU windows whose gyro disagrees with the tracks' rotation (over " +
                        std::to_string(kGyroDisagreeFactor) +
                        " x the median) bridged by the visual rotation: frames";
        for (size_t i = 0; i < flagged.size() && i < 10; ++i) {
          m += " " + std::to_string(input.frames[flagged[i]].frame) + "-" +
               std::to_string(input.frames[flagged[i] + 1].frame);
        }
        s.rep.warnings.push_back(m);
      }
      s.R = gc.R;
      s.bg = c.b_g;
      s.td_s = c.td_s;
      const Status st = RunStages(input, options, rays, taken, nobs_frame, w, gc, &s);
      if (!st.ok()) {
        report->attempts.push_back(c.source + ": " + st.error());
        continue;
      }
      if (consider(c.source, c.b_g, std::move(s), gc, c.source)) break;
    }
    const bool rough = have && sol.rep.plausible && options.init.restart_above_sigmas > 0 &&
                       KeptRaySigmaPx(sol.rep) > options.init.restart_above_sigmas * sigma;
    if (have && (!sol.rep.plausible || rough) && options.init.retry_from_vision_structure) {
      // Another start: the vision-only structure's rotations.
      // From the vision candidate's b_g and td, or the kept (plausible) one's.
      const bool vis = report->gyro_bias_pairs > 0 && !rough;
      const Vec3 b_g = vis ? report->gyro_bias_vision : sol.bg;
      const double td = vis ? report->td_vision_s : sol.td_s;
      InitSolution s;
      GyroChain gc;
      std::string why;
      if (VisionStructureStart(input, options, rays, taken, nobs_frame, b_g, td, &rel, &s, &gc,
                               &why)) {
        const std::string source = (vis ? "vision" : report->gyro_bias_source) +
                                   std::string(", rotations from the vision-only structure");
        if (rough) {
          std::ostringstream label;
          label << "vision-structure rotations (the kept start's ray sigma "
                << KeptRaySigmaPx(sol.rep) << " px is above " << options.init.restart_above_sigmas
                << " track sigmas),";
          consider(label.str(), b_g, std::move(s), gc, source, /*only_if_closer=*/true);
        } else if (consider("vision-structure rotations,", b_g, std::move(s), gc, source)) {
          sol.rep.warnings.push_back(
              "init: no gyro-bias candidate gave a plausible inertial alignment from the gyro's "
              "rotations; started again from the vision-only structure's rotations (plausible)");
        }
      } else {
        report->attempts.push_back("vision-structure rotations: not tried: " + why);
      }
    }
    if (options.progress) {
      std::ostringstream m;
      m << "init: gyro bias from the vision (" << report->gyro_bias_vision.transpose()
        << ") rad/s, sigma " << report->gyro_bias_vision_sigma << ", " << report->gyro_bias_pairs
        << " frame pairs, td " << report->td_vision_s * 1e3 << " ms, rms "
        << report->gyro_bias_rms_rad;
      if (report->static_found) {
        m << "; static frames " << report->static_first << "-" << report->static_last
          << ", mean gyro (" << report->gyro_bias_static.transpose() << ")";
      }
      options.progress(m.str());
      for (const auto& a : report->attempts) options.progress("init: " + a);
    }
    if (!have) return Status::Fail("initialisation: " + report->attempts.back());
    if (!sol.rep.plausible) {
      report->warnings.push_back(
          "init: no gyro-bias candidate gave a plausible inertial alignment (" +
          report->attempts.back() + "); the solve starts from the least implausible one (" +
          report->gyro_bias_source + ") and its result is suspect");
    }
  } else {
    sol.R = ChainWahba(input, rays, &report->warnings);
    const Status st =
        RunStages(input, options, rays, has_point, nobs_frame, FrameWindows{}, GyroChain{}, &sol);
    if (!st.ok()) return st;
  }
  {
    // The kept attempt's stage figures into the report (the gyro-bias fields
    // and the attempts stay).
    const InitReport& r = sol.rep;
    report->gravity_norm = r.gravity_norm;
    report->vision_sigma_px = r.vision_sigma_px;
    report->joint_sigma_px = r.joint_sigma_px;
    report->scale = r.scale;
    report->joint_rejected = r.joint_rejected;
    report->vision_seed = r.vision_seed;
    report->plausible = r.plausible;
    report->gyro_bias = sol.bg;
    for (const auto& w : r.warnings) report->warnings.push_back(w);
  }
  std::vector<Mat3>& R = sol.R;
  std::vector<Vec3>& p = sol.p;
  std::vector<Vec3>& v = sol.v;
  std::vector<double>& rho = sol.rho;
  if (taken != has_point) {
    FillUntakenDepths(input, rays, has_point, taken, R, p, options.init.default_depth_m, &rho);
  }
  const Vec3 g_G = sol.g_G, ba = sol.ba, bg = sol.bg;
  report->imu_windows = chain.windows;
  report->uncovered_windows = chain.uncovered;
  report->accel_bias = ba;

  // Points from inverse depth (at most 1 km), diagnostics: depth, parallax
  // (angle between the first and the last ray of a point).
  std::vector<Vec3> P(nl, Vec3::Zero());
  std::vector<double> depths, parallax;
  for (int j = 0; j < nl; ++j) {
    if (!has_point[j]) continue;
    const int f = rays.first_obs[j];
    const int l = rays.last_obs[j];
    const int kf = input.observations[f].frame_index;
    const int kl = input.observations[l].frame_index;
    const double depth = 1.0 / std::max(rho[j], 1e-3);
    const Vec3 d_f = R[kf] * rays.d_B[f];
    P[j] = p[kf] + R[kf] * rays.o_B[f] + depth * d_f;
    depths.push_back(depth);
    parallax.push_back(std::acos(std::clamp(d_f.dot(R[kl] * rays.d_B[l]), -1.0, 1.0)) * 180.0 /
                       M_PI);
  }
  report->median_depth_m = MedianOf(depths);
  report->parallax_deg = MedianOf(parallax);

  // Into W.
  Mat3 R_W_G = Mat3::Identity();
  if (imu) {
    R_W_G = Eigen::Quaterniond::FromTwoVectors(g_G, Vec3(0, 0, -1)).toRotationMatrix();
  } else {
    report->warnings.push_back(
        "--no-imu: world frame is the first body frame (not gravity-aligned, scale from the "
        "default depth)");
  }
  state->T_W_B.assign(nf, {});
  state->v_W.assign(nf, {});
  state->bias.assign(nf, {});
  state->frame_valid.assign(nf, true);
  for (int k = 0; k < nf; ++k) {
    const SE3d T(SO3d::FromMatrix(R_W_G * R[k]), R_W_G * p[k]);
    T.WriteData(state->T_W_B[k].data());
    const Vec3 vw = R_W_G * v[k];
    for (int i = 0; i < 3; ++i) {
      state->v_W[k][i] = vw[i];
      state->bias[k][i] = ba[i];
      state->bias[k][3 + i] = bg[i];
    }
  }
  state->points.assign(nl, {});
  state->point_valid.assign(nl, false);
  for (int j = 0; j < nl; ++j) {
    if (!has_point[j] || !P[j].allFinite()) continue;
    const Vec3 pw = R_W_G * P[j];
    for (int i = 0; i < 3; ++i) state->points[j][i] = pw[i];
    state->point_valid[j] = true;
  }
  state->td_s = sol.td_s;
  state->window_rejected = sol.window_off;
  return Status::Ok();
}

}  // namespace pt
