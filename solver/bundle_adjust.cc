#include "solver/bundle_adjust.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "ceres/ceres.h"
#include "core/frames.h"
#include "imu/preintegration_factor.h"
#include "lie/manifold.h"
#include "solver/covariance.h"
#include "solver/frame_windows.h"
#include "solver/ordering.h"
#include "solver/residuals.h"

namespace pt {
namespace {

// The reported uncertainties from the marginal covariance mc of a solved
// problem: the 1-sigmas of td, the first-frame biases (block fb), the tilt of
// the first frame (its 2-dim gauge block) and the scale (the distance from
// the first frame to `last`, BundleAdjuster::ScaleFrame: the farthest); the joint [td; b_a; b_g]
// covariance; and how well each is determined (solver/covariance.h: DetermineParameter against its
// prior, WeakDirections of the prior-bearing seven).
void ReportedUncertainty(ceres::Problem& problem, const MarginalCovarianceResult& mc,
                         const SolveState* s, const double* td, int fb, int first, int last,
                         bool has_last, const SolveOptions& opt, SolveUncertainty* out) {
  auto cov = [&](const double* a, int ia, const double* b, int ib) {
    return mc.cov(mc.offset.at(a) + ia, mc.woffset.at(b) + ib);
  };
  auto undetermined = [&](const double* b, int i) {
    return bool(mc.undetermined[mc.woffset.at(b) + i]);
  };
  const double* bias = s->bias[fb].data();
  // [td; b_a; b_g]
  std::vector<std::pair<const double*, int>> cols = {{td, 0}};
  for (int i = 0; i < 6; ++i) cols.push_back({bias, i});
  for (int a = 0; a < 7; ++a) {
    for (int b = 0; b < 7; ++b) {
      out->td_bias_cov(a, b) = cov(cols[a].first, cols[a].second, cols[b].first, cols[b].second);
    }
  }
  out->td_bias_cov = 0.5 * (out->td_bias_cov + out->td_bias_cov.transpose()).eval();
  out->td_sigma_s = std::sqrt(std::max(0.0, out->td_bias_cov(0, 0)));
  for (int i = 0; i < 6; ++i)
    out->bias_sigma[i] = std::sqrt(std::max(0.0, out->td_bias_cov(1 + i, 1 + i)));
  static const char* kNames[7] = {"td_s",        "accel_bias_x", "accel_bias_y", "accel_bias_z",
                                  "gyro_bias_x", "gyro_bias_y",  "gyro_bias_z"};
  Eigen::VectorXd prior(7);
  prior << opt.model.td_prior_sigma_s, Eigen::Vector3d::Constant(opt.model.accel_bias_prior_sigma),
      Eigen::Vector3d::Constant(opt.model.gyro_bias_prior_sigma);
  bool any_undetermined = false;
  for (int a = 0; a < 7; ++a) {
    const bool u = undetermined(cols[a].first, cols[a].second);
    any_undetermined = any_undetermined || u;
    out->determination.push_back(
        DetermineParameter(kNames[a], out->td_bias_cov(a, a), prior[a], u));
  }
  if (!any_undetermined) {
    out->weak_directions = WeakDirections({kNames, kNames + 7}, prior, out->td_bias_cov);
  }
  const double* x0 = s->T_W_B[first].data();
  if (mc.offset.count(x0) && problem.ParameterBlockTangentSize(const_cast<double*>(x0)) == 2) {
    const double vx = cov(x0, 0, x0, 0), vy = cov(x0, 1, x0, 1);
    out->tilt_sigma_rad = std::sqrt(std::max(0.0, vx + vy));
    out->determination.push_back(DetermineParameter("tilt_x_rad", vx, 0.0, undetermined(x0, 0)));
    out->determination.push_back(DetermineParameter("tilt_y_rad", vy, 0.0, undetermined(x0, 1)));
  }
  if (has_last) {
    const double* xl = s->T_W_B[last].data();
    Eigen::Matrix3d cp;
    bool u = false;
    for (int a = 0; a < 3; ++a) {
      u = u || undetermined(xl, a);
      for (int b = 0; b < 3; ++b) cp(a, b) = cov(xl, a, xl, b);
    }
    const SE3d Tl = SE3d::FromData(xl);
    const SE3d Tf = SE3d::FromData(x0);
    const Eigen::Matrix3d Rl = Tl.so3().matrix();
    const Eigen::Matrix3d c_t = Rl * cp * Rl.transpose();
    const Eigen::Vector3d d = Tl.translation() - Tf.translation();
    if (d.norm() > 1e-6) {
      const Eigen::Vector3d dir = d.normalized();
      const double var = dir.dot(c_t * dir) / d.squaredNorm();
      out->scale_sigma_rel = std::sqrt(std::max(0.0, var));
      out->determination.push_back(DetermineParameter("scale_relative", var, 0.0, u));
    }
  }
}

// The adjustment's set-up, solve and covariance, one method each (in the
// order BundleAdjust calls them: the order of the blocks and residuals added
// is the problem's, so it is kept as it was).
class BundleAdjuster {
 public:
  BundleAdjuster(const SolverInput& in, const SolveOptions& opt, double sigma_px,
                 const std::vector<bool>& use, const BundleAdjustConfig& config, SolveState* s,
                 std::vector<std::string>* warnings)
      : in_(in),
        opt_(opt),
        sigma_px_(sigma_px),
        use_(use),
        config_(config),
        s_(s),
        warnings_(warnings),
        problem_(ProblemOptions()) {}

  BaOutcome Run();

 private:
  static ceres::Problem::Options ProblemOptions() {
    ceres::Problem::Options popt;
    popt.manifold_ownership = ceres::TAKE_OWNERSHIP;
    popt.loss_function_ownership = ceres::TAKE_OWNERSHIP;
    popt.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    return popt;
  }
  bool motion_only() const { return config_.hold_landmarks; }
  void UseGaugeManifold();
  void PreintegrateWindows();
  void AddPose(int k);
  void AddReprojection();
  void AddInertial();
  void AddGapLinks();
  void AddPriors();
  void CollectBlocks();
  void Solve(BaOutcome* out);
  void Covariance(BaOutcome* out);
  // The first IMU frame's bias block (the bias prior's; -1: none).
  int FirstBiasFrame() const {
    int fb = -1;
    for (int k = first_; k <= last_ && fb < 0; ++k) {
      if (problem_.HasParameterBlock(s_->bias[k].data())) fb = k;
    }
    return fb;
  }
  // The frame that sets the scale (the reported scale sigma; vision only,
  // the distance prior that holds it): the solved frame farthest from the
  // first at the current estimate. Not simply the last: a take that comes
  // back to where it started (crane_repeat, a pan and back) has a
  // first-to-last distance near zero, which makes that distance's relative
  // sigma meaningless (43 % reported on crane_repeat at 2000 frames whose
  // scale error is 6e-5) and the vision-only prior degenerate. last_ when no
  // solved frame is farther.
  int ScaleFrame() const {
    int best = last_;
    double best_d = -1;
    const Eigen::Vector3d p0(s_->T_W_B[first_][4], s_->T_W_B[first_][5], s_->T_W_B[first_][6]);
    for (int k = first_ + 1; k <= last_; ++k) {
      if (!problem_.HasParameterBlock(s_->T_W_B[k].data())) continue;
      const Eigen::Vector3d p(s_->T_W_B[k][4], s_->T_W_B[k][5], s_->T_W_B[k][6]);
      const double d = (p - p0).norm();
      if (d > best_d) {
        best_d = d;
        best = k;
      }
    }
    return best;
  }

  const SolverInput& in_;
  const SolveOptions& opt_;
  const double sigma_px_;
  const std::vector<bool>& use_;
  const BundleAdjustConfig& config_;
  SolveState* s_;
  std::vector<std::string>* warnings_;
  ceres::Problem problem_;
  int first_ = -1, last_ = -1;  // solved frames
  double td_lin_ = 0;           // td of the preintegration
  FrameWindows win_;
  // The accelerometer / gyro parts of the window covariances (IMU noise estimate).
  std::vector<SolveWindow> win_a_, win_g_;
  std::vector<VceBlock> vce_blocks_;
  bool any_imu_ = false;
  // The first pose's gauge held by GaugePriorResidual (its residual block)
  // rather than by FirstPoseGaugeManifold.
  bool gauge_prior_ = false;
  ceres::ResidualBlockId gauge_prior_id_ = nullptr;
  // Its 1-sigma (rad and m): stiff enough that the gauge moves by round-off
  // only, far from the pivots' range (the solve's Jacobi scaling and the
  // covariance's equilibration normalise the columns anyway).
  static constexpr double kGaugePriorSigma = 1e-6;
  // The problem's blocks in a canonical order (solver/ordering.h): the
  // landmark blocks (point_list_: the one place that tells them) in index
  // order; per frame its pose, velocity and bias; td; sim.
  std::vector<double*> point_list_, frame_list_;
};

void BundleAdjuster::PreintegrateWindows() {
  td_lin_ = s_->td_s;
  if (opt_.use_imu)
    win_ = PreintegrateFrameWindows(in_, opt_.model.imu_noise, td_lin_, WindowBiases(*s_));
  if (opt_.use_imu && config_.vce) {
    *config_.vce = VceSums{};
    win_a_ = SolveWindows(*s_, PreintegrateFrameWindows(in_, AccelOnlyNoise(opt_.model.imu_noise),
                                                        td_lin_, WindowBiases(*s_)));
    win_g_ = SolveWindows(*s_, PreintegrateFrameWindows(in_, GyroOnlyNoise(opt_.model.imu_noise),
                                                        td_lin_, WindowBiases(*s_)));
  }
}

void BundleAdjuster::AddPose(int k) {
  double* x = s_->T_W_B[k].data();
  if (problem_.HasParameterBlock(x)) return;
  if (k == first_) {
    const SE3d T = SE3d::FromData(x);
    if (opt_.use_imu && !motion_only()) {
      // The gauge as a prior (GaugePriorResidual, added in AddPriors): the
      // block keeps the 6-dim tangent of every other pose, so the Schur
      // eliminator is Ceres' fixed-size <2,3,6> one. The covariance swaps
      // the prior back for the gauge manifold (UseGaugeManifold).
      problem_.AddParameterBlock(x, 7, new SE3Manifold);
      gauge_prior_ = true;
    } else if (opt_.use_imu) {
      problem_.AddParameterBlock(x, 7,
                                 new FirstPoseGaugeManifold(new FirstPoseGaugeChart(
                                     T.unit_quaternion(), T.translation())));
    } else {
      problem_.AddParameterBlock(x, 7, new SE3Manifold);
      problem_.SetParameterBlockConstant(x);
    }
  } else {
    problem_.AddParameterBlock(x, 7, new SE3Manifold);
  }
}

// Reprojection: the observations in use of solved frames and points, the
// points seen twice in use.
void BundleAdjuster::AddReprojection() {
  const int nl = int(in_.track_ids.size());
  std::vector<int> nobs_point(nl, 0);
  for (size_t i = 0; i < use_.size(); ++i) {
    if (use_[i]) ++nobs_point[in_.observations[i].landmark_index];
  }
  SolveState* s = s_;
  for (size_t i = 0; i < use_.size(); ++i) {
    if (!use_[i]) continue;
    const Observation& o = in_.observations[i];
    if (!s->frame_valid[o.frame_index] || !s->point_valid[o.landmark_index]) continue;
    if (nobs_point[o.landmark_index] < 2) continue;
    AddPose(o.frame_index);
    if (motion_only() && config_.structure_similarity != nullptr) {
      const Eigen::Vector3d c(s->T_W_B[first_][4], s->T_W_B[first_][5], s->T_W_B[first_][6]);
      problem_.AddResidualBlock(
          new ReprojectionSimilarityCost(&in_.cameras[o.frame_index],
                                         in_.frames[o.frame_index].T_B_C.inverse(), o.uv, sigma_px_,
                                         Eigen::Vector3d(s->points[o.landmark_index].data()), c),
          new ceres::HuberLoss(opt_.ba.huber_sigmas), s->T_W_B[o.frame_index].data(),
          config_.structure_similarity);
      continue;
    }
    problem_.AddResidualBlock(
        new ReprojectionCostAnalytic(&in_.cameras[o.frame_index],
                                     in_.frames[o.frame_index].T_B_C.inverse(), o.uv, sigma_px_),
        new ceres::HuberLoss(opt_.ba.huber_sigmas), s->T_W_B[o.frame_index].data(),
        s->points[o.landmark_index].data());
  }
}

// Inertial: a preintegration residual and a bias random walk per solve window.
void BundleAdjuster::AddInertial() {
  if (!opt_.use_imu) return;
  SolveState* s = s_;
  double* td = &s->td_s;
  const std::vector<SolveWindow> wins = SolveWindows(*s, win_);
  for (size_t wi = 0; wi < wins.size(); ++wi) {
    const SolveWindow& w = wins[wi];
    ceres::CostFunction* imu_cost = nullptr;
    ceres::CostFunction* rw_cost = nullptr;
    try {
      imu_cost = ImuPreintegrationCost::Create(w.pim, GravityW(), td_lin_);
      rw_cost = ImuBiasRandomWalkCost::Create(w.pim.bias_rw_cov);
    } catch (const std::exception& e) {
      delete imu_cost;
      warnings_->push_back("frame " + std::to_string(in_.frames[w.prev].frame) +
                           ": IMU window skipped (" + e.what() + ")");
    }
    if (imu_cost && rw_cost) {
      AddPose(w.prev);
      AddPose(w.k);
      ceres::LossFunction* imu_loss =
          opt_.ba.imu_cauchy_chi2 > 0 ? new ceres::CauchyLoss(std::sqrt(opt_.ba.imu_cauchy_chi2))
                                      : nullptr;
      const auto id_imu = problem_.AddResidualBlock(imu_cost, imu_loss, s->T_W_B[w.prev].data(),
                                                    s->v_W[w.prev].data(), s->bias[w.prev].data(),
                                                    s->T_W_B[w.k].data(), s->v_W[w.k].data(), td);
      const auto id_rw =
          problem_.AddResidualBlock(rw_cost, nullptr, s->bias[w.prev].data(), s->bias[w.k].data());
      any_imu_ = true;
      if (config_.vce && wi < win_a_.size() && wi < win_g_.size() && win_a_[wi].k == w.k &&
          win_g_[wi].k == w.k) {
        vce_blocks_.push_back({id_imu, w.pim.cov, win_a_[wi].pim.cov, win_g_[wi].pim.cov});
        vce_blocks_.push_back(
            {id_rw, w.pim.bias_rw_cov, win_a_[wi].pim.bias_rw_cov, win_g_[wi].pim.bias_rw_cov});
      }
    }
  }
}

// Gaps in the stream (windows not covered: bursts lost with dropped
// polls, issue 15) break the inertial chain; the frames in the gap rest on
// the tracks. The biases either side stay linked by their random walk
// over the gap's duration (else the segment after it has no bias prior),
// the velocities not (the motion in the gap is unmeasured).
void BundleAdjuster::AddGapLinks() {
  if (!(opt_.use_imu && any_imu_)) return;
  SolveState* s = s_;
  const std::vector<SolveWindow> wins = SolveWindows(*s, win_);
  for (size_t wi = 0; wi + 1 < wins.size(); ++wi) {
    const int a = wins[wi].k, b = wins[wi + 1].prev;
    if (b == a || !problem_.HasParameterBlock(s->bias[a].data()) ||
        !problem_.HasParameterBlock(s->bias[b].data())) {
      continue;
    }
    const double dt = double(in_.frames[b].poll_ns - in_.frames[a].poll_ns) * 1e-9;
    if (!(dt > 0)) continue;
    problem_.AddResidualBlock(
        ImuBiasRandomWalkCost::Create(BiasRandomWalkCovariance(opt_.model.imu_noise, dt)), nullptr,
        s->bias[a].data(), s->bias[b].data());
  }
}

void BundleAdjuster::AddPriors() {
  SolveState* s = s_;
  double* td = &s->td_s;
  if (gauge_prior_) {
    double* x0 = s->T_W_B[first_].data();
    const SE3d T = SE3d::FromData(x0);
    gauge_prior_id_ = problem_.AddResidualBlock(
        new ceres::AutoDiffCostFunction<GaugePriorResidual, 4, 7>(new GaugePriorResidual(
            T.unit_quaternion(), T.translation(), kGaugePriorSigma, kGaugePriorSigma)),
        nullptr, x0);
  }
  if (any_imu_) {
    // Weak priors: biases of the first IMU frame, td.
    const int fb = FirstBiasFrame();
    Eigen::Matrix<double, 6, 1> b0 = Eigen::Matrix<double, 6, 1>::Zero(), sig;
    sig << Eigen::Vector3d::Constant(opt_.model.accel_bias_prior_sigma),
        Eigen::Vector3d::Constant(opt_.model.gyro_bias_prior_sigma);
    problem_.AddResidualBlock(
        new ceres::AutoDiffCostFunction<BiasPriorResidual, 6, 6>(new BiasPriorResidual(b0, sig)),
        nullptr, s->bias[fb].data());
    problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<ScalarPriorResidual, 1, 1>(
                                  new ScalarPriorResidual{0.0, 1.0 / opt_.model.td_prior_sigma_s}),
                              nullptr, td);
  } else if (!opt_.use_imu && last_ != first_) {
    // Vision only: hold the scale by the distance from the first frame to
    // the farthest (ScaleFrame).
    const int sf = ScaleFrame();
    const Eigen::Vector3d ta(s->T_W_B[first_][4], s->T_W_B[first_][5], s->T_W_B[first_][6]);
    const Eigen::Vector3d tb(s->T_W_B[sf][4], s->T_W_B[sf][5], s->T_W_B[sf][6]);
    const double d = std::max((tb - ta).norm(), 1e-3);
    if (sf != first_ && problem_.HasParameterBlock(s->T_W_B[sf].data())) {
      problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<DistancePriorResidual, 1, 7, 7>(
                                    new DistancePriorResidual(d, 1e-4 * d)),
                                nullptr, s->T_W_B[first_].data(), s->T_W_B[sf].data());
    }
  }
}

void BundleAdjuster::CollectBlocks() {
  SolveState* s = s_;
  const int nf = int(in_.frames.size());
  const int nl = int(in_.track_ids.size());
  double* td = &s->td_s;
  double* sim = config_.structure_similarity;
  for (int j = 0; j < nl; ++j) {
    if (problem_.HasParameterBlock(s->points[j].data())) point_list_.push_back(s->points[j].data());
  }
  for (int k = 0; k < nf; ++k) {
    for (double* b : {s->T_W_B[k].data(), s->v_W[k].data(), s->bias[k].data()}) {
      if (problem_.HasParameterBlock(b)) frame_list_.push_back(b);
    }
  }
  if (problem_.HasParameterBlock(td)) frame_list_.push_back(td);
  if (sim != nullptr && problem_.HasParameterBlock(sim)) frame_list_.push_back(sim);
}

void BundleAdjuster::Solve(BaOutcome* out) {
  ceres::Solver::Options so;
  const bool sparse = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ||
                      ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE);
  if (motion_only()) {
    // Landmarks held (up to sim): what is left is a chain of frames coupled
    // by the IMU windows, plus the few shot-wide unknowns (td, sim).
    for (double* b : point_list_) problem_.SetParameterBlockConstant(b);
    so.linear_solver_type = sparse ? ceres::SPARSE_NORMAL_CHOLESKY : ceres::DENSE_QR;
  } else {
    so.linear_solver_type = sparse ? ceres::SPARSE_SCHUR : ceres::DENSE_SCHUR;
  }
  so.linear_solver_ordering = DeterministicOrdering(problem_, point_list_, frame_list_);
  so.num_threads = std::max(1, opt_.ceres_threads);
  so.max_num_iterations = opt_.ba.max_iterations;
  so.function_tolerance = opt_.ba.function_tolerance;
  so.gradient_tolerance = opt_.ba.gradient_tolerance;
  so.parameter_tolerance = opt_.ba.parameter_tolerance;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem_, &summary);
  out->iterations = int(summary.iterations.size());
  out->cost = summary.final_cost;
  out->usable = summary.IsSolutionUsable();
  out->message = summary.BriefReport();
  LogCeresSummary(motion_only() ? "motion-only adjustment" : "bundle adjustment", summary);
}

// The covariance's gauge is the manifold's (the 2-dim tilt block the reported
// tilt sigma is read from, the undetermined-subspace test without the prior's
// stiff directions): the prior is removed and the first pose gets
// FirstPoseGaugeManifold around its solved value (Plus(x, 0) = x).
void BundleAdjuster::UseGaugeManifold() {
  if (!gauge_prior_) return;
  double* x0 = s_->T_W_B[first_].data();
  problem_.RemoveResidualBlock(gauge_prior_id_);
  const SE3d T = SE3d::FromData(x0);
  problem_.SetManifold(x0, new FirstPoseGaugeManifold(
                               new FirstPoseGaugeChart(T.unit_quaternion(), T.translation())));
  gauge_prior_ = false;
}

// The marginal covariance at the solution (the reported uncertainties) and
// the IMU noise estimate's sums, IMU-aided solves only.
void BundleAdjuster::Covariance(BaOutcome* out_ptr) {
  BaOutcome& out = *out_ptr;
  SolveState* s = s_;
  double* td = &s->td_s;
  VceSums* vce = config_.vce;
  const bool covariance = config_.covariance;
  const int first = first_, last = ScaleFrame();
  const bool want_vce = vce && out.usable && !vce_blocks_.empty();
  if (!((covariance || want_vce) && out.usable && any_imu_)) return;
  UseGaugeManifold();
  const int fb = FirstBiasFrame();
  const bool has_last = last != first && problem_.HasParameterBlock(s->T_W_B[last].data());
  // Marginal covariance of the non-landmark blocks (landmarks eliminated
  // by their Schur complement; see MarginalCovariance).
  std::vector<double*> others;
  std::vector<double*> point_blocks;
  for (double* b : frame_list_) {
    if (!problem_.IsParameterBlockConstant(b)) others.push_back(b);
  }
  for (double* b : point_list_) {
    if (!problem_.IsParameterBlockConstant(b)) point_blocks.push_back(b);
  }
  std::vector<const double*> wanted = {td, s->bias[fb].data()};
  if (problem_.ParameterBlockTangentSize(s->T_W_B[first].data()) == 2 &&
      !problem_.IsParameterBlockConstant(s->T_W_B[first].data())) {
    wanted.push_back(s->T_W_B[first].data());
  }
  if (has_last) wanted.push_back(s->T_W_B[last].data());
  // The IMU noise estimate needs the covariance of every inertial block's
  // unknowns (the selected inverse; up to kMaxVceUnknowns).
  int nc_all = 0;
  for (double* b : others) nc_all += problem_.ParameterBlockTangentSize(b);
  const bool vce_here = want_vce && nc_all <= kMaxVceUnknowns;
  if (want_vce && !vce_here) {
    warnings_->push_back("IMU noise estimation skipped: " + std::to_string(nc_all) +
                         " unknowns (more than " + std::to_string(kMaxVceUnknowns) + ")");
  }
  MarginalCovarianceOptions mco;
  mco.num_threads = std::max(1, opt_.num_threads);
  mco.selected_inverse = vce_here;
  const MarginalCovarianceResult mc =
      ComputeMarginalCovariance(&problem_, others, point_blocks, wanted, mco);
  const bool any_undetermined =
      std::find(mc.undetermined.begin(), mc.undetermined.end(), true) != mc.undetermined.end();
  // (Undetermined: a direction in the null space of S, rank_deficiency > 0.)
  if (vce_here && mc.ok && (any_undetermined || mc.rank_deficiency > 0)) {
    warnings_->push_back(
        "IMU noise estimation skipped: the information has undetermined "
        "directions");
  } else if (vce_here && mc.ok) {
    try {
      *vce = AccumulateVarianceComponents(
          &problem_, others, mc.offset, [&mc](int a, int b) { return mc.InverseAt(a, b); },
          vce_blocks_);
    } catch (const std::exception& e) {
      warnings_->push_back(e.what());
    }
  }
  const bool computed = mc.ok && covariance;
  if (covariance && mc.rank_deficiency > 0) {
    warnings_->push_back("covariance: " + std::to_string(mc.rank_deficiency) +
                         " direction(s) the data do not determine (reported as not "
                         "determined in report.json \"determination\")");
  }
  if (covariance && mc.landmarks_left_out > 0) {
    Progress(opt_, "covariance: " + std::to_string(mc.landmarks_left_out) +
                       " landmark(s) with undetermined structure left out (conservative)");
  }
  out.uncertainty.landmarks_left_out = mc.landmarks_left_out;
  if (computed) {
    ReportedUncertainty(problem_, mc, s, td, fb, first, last, has_last, opt_, &out.uncertainty);
    out.uncertainty.covariance_ok = true;
  } else if (covariance) {
    warnings_->push_back("covariance: not computed (" + mc.message + ")");
  }
}

BaOutcome BundleAdjuster::Run() {
  BaOutcome out;
  const int nf = int(in_.frames.size());
  PreintegrateWindows();
  for (int k = 0; k < nf; ++k) {
    if (!s_->frame_valid[k]) continue;
    if (first_ < 0) first_ = k;
    last_ = k;
  }
  if (first_ < 0) {
    out.message = "no frame to solve";
    return out;
  }
  AddPose(first_);
  AddReprojection();
  AddInertial();
  AddGapLinks();
  AddPriors();
  CollectBlocks();
  Solve(&out);
  Covariance(&out);
  return out;
}

}  // namespace

BaOutcome BundleAdjust(const SolverInput& in, const SolveOptions& opt, double sigma_px,
                       const std::vector<bool>& use, const BundleAdjustConfig& config,
                       SolveState* s, std::vector<std::string>* warnings) {
  return BundleAdjuster(in, opt, sigma_px, use, config, s, warnings).Run();
}

}  // namespace pt
