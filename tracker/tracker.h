// Feature tracking on the plate: images/ -> tracks.csv (docs/tracker.md).
//
// Per frame k (grey, vignetting divided out with the shading model at the
// frame's T-stop, lensmodel/frame_vignetting.h):
//  1. Prediction. With gyro prediction, each live feature's pixel u_{k-1} is
//     carried to frame k through the exact non-central lens: ray (o, d) =
//     camera_{k-1}.RayFromPixel(u_{k-1}); point p = o + (Z / d_z) d at the
//     assumed depth Z (prediction_depth_m, along C z); p_B = T_B_C{k-1} p;
//     rotated by the preintegrated gyro rotation dR = R_B{k-1}_B{k} (zero
//     bias, imu/preintegration.h PreintegrateTwoClock between the frame
//     times t = FrameTimeNs + td): p_B' = dR^T p_B; p_C{k} = T_B_C{k}^-1 p_B';
//     u_pred = camera_k.Project(p_C{k}). Without it u_pred = u_{k-1}.
//  2. Pyramidal KLT (OpenCV calcOpticalFlowPyrLK, OPTFLOW_USE_INITIAL_FLOW
//     from u_pred) from frame k-1 to k, and back from k to k-1: a feature
//     whose backward track misses u_{k-1} by more than fb_max_px ends. With
//     the gyro prediction the first search uses klt_window_predicted /
//     klt_levels_predicted; features it loses (or whose backward track
//     misses) are searched again with klt_window / klt_levels.
//  3. Reference refinement (no drift): the feature's REFERENCE template (the
//     (2h+1)^2 pixels around it in the frame where it was detected, offsets
//     d_i from the feature) is aligned to frame k by an affine warp about the
//     feature with gain/bias (a, b), inverse compositional Gauss-Newton
//     (template_align.h):
//        min sum_i (I_k(t + A d_i) - (a T_i + b))^2   (bilinear I_k)
//     from t = the KLT result and A = the track's warp in frame k-1; t is the
//     feature's position in frame k. Its zero-mean normalised correlation
//     with the warped template, corrected for the noise of the template's
//     frame and of frame k (noise_estimate.h: sigma estimated per frame from
//     the frame; ncc / sqrt(rel_T rel_I), rel = 1 - sigma^2 / patch
//     variance), below rekey_ncc re-takes the template in frame
//     k at t (a re-anchor, counted; off by default: rekey_ncc = min_ncc);
//     below min_ncc, or a refinement that moves more than refine_max_px from
//     the KLT result, ends the feature.
//  4. Geometric verification (with the camera geometry): rays d1 =
//     camera_{k-1} ray of u_{k-1}, d2 = camera_k ray of u_k, rotated into
//     C{k-1}: e = R_C{k-1}_C{k} d2. With the rotation known, an inlier's e
//     lies in the epipolar plane of d1 and the translation direction t:
//        residual = |(d1 x t) . e| / |d1 x t|   (radians; x f_px -> pixels)
//     t from 2-point RANSAC (t = (d1a x ea) x (d1b x eb)); residual >
//     verify_px ends the feature (counted as a verification outlier).
//     Zero parallax (pure rotation) gives residual <= angle(d1, e), so
//     features of a nodal pan pass when the rotation predicts them.
//  5. Detection in the cells of a grid_cols x grid_rows grid that hold fewer
//     than their share of target_features (cv::goodFeaturesToTrack with a
//     mask of free space: over the whole frame when fewer than half the
//     target live, else per open cell with the absolute response floor of
//     the last full-frame detection; then cv::cornerSubPix), away from live
//     features, the border and the user mask; in a full-frame detection the
//     shares a cell cannot fill go to the others (the largest per-cell cap
//     whose corners fit the features wanted). The reference template is
//     (2 template_half + 1)^2 pixels, smaller near the edge (down to
//     template_half_min), and its feature point -- the tracked point -- moves
//     to the patch's minimum-variance point (template_align.h
//     CentreOnMinimumVariance). New ids count up from 0 and are never reused.
// TrackShot leaves out tracks shorter than min_track_length.
// A gap in the frame numbers (a missing image) ends every track.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/result.h"
#include "lensmodel/camera.h"

namespace pt::tracker {

// Rectangle of pixels not to track: x0 <= u < x1, y0 <= v < y1.
struct MaskRect {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

struct TrackOptions {
  int target_features = 600;          // live features wanted per frame (1920x1080)
  int grid_cols = 16, grid_rows = 9;  // detection buckets
  double min_distance_px = 12;        // between features
  double quality_level = 0.01;        // goodFeaturesToTrack, relative to the best corner
  int detect_every = 1;               // look for new features every N frames (when below target)
  int klt_window = 21;                // KLT window side, pixels
  int klt_levels = 3;                 // pyramid levels above the base
  double fb_max_px = 0.5;             // forward-backward disagreement limit
  // Reference template (2h+1)^2 pixels; near the image edge a feature's
  // template is as large as fits there, down to template_half_min (the
  // detection margin: border_px + template_half_min + 2).
  int template_half = 10;
  int template_half_min = 7;
  // Near the edge the template is clipped to the image instead of shrunk
  // (template_align.h: the pixels outside left out of the alignment's sums):
  // a feature is then detected and followed up to border_px + 1 px from the
  // edge (template_half_min unused), as stock KLT follows its corners.
  bool clip_templates = false;
  // Each new template's feature point moves (by at most centre_max_shift_px
  // per axis) to the point of its patch whose aligned position varies least
  // under noise, when that divides the predicted variance by at least
  // centre_min_gain (template_align.h CentreOnMinimumVariance): the noise of
  // the affine part then does not move the tracked point. false: the
  // detected corner is tracked.
  bool centre_min_variance = true;
  double centre_max_shift_px = 3.0;
  double centre_min_gain = 1.2;
  double refine_max_px = 2.0;
  // Reference template: a feature ends when its correlation with the
  // (affinely warped) reference falls below min_ncc; below rekey_ncc (>=
  // min_ncc) the template is re-taken in the current frame (a re-anchor).
  // Default: no re-anchoring (equal): the affine warp follows the patch, and
  // a re-take would let a corner that slides (a near edge over a far one)
  // adopt its slid appearance and live on.
  double min_ncc = 0.85, rekey_ncc = 0.85;
  // The correlation compared with min_ncc / rekey_ncc is corrected for the
  // sensor noise of the template and the frame (noise_estimate.h: each
  // frame's noise sigma estimated from the frame itself, Spearman's
  // correction for attenuation), so a weak texture on a real sensor is not
  // ended by its noise alone while a patch that changes (slides, is
  // occluded) still is. false: the measured correlation.
  bool noise_corrected_ncc = true;
  int border_px = 8;  // features closer to the edge end
  bool gyro_prediction = true;
  double prediction_depth_m = 10.0;
  double td_s = 0.0;               // frame time = poll time + td (lens clock)
  bool verify = true;              // geometric verification (needs the IMU)
  double verify_px = 1.0;          // final inlier threshold (pixels at f_px)
  double verify_loose_rad = 0.01;  // gyro rotation error allowed before refinement
  int ransac_iterations = 100;
  bool devignette = true;
  // Do-not-track regions: an image of the frame size (non-zero = masked) and
  // rectangles.
  std::string mask_image;
  std::vector<MaskRect> mask_rects;
  // Per-frame masks (moving actors): a printf pattern with one integer
  // conversion replaced by the video frame number, e.g. "mask.%04d.png"
  // (tracker/plate.h); every tracked frame needs its mask file. A track
  // whose position falls inside its frame's mask ends there (no observation
  // inside the mask is written, nothing after it under that id).
  std::string mask_sequence;
  int threads = 2;
  // TrackShot leaves out tracks with fewer observations: a single
  // observation carries nothing for the solve, and a two-frame track's point
  // fits any pair that moves along its epipolar line, so neither the
  // verification nor the solve can tell its outliers.
  int min_track_length = 3;
  // KLT in a frame with the gyro prediction (it starts close): this window
  // and these levels first; a feature that search loses, or whose backward
  // track misses, is tracked again with klt_window and klt_levels. Equal to
  // those: one search as without the prediction.
  int klt_window_predicted = 15;
  int klt_levels_predicted = 2;

  bool Check(std::string* why = nullptr) const;
};

// One tracks.csv row (FORMATS.md): the measured (distorted) pixel.
struct TrackObservation {
  long long frame = 0;
  long long track = 0;
  double u = 0, v = 0;
};

// Why tracks ended (counts).
struct TrackEndCounts {
  int klt_lost = 0;  // KLT did not converge / left the image
  int forward_backward = 0;
  int appearance = 0;    // template correlation below min_ncc or refinement jumped
  int verification = 0;  // geometric verification outliers
  int border = 0;        // reached the border or the mask
  int gap = 0;           // ended by a gap in the sequence
  int end_of_shot = 0;   // alive at the last frame
};

struct TrackingStats {
  int frames = 0;
  long long observations = 0;
  long long tracks = 0;
  double mean_track_length = 0;  // frames per track
  int max_track_length = 0;
  double mean_features_per_frame = 0;
  long long reanchors = 0;  // template re-takes (rekey_ncc)
  // Mean distance of a continued feature's final position from where its
  // KLT search started (the gyro/lens prediction, or the previous position
  // without it), pixels.
  double mean_prediction_error_px = 0;
  TrackEndCounts ended;
  bool gyro_prediction_used = false;
  // Tracks (and their observations) left out by TrackShot for being shorter
  // than min_track_length; the figures above count the tracks written.
  long long short_tracks_dropped = 0;
  long long short_observations_dropped = 0;
  // Per-frame masks: tracks ended by entering their frame's mask, and the
  // observations dropped from there on.
  long long mask_observations_dropped = 0;
  long long mask_cuts = 0;
};

// One frame's tracking (TrackingResult::frames; `pupiltrack track
// --frame-stats`).
struct FrameTrackStats {
  long long frame = 0;
  int tracked = 0;  // live features carried in from the previous frame
  int continued = 0;  // of those, still alive in this frame
  TrackEndCounts ended;  // ended in this frame (end_of_shot unused)
  int detected = 0;       // new features
  bool gyro_prediction = false;
  double mean_prediction_error_px = 0;  // of the continued features (TrackingStats)
  // Geometric verification: whether it ran, the model that won (a
  // translation direction, or pure rotation), the rotation correction it
  // applied to the gyro rotation (rad) and its inliers.
  bool verified = false;
  bool translation_model = false;
  double rotation_correction_rad = 0;
  int verification_inliers = 0;
  // The frame's noise sigma estimate (grey levels of the tracker's 8-bit
  // scale; 0 with noise_corrected_ncc off).
  double noise_sigma = 0;
};

struct TrackingResult {
  std::vector<TrackObservation> observations;  // by frame, then track
  TrackingStats stats;
  std::vector<FrameTrackStats> frames;  // one per tracked frame
  std::vector<std::string> warnings;  // gaps, frames without images, IMU problems
};

// Progress: frames done of total.
using TrackProgressFn = std::function<void(int done, int total)>;

// Tracks SHOT/images/ (reads shot.json, frames.csv, lens_distortion.bin,
// lens_shading.bin, kdi.bin, lens_k61.bin; never truth/). Without kdi.bin (or
// when it does not decode) gyro prediction and verification are off, with a
// warning. Errors name the file.
Result<TrackingResult> TrackShot(const std::string& shot_dir, const TrackOptions& options,
                                 const TrackProgressFn& progress = {});

// Writes tracks.csv (frame,track,u,v; 4 decimals). Errors name the file.
Status WriteTracksCsv(const std::string& path, const std::vector<TrackObservation>& observations);

// Reads a --mask FILE: an image (.png / .exr: non-zero = do not track) goes
// to options->mask_image; a text file of rectangles, one "x0,y0,x1,y1" per
// line (pixels; '#' comments) to mask_rects; a per-frame image pattern (one
// %d / %0Nd conversion, e.g. "mask.%04d.png") to mask_sequence (its files
// are read per frame by TrackShot). Errors name the file and line.
Status ReadMaskFile(const std::string& path, TrackOptions* options);

// The geometry of one frame for prediction and verification.
struct FrameGeometry {
  const CookeCamera* camera = nullptr;  // this frame's lens
  Eigen::Isometry3d T_B_C = Eigen::Isometry3d::Identity();
  // Rotation of the body from the previous frame to this one, R_B{k-1}_B{k};
  // absent: unknown (first frame, no IMU).
  std::optional<Eigen::Matrix3d> R_Bprev_B;
};

// The frame-by-frame engine (TrackShot drives it; benchmarks and tests may
// feed it frames in memory). Not thread-safe.
class FeatureTracker {
 public:
  // Throws std::invalid_argument on invalid options or size.
  FeatureTracker(int width, int height, const TrackOptions& options);
  ~FeatureTracker();
  FeatureTracker(const FeatureTracker&) = delete;
  FeatureTracker& operator=(const FeatureTracker&) = delete;

  // Tracks into the next frame: grey row-major, any scale (it is mapped to
  // 8 bits with a gain fixed at the first frame). geometry may be null (no
  // prediction, no verification). new_segment = true ends every track first
  // (a gap). Appends the frame's observations.
  void AddFrame(long long frame, const float* grey, const FrameGeometry* geometry, bool new_segment,
                std::vector<TrackObservation>* out);
  // Ends every live track (end of shot); fills the statistics.
  TrackingStats Finish();
  int live_features() const;
  // The statistics of the last AddFrame.
  const FrameTrackStats& last_frame_stats() const;
  // Restricts tracking to pixels with allowed[y * width + x] != 0 (a mask
  // image: masked = 0), combined with TrackOptions::mask_rects.
  void SetAllowedMask(const std::vector<uint8_t>& allowed);
  // This frame's own mask (a per-frame mask sequence: moving actors), for
  // the following AddFrame calls until replaced: allowed[y * width + x] != 0,
  // combined with the static mask. Live features inside it end ("border"),
  // detection avoids it. Empty: none.
  void SetFrameMask(const std::vector<uint8_t>& allowed);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pt::tracker
