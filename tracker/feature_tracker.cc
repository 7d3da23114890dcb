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

// The live features' flow from the previous frame (AddFrame stage 3b):
// forward positions p1, backward positions pb and the status of each pass.
struct Flow {
  std::vector<cv::Point2f> p1, pb;
  std::vector<uint8_t> st1, st2;
};

// A live feature's fate in the reference refinement (AddFrame stage 3c).
enum Verdict : int {
  kKept = 0,
  kKltLost = 1,
  kForwardBackward = 2,
  kAppearance = 3,
  kBorder = 4,  // predicted or found outside the trackable area (or masked)
};

}  // namespace

// AddFrame runs the stages below in order (tracker.h's steps):
//   1 LoadFrame         the frame in the tracker's units, pyramid, noise
//   2 EndSegment        a new segment (a gap) ends every live track
//   3 TrackLive         the live features into this frame:
//     a PredictPositions  through the lens and the gyro rotation (step 1)
//     b FlowFeatures      KLT forward and back from the prediction (step 2)
//     c RefineFeatures    template alignment against the reference (step 3)
//     d ApplyVerdicts     ended tracks counted, survivors moved / re-keyed
//     e VerifyWithGyro    geometric verification (step 4)
//   4 DetectNew         new features in the under-filled cells (step 5)
//   5 Emit              the frame's observations and statistics
//   6 KeepAsPrevious    this frame becomes the previous one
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

  // This frame's noise variance (tracker units; 0 with noise_corrected_ncc off).
  double NoiseVar() const { return noise_sigma * noise_sigma; }

  // The appearance statistic (step 3): the correlation with the reference
  // corrected for the noise of both (noise_estimate.h); the bilinear
  // samples of this frame carry less noise than its pixels.
  double AppearanceNcc(const Track& tr, const AlignResult& a) const {
    if (!opt.noise_corrected_ncc) return a.ncc;
    const Eigen::Vector2d d = a.p - tr.tpl.f;
    const double c = BilinearNoiseFactor(d.x() - std::floor(d.x()), d.y() - std::floor(d.y()));
    return NoiseCorrectedNcc(a.ncc, a.template_var, tr.tpl_noise_var, a.sample_var,
                             c * NoiseVar());
  }

  // The detection grid: the cell of a pixel and a cell's rectangle.
  int CellOf(double x, double y) const {
    const int cx = std::clamp(int(x * opt.grid_cols / width), 0, opt.grid_cols - 1);
    const int cy = std::clamp(int(y * opt.grid_rows / height), 0, opt.grid_rows - 1);
    return cy * opt.grid_cols + cx;
  }
  cv::Rect CellRect(int c) const {
    const int cx = c % opt.grid_cols, cy = c / opt.grid_cols;
    const int x0 = cx * width / opt.grid_cols, x1 = (cx + 1) * width / opt.grid_cols;
    const int y0 = cy * height / opt.grid_rows, y1 = (cy + 1) * height / opt.grid_rows;
    return cv::Rect(x0, y0, x1 - x0, y1 - y0);
  }

  // Stage 1: the frame scaled to the tracker's 8-bit range (the scale fixed
  // at the first frame), its 8-bit copy and pyramid (cur_f, cur_u8,
  // cur_pyr) and its noise estimate. Returns cur_f as a plane.
  FloatPlane LoadFrame(const float* grey) {
    const cv::Mat in(height, width, CV_32F, const_cast<float*>(grey));
    if (scale == 0) {
      // 99th percentile of a subsample -> 220 of 255 (fixed for the shot, so
      // brightness constancy holds between frames).
      std::vector<float> s;
      for (int y = 0; y < height; y += 7) {
        for (int x = 0; x < width; x += 7) s.push_back(in.at<float>(y, x));
      }
      const size_t k = s.size() * 99 / 100;
      std::nth_element(s.begin(), s.begin() + long(k), s.end());
      scale = s[k] > 0 ? 220.0f / s[k] : 1.0f;
    }
    in.convertTo(cur_f, CV_32F, scale);
    cur_f.convertTo(cur_u8, CV_8U);  // buffers reused from frame to frame
    const cv::Size win(opt.klt_window, opt.klt_window);
    cv::buildOpticalFlowPyramid(cur_u8, cur_pyr, win, opt.klt_levels, true);
    const FloatPlane cur{width, height, reinterpret_cast<const float*>(cur_f.data)};
    noise_sigma = opt.noise_corrected_ncc ? EstimateNoiseSigma(cur) : 0.0;
    fs.noise_sigma = noise_sigma;
    return cur;
  }

  // Stage 2: at a new segment (or the first frame) every live track ends
  // (counted as a gap after the first frame).
  void EndSegment(bool new_segment) {
    if (!(new_segment || !have_prev)) return;
    if (have_prev) stats.ended.gap += int(tracks.size());
    for (const Track& t : tracks) EndTrack(t);
    tracks.clear();
  }

  // Stage 3a: each live feature's pixel in the previous frame (p0) and its
  // predicted pixel in this one (pred): through the lens and the gyro
  // rotation when `geometry` is given (and the projection succeeds), else
  // where it was.
  void PredictPositions(const FrameGeometry* geometry, std::vector<cv::Point2f>* p0,
                        std::vector<cv::Point2f>* pred) const {
    const size_t n = tracks.size();
    p0->assign(n, cv::Point2f());
    pred->assign(n, cv::Point2f());
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d& uv = tracks[i].uv;
      (*p0)[i] = cv::Point2f(float(uv.x()), float(uv.y()));
      Eigen::Vector2d pr = uv;
      if (geometry &&
          !Predict(*prev_camera, prev_T_B_C, *geometry->camera, geometry->T_B_C,
                   *geometry->R_Bprev_B, opt.prediction_depth_m, uv, &pr)) {
        pr = uv;
      }
      (*pred)[i] = cv::Point2f(float(pr.x()), float(pr.y()));
    }
  }

  // One KLT run of stage 3b: forward from `start`, then backward from the
  // forward result, started where the prediction's offset predicts it
  // (p1 - (start - from)), not at `from` itself (which would let the
  // backward pass agree trivially).
  void Klt(const std::vector<cv::Point2f>& from, const std::vector<cv::Point2f>& start,
           int window, int levels, Flow* f) const {
    const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
    const cv::Size w(window, window);
    std::vector<float> err;
    f->p1 = start;
    cv::calcOpticalFlowPyrLK(prev_pyr, cur_pyr, from, f->p1, f->st1, err, w, levels, crit,
                             cv::OPTFLOW_USE_INITIAL_FLOW);
    f->pb.resize(from.size());
    for (size_t i = 0; i < from.size(); ++i) f->pb[i] = f->p1[i] - (start[i] - from[i]);
    cv::calcOpticalFlowPyrLK(cur_pyr, prev_pyr, f->p1, f->pb, f->st2, err, w, levels, crit,
                             cv::OPTFLOW_USE_INITIAL_FLOW);
  }

  // Feature i found both ways, and back within fb_max_px of where it was.
  bool FbOk(const Flow& f, const std::vector<cv::Point2f>& p0, size_t i) const {
    return f.st1[i] && f.st2[i] &&
           std::hypot(double(f.pb[i].x - p0[i].x), double(f.pb[i].y - p0[i].y)) <= opt.fb_max_px;
  }

  // Stage 3b (step 2): KLT forward and back from the prediction; with the
  // gyro prediction the smaller window and pyramid (klt_*_predicted), and
  // those the small search lost, or whose backward track missed, again with
  // the full window and levels.
  Flow FlowFeatures(const std::vector<cv::Point2f>& p0, const std::vector<cv::Point2f>& pred,
                    bool predict) const {
    Flow f;
    const int win_fast = opt.klt_window_predicted, levels_fast = opt.klt_levels_predicted;
    const bool fast = predict && (win_fast != opt.klt_window || levels_fast != opt.klt_levels);
    Klt(p0, pred, fast ? win_fast : opt.klt_window, fast ? levels_fast : opt.klt_levels, &f);
    if (!fast) return f;
    std::vector<size_t> retry;
    for (size_t i = 0; i < p0.size(); ++i) {
      const bool leaves =  // ends anyway
          !Allowed(Eigen::Vector2d(pred[i].x, pred[i].y), tracks[i].tpl.half);
      if (!leaves && !FbOk(f, p0, i)) retry.push_back(i);
    }
    if (retry.empty()) return f;
    std::vector<cv::Point2f> q0(retry.size()), qs(retry.size());
    for (size_t j = 0; j < retry.size(); ++j) {
      q0[j] = p0[retry[j]];
      qs[j] = pred[retry[j]];
    }
    Flow q;
    Klt(q0, qs, opt.klt_window, opt.klt_levels, &q);
    for (size_t j = 0; j < retry.size(); ++j) {
      const size_t i = retry[j];
      f.p1[i] = q.p1[j];
      f.pb[i] = q.pb[j];
      f.st1[i] = q.st1[j];
      f.st2[i] = q.st2[j];
    }
    return f;
  }

  // Stage 3c (step 3): per feature, in parallel, its verdict: leaving the
  // trackable area (predicted or found there), lost by KLT, failing the
  // forward-backward check, or, after the alignment of its reference
  // template from the KLT position (*al), moved too far or unlike its
  // reference.
  void RefineFeatures(const std::vector<cv::Point2f>& p0, const std::vector<cv::Point2f>& pred,
                      const Flow& f, const FloatPlane& cur, std::vector<AlignResult>* al,
                      std::vector<Verdict>* verdict) const {
    const size_t n = tracks.size();
    al->assign(n, AlignResult());
    verdict->assign(n, kKept);
    cv::parallel_for_(cv::Range(0, int(n)), [&](const cv::Range& r) {
      for (int ii = r.start; ii < r.end; ++ii) {
        const size_t i = size_t(ii);
        // Predicted out of the trackable area: the feature left the frame.
        const Track& tr = tracks[i];
        if (!Allowed(Eigen::Vector2d(pred[i].x, pred[i].y), tr.tpl.half)) {
          (*verdict)[i] = kBorder;
          continue;
        }
        if (!f.st1[i] || !f.st2[i]) {
          (*verdict)[i] = kKltLost;
          continue;
        }
        if (!FbOk(f, p0, i)) {
          (*verdict)[i] = kForwardBackward;
          continue;
        }
        const Eigen::Vector2d klt(f.p1[i].x, f.p1[i].y);
        if (!Allowed(klt, tr.tpl.half)) {
          (*verdict)[i] = kBorder;
          continue;
        }
        AlignResult a = AlignTemplate(tr.tpl, cur, klt, 10, 5e-3, tr.A, opt.clip_templates);
        if (a.ok) a.ncc = AppearanceNcc(tr, a);
        if (!a.ok || (a.p - klt).norm() > opt.refine_max_px || a.ncc < opt.min_ncc) {
          (*verdict)[i] = kAppearance;
          continue;
        }
        if (!Allowed(a.p, tr.tpl.half)) {
          (*verdict)[i] = kBorder;
          continue;
        }
        (*al)[i] = a;
      }
    });
  }

  // Stage 3d: the prediction error of the kept features (the frame's mean
  // and the shot's sums); the others end, counted by their verdict; the
  // kept ones move to their refined position and warp, and take a fresh
  // reference template when their correlation fell below rekey_ncc.
  // Returns the kept features' previous pixels, in their new order.
  std::vector<Eigen::Vector2d> ApplyVerdicts(const std::vector<cv::Point2f>& pred,
                                             const std::vector<AlignResult>& al,
                                             const std::vector<Verdict>& verdict,
                                             const FloatPlane& cur) {
    const size_t n = tracks.size();
    double frame_pred_sum = 0;
    int frame_pred_n = 0;
    for (size_t i = 0; i < n; ++i) {
      if (verdict[i] != kKept) continue;
      frame_pred_sum += (al[i].p - Eigen::Vector2d(pred[i].x, pred[i].y)).norm();
      ++frame_pred_n;
    }
    prediction_error_sum += frame_pred_sum;
    prediction_error_n += frame_pred_n;
    fs.mean_prediction_error_px = frame_pred_n ? frame_pred_sum / frame_pred_n : 0.0;
    std::vector<Track> kept;
    std::vector<Eigen::Vector2d> prev_uv;
    kept.reserve(n);
    for (size_t i = 0; i < n; ++i) {
      Track& t = tracks[i];
      switch (verdict[i]) {
        case kKltLost:
          ++stats.ended.klt_lost;
          EndTrack(t);
          continue;
        case kForwardBackward:
          ++stats.ended.forward_backward;
          EndTrack(t);
          continue;
        case kAppearance:
          ++stats.ended.appearance;
          EndTrack(t);
          continue;
        case kBorder:
          ++stats.ended.border;
          EndTrack(t);
          continue;
        case kKept:
          break;
      }
      prev_uv.push_back(t.uv);
      t.uv = al[i].p;
      t.A = al[i].A;
      if (al[i].ncc < opt.rekey_ncc) {
        FeatureTemplate fresh;
        if (MakeTemplate(cur, t.uv, t.tpl.half, &fresh, opt.clip_templates) && fresh.h_ok) {
          t.tpl = std::move(fresh);
          t.tpl_noise_var = NoiseVar();
          t.A.setIdentity();
          ++stats.reanchors;
        }
      }
      kept.push_back(std::move(t));
    }
    tracks = std::move(kept);
    return prev_uv;
  }

  // Stage 3e (step 4): geometric verification with the gyro rotation
  // (epipolar.h); the outliers end. prev_uv: the features' pixels in the
  // previous frame.
  void VerifyWithGyro(long long frame, const FrameGeometry& geometry,
                      const std::vector<Eigen::Vector2d>& prev_uv) {
    const Eigen::Matrix3d R_C1_C2 =
        prev_T_B_C.linear().transpose() * (*geometry.R_Bprev_B) * geometry.T_B_C.linear();
    std::vector<Eigen::Vector3d> d1(tracks.size()), e(tracks.size());
    for (size_t i = 0; i < tracks.size(); ++i) {
      d1[i] = prev_camera->RayFromPixel(prev_uv[i]).direction_C;
      e[i] = R_C1_C2 * geometry.camera->RayFromPixel(tracks[i].uv).direction_C;
    }
    VerifyOptions vo;
    vo.max_residual_rad = opt.verify_px / geometry.camera->f_px();
    vo.loose_residual_rad = std::max(opt.verify_loose_rad, 3 * vo.max_residual_rad);
    vo.iterations = opt.ransac_iterations;
    vo.seed = unsigned(frame);
    const RotationVerification v = VerifyWithRotation(d1, e, vo);
    fs.verified = true;
    fs.translation_model = v.translation;
    fs.rotation_correction_rad = v.theta.norm();
    fs.verification_inliers = v.inliers;
    std::vector<Track> good;
    good.reserve(tracks.size());
    for (size_t i = 0; i < tracks.size(); ++i) {
      if (v.inlier[i]) {
        good.push_back(std::move(tracks[i]));
      } else {
        ++stats.ended.verification;
        EndTrack(tracks[i]);
      }
    }
    tracks = std::move(good);
  }

  // Stage 3: the live features into this frame (3a-3e). rot_known: this
  // frame's geometry, the previous frame's and the rotation between them
  // are known.
  void TrackLive(long long frame, const FrameGeometry* geometry, bool rot_known,
                 const FloatPlane& cur) {
    const bool predict = opt.gyro_prediction && rot_known;
    if (predict) stats.gyro_prediction_used = true;
    fs.tracked = int(tracks.size());
    fs.gyro_prediction = predict;
    std::vector<cv::Point2f> p0, pred;
    PredictPositions(predict ? geometry : nullptr, &p0, &pred);
    const Flow f = FlowFeatures(p0, pred, predict);
    std::vector<AlignResult> al;
    std::vector<Verdict> verdict;
    RefineFeatures(p0, pred, f, cur, &al, &verdict);
    const std::vector<Eigen::Vector2d> prev_uv = ApplyVerdicts(pred, al, verdict, cur);
    if (opt.verify && rot_known && tracks.size() >= 3) VerifyWithGyro(frame, *geometry, prev_uv);
  }

  // Stage 4a: detect_mask = where a new corner may be: the mask, inside the
  // margin of the smallest template, at least min_distance_px from a live
  // feature, not in a full cell (one holding `cap` live features). *count:
  // the live features per cell.
  void BuildDetectionMask(int cap, std::vector<int>* count) {
    cv::Mat& mask = detect_mask;
    if (Mask().empty()) {
      mask.create(height, width, CV_8U);
      mask = cv::Scalar(255);
    } else {
      Mask().copyTo(mask);
    }
    const int b = int(std::ceil(Margin(opt.template_half_min)));
    mask.rowRange(0, b) = 0;
    mask.rowRange(height - b, height) = 0;
    mask.colRange(0, b) = 0;
    mask.colRange(width - b, width) = 0;
    const int cells = opt.grid_cols * opt.grid_rows;
    count->assign(size_t(cells), 0);
    for (const Track& t : tracks) {
      ++(*count)[size_t(CellOf(t.uv.x(), t.uv.y()))];
      cv::circle(mask, cv::Point(int(std::lround(t.uv.x())), int(std::lround(t.uv.y()))),
                 int(opt.min_distance_px), cv::Scalar(0), cv::FILLED);
    }
    // Full cells take no new corners.
    for (int c = 0; c < cells; ++c) {
      if ((*count)[size_t(c)] < cap) continue;
      mask(CellRect(c)) = 0;
    }
  }

  // Stage 4b, fewer than half the target features live (the first frame, a
  // whip pan): corners over the whole frame, quality relative to its best
  // corner, whose response is kept (best_response). The cells' shares: a
  // cell with fewer corners than its share leaves the rest to the others --
  // the per-cell cap is the largest one (at least the equal share `cap`)
  // whose corners fit the features still wanted, no cap when all of them
  // fit -- so a plate with texture in a few cells is not held to the equal
  // share, while the grid still spreads the features where corners are
  // plentiful. Best first; *count gains the chosen ones.
  std::vector<cv::Point2f> CornersOverFrame(int cap, std::vector<int>* count) {
    const int cells = opt.grid_cols * opt.grid_rows;
    const int live = int(tracks.size());
    std::vector<cv::Point2f> corners, chosen;
    std::vector<float> quality;
    cv::goodFeaturesToTrack(cur_u8, corners, 4 * opt.target_features, opt.quality_level,
                            opt.min_distance_px, detect_mask, quality, 3, 3, false);
    if (!quality.empty()) best_response = *std::max_element(quality.begin(), quality.end());
    const int wanted = std::max(0, opt.target_features - live);
    std::vector<int> found(size_t(cells), 0);
    for (const auto& c : corners) ++found[size_t(CellOf(c.x, c.y))];
    auto taken = [&](int cell_cap) {
      long long sum = 0;
      for (int c = 0; c < cells; ++c) {
        sum += std::min(found[size_t(c)], std::max(0, cell_cap - (*count)[size_t(c)]));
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
      const int cell = CellOf(c.x, c.y);
      if ((*count)[size_t(cell)] >= cell_cap) continue;
      ++(*count)[size_t(cell)];
      chosen.push_back(c);
    }
    return chosen;
  }

  // Stage 4b otherwise: corners per under-filled cell (the corner response
  // computed only there), up to the cell's share `cap`, with the absolute
  // floor quality_level x best_response. *count gains the chosen ones.
  std::vector<cv::Point2f> CornersPerCell(int cap, std::vector<int>* count) const {
    const int cells = opt.grid_cols * opt.grid_rows;
    const float floor = float(opt.quality_level * best_response);
    std::vector<cv::Point2f> chosen;
    for (int c = 0; c < cells; ++c) {
      if ((*count)[size_t(c)] >= cap) continue;
      const cv::Rect roi = CellRect(c);
      if (cv::countNonZero(detect_mask(roi)) == 0) continue;
      std::vector<cv::Point2f> corners;
      std::vector<float> quality;
      cv::goodFeaturesToTrack(cur_u8(roi), corners, cap - (*count)[size_t(c)], opt.quality_level,
                              opt.min_distance_px, detect_mask(roi), quality, 3, 3, false);
      for (size_t k = 0; k < corners.size(); ++k) {
        if (quality[k] < floor) continue;
        chosen.push_back(corners[k] + cv::Point2f(float(roi.x), float(roi.y)));
        ++(*count)[size_t(c)];
      }
    }
    return chosen;
  }

  // Stage 4c: the chosen corners, sub-pixel refined, as new tracks with the
  // largest reference template that fits (optionally re-centred on the
  // template's minimum-variance point); fs.detected counts them.
  void StartTracks(std::vector<cv::Point2f> chosen, const FloatPlane& cur) {
    if (!chosen.empty()) {
      cv::cornerSubPix(cur_u8, chosen, cv::Size(3, 3), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.01));
    }
    const size_t before_detection = tracks.size();
    for (const auto& c : chosen) {
      Track t;
      t.uv = Eigen::Vector2d(c.x, c.y);
      // The largest template that fits here (down to template_half_min).
      const double edge = std::min(std::min(t.uv.x(), t.uv.y()),
                                   std::min(width - 1 - t.uv.x(), height - 1 - t.uv.y()));
      // Clipped templates: the full size, clipped to the image there.
      const int half = opt.clip_templates
                           ? opt.template_half
                           : std::min(opt.template_half, int(std::floor(edge)) - opt.border_px - 2);
      if ((!opt.clip_templates && half < opt.template_half_min) || !Allowed(t.uv, half) ||
          !MakeTemplate(cur, t.uv, half, &t.tpl, opt.clip_templates) || !t.tpl.h_ok) {
        continue;
      }
      if (opt.centre_min_variance) {
        CentreOnMinimumVariance(&t.tpl, opt.centre_max_shift_px, opt.centre_min_gain);
        t.uv = t.tpl.f;
        if (!t.tpl.h_ok || !Allowed(t.uv, half)) continue;
      }
      t.tpl_noise_var = NoiseVar();
      t.id = next_id++;
      tracks.push_back(std::move(t));
    }
    fs.detected = int(tracks.size() - before_detection);
  }

  // Stage 4 (step 5): new features when fewer than 95 % of target_features
  // are live, on every detect_every-th frame (or whenever none are): the
  // mask (4a), corners best first (4b: over the whole frame when fewer than
  // half the target are live or no full-frame detection ran yet, else per
  // under-filled cell), new tracks (4c).
  void DetectNew(const FloatPlane& cur) {
    const int live = int(tracks.size());
    const bool due = live < int(0.95 * opt.target_features) &&
                     ((frame_count - 1) % opt.detect_every == 0 || live == 0);
    if (!due) return;
    const int cells = opt.grid_cols * opt.grid_rows;
    const int cap = (opt.target_features + cells - 1) / cells;
    std::vector<int> count;
    BuildDetectionMask(cap, &count);
    StartTracks(best_response <= 0 || 2 * live < opt.target_features
                    ? CornersOverFrame(cap, &count)
                    : CornersPerCell(cap, &count),
                cur);
  }

  // Stage 5: the live features' observations in this frame (their lengths
  // grow by one) and the frame's statistics; ended_before: the shot's end
  // counts before this frame.
  void Emit(long long frame, const TrackEndCounts& ended_before,
            std::vector<TrackObservation>* out) {
    for (Track& t : tracks) {
      ++t.length;
      out->push_back({frame, t.id, t.uv.x(), t.uv.y()});
    }
    stats.observations += long(tracks.size());
    fs.continued = int(tracks.size()) - fs.detected;
    fs.ended.klt_lost = stats.ended.klt_lost - ended_before.klt_lost;
    fs.ended.forward_backward = stats.ended.forward_backward - ended_before.forward_backward;
    fs.ended.appearance = stats.ended.appearance - ended_before.appearance;
    fs.ended.verification = stats.ended.verification - ended_before.verification;
    fs.ended.border = stats.ended.border - ended_before.border;
    fs.ended.gap = stats.ended.gap - ended_before.gap;
  }

  // Stage 6: this frame's pyramid, image and geometry become the previous
  // frame's.
  void KeepAsPrevious(const FrameGeometry* geometry, bool geom_now) {
    std::swap(prev_pyr, cur_pyr);
    std::swap(prev_f, cur_f);
    have_prev = true;
    prev_geom_valid = geom_now;
    if (geom_now) {
      prev_camera = *geometry->camera;
      prev_T_B_C = geometry->T_B_C;
    } else {
      prev_camera.reset();
    }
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

// The stages of FeatureTracker::Impl, in order (listed above it).
void FeatureTracker::AddFrame(long long frame, const float* grey, const FrameGeometry* geometry,
                              bool new_segment, std::vector<TrackObservation>* out) {
  Impl& m = *impl_;
  ++m.stats.frames;
  const TrackEndCounts ended_before = m.stats.ended;
  m.fs = FrameTrackStats();
  m.fs.frame = frame;
  ++m.frame_count;
  const FloatPlane cur = m.LoadFrame(grey);
  m.EndSegment(new_segment);
  const bool geom_now = geometry && geometry->camera;
  const bool rot_known = geom_now && geometry->R_Bprev_B.has_value() && m.prev_geom_valid &&
                         !new_segment && m.have_prev;
  if (!m.tracks.empty()) m.TrackLive(frame, geometry, rot_known, cur);
  m.DetectNew(cur);
  m.Emit(frame, ended_before, out);
  m.KeepAsPrevious(geometry, geom_now);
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
