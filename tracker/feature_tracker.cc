// FeatureTracker: the frame-by-frame engine of tracker.h (OpenCV inside).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <stdexcept>

#include "tracker/epipolar.h"
#include "tracker/noise_estimate.h"
#include "tracker/template_align.h"
#include "tracker/tracker.h"

namespace pt::tracker {

bool TrackOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (target_features < 1) return fail("target_features must be >= 1");
  if (grid_cols < 1 || grid_rows < 1) return fail("grid_cols and grid_rows must be >= 1");
  if (!(min_distance_px >= 1)) return fail("min_distance_px must be >= 1");
  if (!(quality_level > 0 && quality_level < 1)) return fail("quality_level must be in (0, 1)");
  if (detect_every < 1) return fail("detect_every must be >= 1");
  if (klt_window < 5 || klt_window % 2 == 0) return fail("klt_window must be odd and >= 5");
  if (klt_levels < 0 || klt_levels > 8) return fail("klt_levels must be in [0, 8]");
  if (klt_window_predicted < 5 || klt_window_predicted % 2 == 0 ||
      klt_window_predicted > klt_window) {
    return fail("klt_window_predicted must be odd, >= 5 and <= klt_window");
  }
  if (klt_levels_predicted < 0 || klt_levels_predicted > klt_levels) {
    return fail("klt_levels_predicted must be in [0, klt_levels]");
  }
  if (!(fb_max_px > 0)) return fail("fb_max_px must be > 0");
  if (template_half < 2 || template_half > 30) return fail("template_half must be in [2, 30]");
  if (template_half_min < 2 || template_half_min > template_half) {
    return fail("template_half_min must be in [2, template_half]");
  }
  if (!(centre_max_shift_px >= 0)) return fail("centre_max_shift_px must be >= 0");
  if (!(centre_min_gain >= 1)) return fail("centre_min_gain must be >= 1");
  if (!(refine_max_px > 0)) return fail("refine_max_px must be > 0");
  if (!(min_ncc > -1 && min_ncc <= rekey_ncc && rekey_ncc <= 1)) {
    return fail("need -1 < min_ncc <= rekey_ncc <= 1");
  }
  if (border_px < 0) return fail("border_px must be >= 0");
  if (!(prediction_depth_m > 0)) return fail("prediction_depth_m must be > 0");
  if (!std::isfinite(td_s)) return fail("td_s must be finite");
  if (!(verify_px > 0)) return fail("verify_px must be > 0");
  if (!(verify_loose_rad > 0)) return fail("verify_loose_rad must be > 0");
  if (ransac_iterations < 1) return fail("ransac_iterations must be >= 1");
  if (threads < 0) return fail("threads must be >= 0");
  if (min_track_length < 1) return fail("min_track_length must be >= 1");
  for (const auto& r : mask_rects) {
    if (!(r.x1 > r.x0 && r.y1 > r.y0)) return fail("a mask rectangle needs x1 > x0 and y1 > y0");
  }
  return true;
}

namespace {

struct Track {
  long long id = 0;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  FeatureTemplate tpl;
  Eigen::Matrix2d A = Eigen::Matrix2d::Identity();  // reference template -> current frame
  double tpl_noise_var = 0;  // noise variance of the template's frame (tracker units)
  int length = 0;
};

}  // namespace

struct FeatureTracker::Impl {
  int width, height;
  TrackOptions opt;
  cv::Mat user_mask;  // CV_8U, 255 = may track, 0 = masked (empty: none)
  // This frame's mask (SetFrameMask): user_mask and the frame's own (empty:
  // none, user_mask applies).
  cv::Mat frame_mask;
  const cv::Mat& Mask() const { return frame_mask.empty() ? user_mask : frame_mask; }
  float scale = 0;    // grey -> 8-bit range, fixed at the first frame
  float best_response = 0;  // best corner response of the last full-frame detection
  double noise_sigma = 0;   // this frame's noise estimate (tracker units; noise_estimate.h)
  cv::Mat prev_f, cur_f, cur_u8, detect_mask;
  std::vector<cv::Mat> prev_pyr, cur_pyr;
  bool have_prev = false;
  bool prev_geom_valid = false;
  std::optional<CookeCamera> prev_camera;
  Eigen::Isometry3d prev_T_B_C = Eigen::Isometry3d::Identity();
  std::vector<Track> tracks;
  long long next_id = 0;
  int frame_count = 0;
  TrackingStats stats;
  FrameTrackStats fs;
  long long track_frames_sum = 0;  // lengths of ended tracks
  double prediction_error_sum = 0;
  long long prediction_error_n = 0;

  void EndTrack(const Track& t) {
    track_frames_sum += t.length;
    stats.max_track_length = std::max(stats.max_track_length, t.length);
  }

  // Inside the trackable area for a template of half side `half`: the
  // template inside the image with a 2 px margin past border_px, or, with
  // clipped templates, the point itself at least border_px + 1 px from the
  // edge (its own pixel's central difference inside the image).
  double Margin(int half) const {
    return opt.clip_templates ? opt.border_px + 1 : opt.border_px + half + 2;
  }
  bool Allowed(const Eigen::Vector2d& uv, int half) const {
    const double b = Margin(half);
    if (!(uv.x() >= b && uv.y() >= b && uv.x() <= width - 1 - b && uv.y() <= height - 1 - b)) {
      return false;
    }
    const cv::Mat& mask = Mask();
    if (!mask.empty()) {
      const int x = int(std::lround(uv.x())), y = int(std::lround(uv.y()));
      if (mask.at<uint8_t>(y, x) == 0) return false;
    }
    return true;
  }

  // Predicted pixel in the current frame through the lens and the gyro
  // rotation (tracker.h step 1); false if the projection fails.
  static bool Predict(const CookeCamera& cam1, const Eigen::Isometry3d& T_B_C1,
                      const CookeCamera& cam2, const Eigen::Isometry3d& T_B_C2,
                      const Eigen::Matrix3d& R_B1_B2, double depth_m, const Eigen::Vector2d& uv1,
                      Eigen::Vector2d* uv2) {
    const CameraRay ray = cam1.RayFromPixel(uv1);
    if (!(ray.direction_C.z() > 1e-6)) return false;
    const Eigen::Vector3d p_C1 =
        ray.origin_C + ((depth_m - ray.origin_C.z()) / ray.direction_C.z()) * ray.direction_C;
    const Eigen::Vector3d p_B2 = R_B1_B2.transpose() * (T_B_C1 * p_C1);
    return cam2.Project(T_B_C2.inverse() * p_B2, uv2);
  }
};

FeatureTracker::FeatureTracker(int width, int height, const TrackOptions& options)
    : impl_(std::make_unique<Impl>()) {
  std::string why;
  if (!options.Check(&why)) throw std::invalid_argument("FeatureTracker: " + why);
  if (width < 32 || height < 32) throw std::invalid_argument("FeatureTracker: image too small");
  impl_->width = width;
  impl_->height = height;
  impl_->opt = options;
  if (!options.mask_rects.empty()) {
    impl_->user_mask = cv::Mat(height, width, CV_8U, cv::Scalar(255));
    for (const auto& r : options.mask_rects) {
      const int x0 = std::clamp(int(std::floor(r.x0)), 0, width);
      const int x1 = std::clamp(int(std::ceil(r.x1)), 0, width);
      const int y0 = std::clamp(int(std::floor(r.y0)), 0, height);
      const int y1 = std::clamp(int(std::ceil(r.y1)), 0, height);
      if (x1 > x0 && y1 > y0) impl_->user_mask(cv::Rect(x0, y0, x1 - x0, y1 - y0)) = 0;
    }
  }
}

FeatureTracker::~FeatureTracker() = default;

int FeatureTracker::live_features() const { return int(impl_->tracks.size()); }

const FrameTrackStats& FeatureTracker::last_frame_stats() const { return impl_->fs; }

void FeatureTracker::SetAllowedMask(const std::vector<uint8_t>& allowed) {
  Impl& m = *impl_;
  if (allowed.size() != size_t(m.width) * size_t(m.height)) {
    throw std::invalid_argument("FeatureTracker::SetAllowedMask: size mismatch");
  }
  cv::Mat extra(m.height, m.width, CV_8U, const_cast<uint8_t*>(allowed.data()));
  if (m.user_mask.empty()) {
    m.user_mask = extra.clone();
  } else {
    cv::bitwise_and(m.user_mask, extra, m.user_mask);
  }
}

void FeatureTracker::SetFrameMask(const std::vector<uint8_t>& allowed) {
  Impl& m = *impl_;
  if (allowed.empty()) {
    m.frame_mask.release();
    return;
  }
  if (allowed.size() != size_t(m.width) * size_t(m.height)) {
    throw std::invalid_argument("FeatureTracker::SetFrameMask: size mismatch");
  }
  cv::Mat frame(m.height, m.width, CV_8U, const_cast<uint8_t*>(allowed.data()));
  if (m.user_mask.empty()) {
    frame.copyTo(m.frame_mask);
  } else {
    cv::bitwise_and(m.user_mask, frame, m.frame_mask);
  }
}

void FeatureTracker::AddFrame(long long frame, const float* grey, const FrameGeometry* geometry,
                              bool new_segment, std::vector<TrackObservation>* out) {
  Impl& m = *impl_;
  const TrackOptions& opt = m.opt;
  ++m.stats.frames;
  const TrackEndCounts ended_before = m.stats.ended;
  m.fs = FrameTrackStats();
  m.fs.frame = frame;
  ++m.frame_count;
  const cv::Mat in(m.height, m.width, CV_32F, const_cast<float*>(grey));
  if (m.scale == 0) {
    // 99th percentile of a subsample -> 220 of 255 (fixed for the shot, so
    // brightness constancy holds between frames).
    std::vector<float> s;
    for (int y = 0; y < m.height; y += 7) {
      for (int x = 0; x < m.width; x += 7) s.push_back(in.at<float>(y, x));
    }
    const size_t k = s.size() * 99 / 100;
    std::nth_element(s.begin(), s.begin() + long(k), s.end());
    m.scale = s[k] > 0 ? 220.0f / s[k] : 1.0f;
  }
  in.convertTo(m.cur_f, CV_32F, m.scale);
  cv::Mat& cur_u8 = m.cur_u8;  // buffers reused from frame to frame
  m.cur_f.convertTo(cur_u8, CV_8U);
  const cv::Size win(opt.klt_window, opt.klt_window);
  cv::buildOpticalFlowPyramid(cur_u8, m.cur_pyr, win, opt.klt_levels, true);
  const FloatPlane cur_plane{m.width, m.height, reinterpret_cast<const float*>(m.cur_f.data)};
  m.noise_sigma = opt.noise_corrected_ncc ? EstimateNoiseSigma(cur_plane) : 0.0;
  m.fs.noise_sigma = m.noise_sigma;
  const double noise_var = m.noise_sigma * m.noise_sigma;
  // The appearance statistic (step 3): the correlation with the reference
  // corrected for the noise of both (noise_estimate.h); the bilinear
  // samples of this frame carry less noise than its pixels.
  auto appearance_ncc = [&](const Track& tr, const AlignResult& a) {
    if (!opt.noise_corrected_ncc) return a.ncc;
    const Eigen::Vector2d d = a.p - tr.tpl.f;
    const double c = BilinearNoiseFactor(d.x() - std::floor(d.x()), d.y() - std::floor(d.y()));
    return NoiseCorrectedNcc(a.ncc, a.template_var, tr.tpl_noise_var, a.sample_var,
                             c * noise_var);
  };

  if (new_segment || !m.have_prev) {
    if (m.have_prev) m.stats.ended.gap += int(m.tracks.size());
    for (const Track& t : m.tracks) m.EndTrack(t);
    m.tracks.clear();
  }

  const bool geom_now = geometry && geometry->camera;
  const bool rot_known = geom_now && geometry->R_Bprev_B.has_value() && m.prev_geom_valid &&
                         !new_segment && m.have_prev;

  if (!m.tracks.empty()) {
    const size_t n = m.tracks.size();
    std::vector<cv::Point2f> p0(n), p1, pb, pred(n);
    const bool predict = opt.gyro_prediction && rot_known;
    if (predict) m.stats.gyro_prediction_used = true;
    m.fs.tracked = int(n);
    m.fs.gyro_prediction = predict;
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d& uv = m.tracks[i].uv;
      p0[i] = cv::Point2f(float(uv.x()), float(uv.y()));
      Eigen::Vector2d pr = uv;
      if (predict &&
          !Impl::Predict(*m.prev_camera, m.prev_T_B_C, *geometry->camera, geometry->T_B_C,
                         *geometry->R_Bprev_B, opt.prediction_depth_m, uv, &pr)) {
        pr = uv;
      }
      pred[i] = cv::Point2f(float(pr.x()), float(pr.y()));
    }
    std::vector<uint8_t> st1, st2;
    std::vector<float> err;
    const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
    // Forward from the prediction, then backward from the forward result,
    // started where the prediction's offset predicts it (p1 - (pred - p0)),
    // not at p0 itself (which would let the backward pass agree trivially).
    auto klt = [&](const std::vector<cv::Point2f>& from, std::vector<cv::Point2f>* fwd,
                   std::vector<cv::Point2f>* bwd, std::vector<uint8_t>* s1,
                   std::vector<uint8_t>* s2, const std::vector<cv::Point2f>& start, int window,
                   int levels) {
      const cv::Size w(window, window);
      *fwd = start;
      cv::calcOpticalFlowPyrLK(m.prev_pyr, m.cur_pyr, from, *fwd, *s1, err, w, levels, crit,
                               cv::OPTFLOW_USE_INITIAL_FLOW);
      bwd->resize(from.size());
      for (size_t i = 0; i < from.size(); ++i) (*bwd)[i] = (*fwd)[i] - (start[i] - from[i]);
      cv::calcOpticalFlowPyrLK(m.cur_pyr, m.prev_pyr, *fwd, *bwd, *s2, err, w, levels, crit,
                               cv::OPTFLOW_USE_INITIAL_FLOW);
    };
    auto fb_ok = [&](size_t i) {
      return st1[i] && st2[i] &&
             std::hypot(double(pb[i].x - p0[i].x), double(pb[i].y - p0[i].y)) <= opt.fb_max_px;
    };
    const int win_fast = opt.klt_window_predicted, levels_fast = opt.klt_levels_predicted;
    const bool fast = predict && (win_fast != opt.klt_window || levels_fast != opt.klt_levels);
    klt(p0, &p1, &pb, &st1, &st2, pred, fast ? win_fast : opt.klt_window,
        fast ? levels_fast : opt.klt_levels);
    if (fast) {
      // Those the small search lost, or whose backward track missed: again
      // with the full window and levels.
      std::vector<size_t> retry;
      for (size_t i = 0; i < n; ++i) {
        const bool leaves =  // ends anyway
            !m.Allowed(Eigen::Vector2d(pred[i].x, pred[i].y), m.tracks[i].tpl.half);
        if (!leaves && !fb_ok(i)) retry.push_back(i);
      }
      if (!retry.empty()) {
        std::vector<cv::Point2f> q0(retry.size()), qs(retry.size()), q1, qb;
        std::vector<uint8_t> r1, r2;
        for (size_t j = 0; j < retry.size(); ++j) {
          q0[j] = p0[retry[j]];
          qs[j] = pred[retry[j]];
        }
        klt(q0, &q1, &qb, &r1, &r2, qs, opt.klt_window, opt.klt_levels);
        for (size_t j = 0; j < retry.size(); ++j) {
          const size_t i = retry[j];
          p1[i] = q1[j];
          pb[i] = qb[j];
          st1[i] = r1[j];
          st2[i] = r2[j];
        }
      }
    }
    // Reference refinement, in parallel over features.
    std::vector<AlignResult> al(n);
    std::vector<int> verdict(n, 0);  // 0 ok, 1 klt, 2 fb, 3 appearance, 4 border
    cv::parallel_for_(cv::Range(0, int(n)), [&](const cv::Range& r) {
      for (int i = r.start; i < r.end; ++i) {
        // Predicted out of the trackable area: the feature left the frame.
        const Track& tr = m.tracks[size_t(i)];
        if (!m.Allowed(Eigen::Vector2d(pred[size_t(i)].x, pred[size_t(i)].y), tr.tpl.half)) {
          verdict[size_t(i)] = 4;
          continue;
        }
        if (!st1[size_t(i)] || !st2[size_t(i)]) {
          verdict[size_t(i)] = 1;
          continue;
        }
        if (!fb_ok(size_t(i))) {
          verdict[size_t(i)] = 2;
          continue;
        }
        const Eigen::Vector2d klt(p1[size_t(i)].x, p1[size_t(i)].y);
        if (!m.Allowed(klt, tr.tpl.half)) {
          verdict[size_t(i)] = 4;
          continue;
        }
        AlignResult a =
            AlignTemplate(tr.tpl, cur_plane, klt, 10, 5e-3, tr.A, opt.clip_templates);
        if (a.ok) a.ncc = appearance_ncc(tr, a);
        if (!a.ok || (a.p - klt).norm() > opt.refine_max_px || a.ncc < opt.min_ncc) {
          verdict[size_t(i)] = 3;
          continue;
        }
        if (!m.Allowed(a.p, tr.tpl.half)) {
          verdict[size_t(i)] = 4;
          continue;
        }
        al[size_t(i)] = a;
      }
    });
    double frame_pred_sum = 0;
    int frame_pred_n = 0;
    for (size_t i = 0; i < n; ++i) {
      if (verdict[i] != 0) continue;
      frame_pred_sum += (al[i].p - Eigen::Vector2d(pred[i].x, pred[i].y)).norm();
      ++frame_pred_n;
    }
    m.prediction_error_sum += frame_pred_sum;
    m.prediction_error_n += frame_pred_n;
    m.fs.mean_prediction_error_px = frame_pred_n ? frame_pred_sum / frame_pred_n : 0.0;
    std::vector<Track> kept;
    std::vector<Eigen::Vector2d> prev_uv;
    kept.reserve(n);
    for (size_t i = 0; i < n; ++i) {
      Track& t = m.tracks[i];
      switch (verdict[i]) {
        case 1:
          ++m.stats.ended.klt_lost;
          m.EndTrack(t);
          continue;
        case 2:
          ++m.stats.ended.forward_backward;
          m.EndTrack(t);
          continue;
        case 3:
          ++m.stats.ended.appearance;
          m.EndTrack(t);
          continue;
        case 4:
          ++m.stats.ended.border;
          m.EndTrack(t);
          continue;
        default:
          break;
      }
      prev_uv.push_back(t.uv);
      t.uv = al[i].p;
      t.A = al[i].A;
      if (al[i].ncc < opt.rekey_ncc) {
        FeatureTemplate fresh;
        if (MakeTemplate(cur_plane, t.uv, t.tpl.half, &fresh, opt.clip_templates) &&
            fresh.h_ok) {
          t.tpl = std::move(fresh);
          t.tpl_noise_var = noise_var;
          t.A.setIdentity();
          ++m.stats.reanchors;
        }
      }
      kept.push_back(std::move(t));
    }
    m.tracks = std::move(kept);

    // Geometric verification with the gyro rotation (step 4).
    if (opt.verify && rot_known && m.tracks.size() >= 3) {
      const Eigen::Matrix3d R_C1_C2 =
          m.prev_T_B_C.linear().transpose() * (*geometry->R_Bprev_B) * geometry->T_B_C.linear();
      std::vector<Eigen::Vector3d> d1(m.tracks.size()), e(m.tracks.size());
      for (size_t i = 0; i < m.tracks.size(); ++i) {
        d1[i] = m.prev_camera->RayFromPixel(prev_uv[i]).direction_C;
        e[i] = R_C1_C2 * geometry->camera->RayFromPixel(m.tracks[i].uv).direction_C;
      }
      VerifyOptions vo;
      vo.max_residual_rad = opt.verify_px / geometry->camera->f_px();
      vo.loose_residual_rad = std::max(opt.verify_loose_rad, 3 * vo.max_residual_rad);
      vo.iterations = opt.ransac_iterations;
      vo.seed = unsigned(frame);
      const RotationVerification v = VerifyWithRotation(d1, e, vo);
      m.fs.verified = true;
      m.fs.translation_model = v.translation;
      m.fs.rotation_correction_rad = v.theta.norm();
      m.fs.verification_inliers = v.inliers;
      std::vector<Track> good;
      good.reserve(m.tracks.size());
      for (size_t i = 0; i < m.tracks.size(); ++i) {
        if (v.inlier[i]) {
          good.push_back(std::move(m.tracks[i]));
        } else {
          ++m.stats.ended.verification;
          m.EndTrack(m.tracks[i]);
        }
      }
      m.tracks = std::move(good);
    }
  }

  // Detection in under-filled cells (step 5).
  const int live = int(m.tracks.size());
  if (live < int(0.95 * opt.target_features) &&
      ((m.frame_count - 1) % opt.detect_every == 0 || live == 0)) {
    cv::Mat& mask = m.detect_mask;
    if (m.Mask().empty()) {
      mask.create(m.height, m.width, CV_8U);
      mask = cv::Scalar(255);
    } else {
      m.Mask().copyTo(mask);
    }
    const int b = int(std::ceil(m.Margin(opt.template_half_min)));
    mask.rowRange(0, b) = 0;
    mask.rowRange(m.height - b, m.height) = 0;
    mask.colRange(0, b) = 0;
    mask.colRange(m.width - b, m.width) = 0;
    const int cells = opt.grid_cols * opt.grid_rows;
    const int cap = (opt.target_features + cells - 1) / cells;
    std::vector<int> count(size_t(cells), 0);
    auto cell_of = [&](double x, double y) {
      const int cx = std::clamp(int(x * opt.grid_cols / m.width), 0, opt.grid_cols - 1);
      const int cy = std::clamp(int(y * opt.grid_rows / m.height), 0, opt.grid_rows - 1);
      return cy * opt.grid_cols + cx;
    };
    for (const Track& t : m.tracks) {
      ++count[size_t(cell_of(t.uv.x(), t.uv.y()))];
      cv::circle(mask, cv::Point(int(std::lround(t.uv.x())), int(std::lround(t.uv.y()))),
                 int(opt.min_distance_px), cv::Scalar(0), cv::FILLED);
    }
    // Full cells take no new corners.
    for (int c = 0; c < cells; ++c) {
      if (count[size_t(c)] < cap) continue;
      const int cx = c % opt.grid_cols, cy = c / opt.grid_cols;
      const int x0 = cx * m.width / opt.grid_cols, x1 = (cx + 1) * m.width / opt.grid_cols;
      const int y0 = cy * m.height / opt.grid_rows, y1 = (cy + 1) * m.height / opt.grid_rows;
      mask(cv::Rect(x0, y0, x1 - x0, y1 - y0)) = 0;
    }
    // Corners best first. Fewer than half the target features live (the
    // first frame, a whip pan): over the whole frame, quality relative to its best corner, whose
    // response is kept; otherwise per under-filled cell (the corner response
    // is computed only there) with the same absolute floor.
    std::vector<cv::Point2f> chosen;
    if (m.best_response <= 0 || 2 * live < opt.target_features) {
      std::vector<cv::Point2f> corners;
      std::vector<float> quality;
      cv::goodFeaturesToTrack(cur_u8, corners, 4 * opt.target_features, opt.quality_level,
                              opt.min_distance_px, mask, quality, 3, 3, false);
      if (!quality.empty()) m.best_response = *std::max_element(quality.begin(), quality.end());
      // The cells' shares: a cell with fewer corners than its share leaves
      // the rest to the others -- the per-cell cap is the largest one (at
      // least the equal share) whose corners fit the features still wanted,
      // no cap when all of them fit -- so a plate with texture in a few
      // cells is not held to the equal share, while the grid still spreads
      // the features where corners are plentiful.
      const int wanted = std::max(0, opt.target_features - live);
      std::vector<int> found(size_t(cells), 0);
      for (const auto& c : corners) ++found[size_t(cell_of(c.x, c.y))];
      auto taken = [&](int cell_cap) {
        long long sum = 0;
        for (int c = 0; c < cells; ++c) {
          sum += std::min(found[size_t(c)], std::max(0, cell_cap - count[size_t(c)]));
        }
        return sum;
      };
      int cell_cap = cap;
      if (taken(cap) < wanted) {
        int hi = cap + int(corners.size());
        if (taken(hi) <= wanted) {
          cell_cap = hi;
        } else {
          int lo = cap;  // taken(lo) <= wanted < taken(hi)
          while (hi - lo > 1) {
            const int mid = lo + (hi - lo) / 2;
            (taken(mid) <= wanted ? lo : hi) = mid;
          }
          cell_cap = lo;
        }
      }
      for (const auto& c : corners) {
        const int cell = cell_of(c.x, c.y);
        if (count[size_t(cell)] >= cell_cap) continue;
        ++count[size_t(cell)];
        chosen.push_back(c);
      }
    } else {
      const float floor = float(opt.quality_level * m.best_response);
      for (int c = 0; c < cells; ++c) {
        if (count[size_t(c)] >= cap) continue;
        const int cx = c % opt.grid_cols, cy = c / opt.grid_cols;
        const int x0 = cx * m.width / opt.grid_cols, x1 = (cx + 1) * m.width / opt.grid_cols;
        const int y0 = cy * m.height / opt.grid_rows, y1 = (cy + 1) * m.height / opt.grid_rows;
        const cv::Rect roi(x0, y0, x1 - x0, y1 - y0);
        if (cv::countNonZero(mask(roi)) == 0) continue;
        std::vector<cv::Point2f> corners;
        std::vector<float> quality;
        cv::goodFeaturesToTrack(cur_u8(roi), corners, cap - count[size_t(c)], opt.quality_level,
                                opt.min_distance_px, mask(roi), quality, 3, 3, false);
        for (size_t k = 0; k < corners.size(); ++k) {
          if (quality[k] < floor) continue;
          chosen.push_back(corners[k] + cv::Point2f(float(x0), float(y0)));
          ++count[size_t(c)];
        }
      }
    }
    if (!chosen.empty()) {
      cv::cornerSubPix(cur_u8, chosen, cv::Size(3, 3), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.01));
    }
    const size_t before_detection = m.tracks.size();
    for (const auto& c : chosen) {
      Track t;
      t.uv = Eigen::Vector2d(c.x, c.y);
      // The largest template that fits here (down to template_half_min).
      const double edge = std::min(std::min(t.uv.x(), t.uv.y()),
                                   std::min(m.width - 1 - t.uv.x(), m.height - 1 - t.uv.y()));
      // Clipped templates: the full size, clipped to the image there.
      const int half = opt.clip_templates
                           ? opt.template_half
                           : std::min(opt.template_half, int(std::floor(edge)) - opt.border_px - 2);
      if ((!opt.clip_templates && half < opt.template_half_min) || !m.Allowed(t.uv, half) ||
          !MakeTemplate(cur_plane, t.uv, half, &t.tpl, opt.clip_templates) || !t.tpl.h_ok) {
        continue;
      }
      if (opt.centre_min_variance) {
        CentreOnMinimumVariance(&t.tpl, opt.centre_max_shift_px, opt.centre_min_gain);
        t.uv = t.tpl.f;
        if (!t.tpl.h_ok || !m.Allowed(t.uv, half)) continue;
      }
      t.tpl_noise_var = noise_var;
      t.id = m.next_id++;
      m.tracks.push_back(std::move(t));
    }
    m.fs.detected = int(m.tracks.size() - before_detection);
  }

  for (Track& t : m.tracks) {
    ++t.length;
    out->push_back({frame, t.id, t.uv.x(), t.uv.y()});
  }
  m.stats.observations += long(m.tracks.size());
  m.fs.continued = int(m.tracks.size()) - m.fs.detected;
  m.fs.ended.klt_lost = m.stats.ended.klt_lost - ended_before.klt_lost;
  m.fs.ended.forward_backward = m.stats.ended.forward_backward - ended_before.forward_backward;
  m.fs.ended.appearance = m.stats.ended.appearance - ended_before.appearance;
  m.fs.ended.verification = m.stats.ended.verification - ended_before.verification;
  m.fs.ended.border = m.stats.ended.border - ended_before.border;
  m.fs.ended.gap = m.stats.ended.gap - ended_before.gap;

  std::swap(m.prev_pyr, m.cur_pyr);
  std::swap(m.prev_f, m.cur_f);
  m.have_prev = true;
  m.prev_geom_valid = geom_now;
  if (geom_now) {
    m.prev_camera = *geometry->camera;
    m.prev_T_B_C = geometry->T_B_C;
  } else {
    m.prev_camera.reset();
  }
}

TrackingStats FeatureTracker::Finish() {
  Impl& m = *impl_;
  m.stats.ended.end_of_shot += int(m.tracks.size());
  for (const Track& t : m.tracks) m.EndTrack(t);
  m.tracks.clear();
  m.stats.tracks = m.next_id;
  m.stats.mean_track_length = m.next_id ? double(m.track_frames_sum) / double(m.next_id) : 0.0;
  m.stats.mean_prediction_error_px =
      m.prediction_error_n ? m.prediction_error_sum / double(m.prediction_error_n) : 0.0;
  m.stats.mean_features_per_frame =
      m.stats.frames ? double(m.stats.observations) / double(m.stats.frames) : 0.0;
  return m.stats;
}

}  // namespace pt::tracker
