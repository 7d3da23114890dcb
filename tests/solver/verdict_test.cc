// AssessSolve (solver/verdict.h) check by check on constructed inputs and
// results: 12 frames of a camera (z forward) moving 0.1 m a frame along x at
// 24 fps, 60 points 4-6 m in front, every point seen in every frame, all
// inliers at 0.3 px, covariance computed. As built: good. Then one change
// each, and the level and the check it must name:
//  - 2 frames not solved -> degraded "frames", the frames listed;
//  - 3 of 12 (more than a fifth) not solved -> failed "frames";
//  - frames, inliers and residuals degraded together -> failed
//    "consistency";
//  - a frame thrown 25,000 km away -> failed "jump" naming it;
//  - a 5 m jump in a 0.1 m-a-frame path -> degraded "jump" (a 2 m one,
//    20x the median step, is not: the bound is 25x);
//  - a static camera (every centre the same) -> degraded "parallax",
//    structure not determined, and td's determination status overridden
//    (ApplyVerdictToDetermination);
//  - inlier RMS 3 px / 40 px -> degraded / failed "residuals";
//  - 40 % of the observations outliers -> degraded "inliers", 60 % -> failed;
//  - the covariance not computed -> degraded "uncertainty";
//  - 20 % of the points behind the cameras -> degraded "depths";
//  - 20 % of the points 10 km away (seen over 0.006 deg) -> still good, the
//    points counted and their ids listed;
//  - the IMU noise factors of 2000 (45x in sigma) -> degraded "imu_noise".
#include <gtest/gtest.h>

#include <algorithm>

#include "solver/solve.h"
#include "solver/verdict.h"

namespace pt {
namespace {

struct Case {
  SolverInput in;
  SolveResult res;
};

Case Build() {
  Case c;
  const int nf = 12, np = 60;
  for (int k = 0; k < nf; ++k) {
    FrameInput f;
    f.frame = 1001 + k;
    f.poll_ns = int64_t(k) * 41666667;
    f.poll_interpolated = false;
    f.T_B_C = SE3d();
    c.in.frames.push_back(f);
    FrameReport fr;
    fr.frame = f.frame;
    fr.solved = true;
    c.res.frames.push_back(fr);
    SE3d T(SO3d(), Eigen::Vector3d(0.1 * k, 0, 0));
    std::array<double, 7> x;
    const Eigen::Quaterniond q = T.unit_quaternion();
    x = {q.x(), q.y(), q.z(), q.w(), T.translation().x(), T.translation().y(),
         T.translation().z()};
    c.res.state.T_W_B.push_back(x);
    c.res.state.frame_valid.push_back(true);
  }
  for (int j = 0; j < np; ++j) {
    c.in.track_ids.push_back(j);
    c.res.state.points.push_back({-1.0 + 0.05 * j, 0.5 * std::sin(j), 4.0 + (j % 5) * 0.5});
    c.res.state.point_valid.push_back(true);
    for (int k = 0; k < nf; ++k) {
      Observation o;
      o.frame_index = k;
      o.landmark_index = j;
      c.in.observations.push_back(o);
      c.res.inlier.push_back(true);
    }
  }
  c.res.observations = c.res.inliers = int(c.in.observations.size());
  c.res.rms_px = 0.3;
  c.res.uncertainty.covariance_ok = true;
  c.res.uncertainty.scale_sigma_rel = 0.002;
  c.res.landmarks = np;
  return c;
}

bool Names(const SolveVerdict& v, const std::string& check, VerdictLevel level) {
  return std::any_of(v.reasons.begin(), v.reasons.end(), [&](const VerdictReason& r) {
    return r.check == check && r.level == level;
  });
}

void Place(Case* c, int k, const Eigen::Vector3d& p) {
  c->res.state.T_W_B[k][4] = p.x();
  c->res.state.T_W_B[k][5] = p.y();
  c->res.state.T_W_B[k][6] = p.z();
}

TEST(Verdict, GoodAsBuilt) {
  const Case c = Build();
  const SolveVerdict v = AssessSolve(c.in, c.res, true);
  EXPECT_EQ(v.level, VerdictLevel::kGood);
  EXPECT_TRUE(v.reasons.empty()) << v.reasons.front().message;
  EXPECT_EQ(v.frames_solved, 12);
  EXPECT_GT(v.median_parallax_deg, 5.0);
  EXPECT_EQ(VerdictExitCode(v.level), 0);
}

TEST(Verdict, UnsolvedFrames) {
  Case c = Build();
  for (int k : {3, 9}) c.res.frames[k].solved = false;
  SolveVerdict v = AssessSolve(c.in, c.res, true);
  EXPECT_EQ(v.level, VerdictLevel::kDegraded);
  ASSERT_TRUE(Names(v, "frames", VerdictLevel::kDegraded));
  EXPECT_EQ(v.reasons.front().frames, (std::vector<long long>{1004, 1010}));
  EXPECT_EQ(VerdictExitCode(v.level), 2);
  c.res.frames[4].solved = false;  // 3 of 12: more than a fifth
  v = AssessSolve(c.in, c.res, true);
  EXPECT_EQ(v.level, VerdictLevel::kFailed);
  EXPECT_TRUE(Names(v, "frames", VerdictLevel::kFailed));
  EXPECT_EQ(VerdictExitCode(v.level), 3);
}

TEST(Verdict, Jumps) {
  Case c = Build();
  Place(&c, 6, Eigen::Vector3d(0.6, 2.5e7, 0));
  SolveVerdict v = AssessSolve(c.in, c.res, true);
  EXPECT_EQ(v.level, VerdictLevel::kFailed);
  ASSERT_TRUE(Names(v, "jump", VerdictLevel::kFailed));
  c = Build();
  Place(&c, 6, Eigen::Vector3d(0.6, 2.0, 0));
  EXPECT_EQ(AssessSolve(c.in, c.res, true).level, VerdictLevel::kGood);
  Place(&c, 6, Eigen::Vector3d(0.6, 5.0, 0));
  v = AssessSolve(c.in, c.res, true);
  EXPECT_TRUE(Names(v, "jump", VerdictLevel::kDegraded));
  EXPECT_FALSE(Names(v, "jump", VerdictLevel::kFailed));
  EXPECT_EQ(v.level, VerdictLevel::kDegraded);
}

TEST(Verdict, StaticCameraHasNoParallax) {
  Case c = Build();
  for (int k = 0; k < 12; ++k) Place(&c, k, Eigen::Vector3d(0.2, 0, 0));
  const SolveVerdict v = AssessSolve(c.in, c.res, true);
  EXPECT_EQ(v.level, VerdictLevel::kDegraded);
  EXPECT_TRUE(Names(v, "parallax", VerdictLevel::kDegraded));
  EXPECT_NE(std::find(v.not_determined.begin(), v.not_determined.end(), "structure"),
            v.not_determined.end());
  EXPECT_LT(v.median_parallax_deg, 1e-6);
  // Vision only: the positions are not determined either.
  const SolveVerdict vo = AssessSolve(c.in, c.res, false);
  EXPECT_NE(std::find(vo.not_determined.begin(), vo.not_determined.end(), "positions"),
            vo.not_determined.end());
}

// The verdict's "not determined" reaches the covariance's statuses (the
// report's "determination"): a static camera's td sigma is the sensor
// noise's, so "td_s" must read "not determined" although the covariance
// gave it a finite sigma; a moving camera's td is left as the covariance says.
TEST(Verdict, StaticCameraMarksTdNotDeterminedInTheDetermination) {
  auto determination = [] {
    SolveUncertainty u;
    u.determination.push_back(DetermineParameter("td_s", 1e-6, 0.05, false));
    u.determination.push_back(DetermineParameter("gyro_bias_x", 1e-10, 0.01, false));
    u.determination.push_back(DetermineParameter("scale_relative", 1e-6, 0.0, false));
    return u;
  };
  Case c = Build();
  {
    const SolveVerdict moving = AssessSolve(c.in, c.res, true);
    SolveUncertainty u = determination();
    ApplyVerdictToDetermination(moving, &u);
    for (const auto& d : u.determination) {
      EXPECT_EQ(d.status, "determined") << d.name;
      EXPECT_TRUE(d.status_note.empty()) << d.name;
    }
  }
  for (int k = 0; k < 12; ++k) Place(&c, k, Eigen::Vector3d(0.2, 0, 0));
  const SolveVerdict v = AssessSolve(c.in, c.res, true);
  ASSERT_TRUE(v.static_camera);
  SolveUncertainty u = determination();
  ASSERT_EQ(u.determination[0].status, "determined");
  ApplyVerdictToDetermination(v, &u);
  EXPECT_EQ(u.determination[0].status, "not determined");
  EXPECT_NE(u.determination[0].status_note.find("static"), std::string::npos);
  EXPECT_EQ(u.determination[1].status, "determined");  // the gyro bias is, at rest
  EXPECT_TRUE(u.determination[1].status_note.empty());
}

TEST(Verdict, SeveralSignsTogetherFail) {
  Case c = Build();
  c.res.frames[5].solved = false;
  c.res.rms_px = 2.0;
  SolveVerdict v = AssessSolve(c.in, c.res, true);
  EXPECT_EQ(v.level, VerdictLevel::kDegraded);  // two signs
  c.res.inliers = int(0.7 * c.res.observations);
  v = AssessSolve(c.in, c.res, true);
  EXPECT_TRUE(Names(v, "consistency", VerdictLevel::kFailed));
  EXPECT_EQ(v.level, VerdictLevel::kFailed);
}

TEST(Verdict, ResidualsAndInliers) {
  Case c = Build();
  c.res.rms_px = 3.0;
  EXPECT_TRUE(Names(AssessSolve(c.in, c.res, true), "residuals", VerdictLevel::kDegraded));
  c.res.rms_px = 40.0;
  EXPECT_EQ(AssessSolve(c.in, c.res, true).level, VerdictLevel::kFailed);
  c = Build();
  c.res.inliers = int(0.6 * c.res.observations);
  EXPECT_TRUE(Names(AssessSolve(c.in, c.res, true), "inliers", VerdictLevel::kDegraded));
  c.res.inliers = int(0.4 * c.res.observations);
  EXPECT_TRUE(Names(AssessSolve(c.in, c.res, true), "inliers", VerdictLevel::kFailed));
}

TEST(Verdict, UncertaintyDepthsAndImu) {
  Case c = Build();
  c.res.uncertainty.covariance_ok = false;
  EXPECT_TRUE(Names(AssessSolve(c.in, c.res, true), "uncertainty", VerdictLevel::kDegraded));
  // Vision only: no sigmas are reported, none are missing.
  EXPECT_FALSE(Names(AssessSolve(c.in, c.res, false), "uncertainty", VerdictLevel::kDegraded));
  c = Build();
  for (int j = 0; j < 12; ++j) c.res.state.points[j][2] = -5.0;  // behind every camera
  const SolveVerdict vd = AssessSolve(c.in, c.res, true);
  EXPECT_TRUE(Names(vd, "depths", VerdictLevel::kDegraded));
  EXPECT_EQ(vd.points_behind, 12);
  c = Build();
  for (int j = 0; j < 12; ++j) c.res.state.points[j][2] = 1e4;  // 1.1 m baseline at 10 km
  const SolveVerdict far = AssessSolve(c.in, c.res, true);
  EXPECT_EQ(far.level, VerdictLevel::kGood);
  EXPECT_EQ(far.points_depth_undetermined, 12);
  ASSERT_EQ(far.depth_undetermined_ids.size(), 12u);
  EXPECT_EQ(far.depth_undetermined_ids.front(), 0);
  EXPECT_EQ(far.depth_undetermined_ids.back(), 11);
  c = Build();
  c.res.imu_noise_estimated = true;
  c.res.imu_noise_scale_accel = c.res.imu_noise_estimate_accel = 2000.0;
  c.res.imu_noise_scale_rel_sigma_accel = 0.05;
  EXPECT_TRUE(Names(AssessSolve(c.in, c.res, true), "imu_noise", VerdictLevel::kDegraded));
  EXPECT_EQ(AssessSolve(c.in, c.res, false).level, VerdictLevel::kGood);
  c.res.imu_noise_scale_accel = 50.0;
  c.res.imu_noise_estimate_accel = 80.0;  // not settled: 60 % off, 12 relative sigmas
  EXPECT_TRUE(Names(AssessSolve(c.in, c.res, true), "imu_noise", VerdictLevel::kDegraded));
}

}  // namespace
}  // namespace pt
