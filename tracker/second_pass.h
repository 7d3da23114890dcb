// The second tracking pass after a first solve (issue 6): features that left
// the frame or were occluded and come back are re-found where the solved
// camera predicts them and keep their ids, so long shots close their own
// loops. Inputs: the shot (images/, lens files; never truth/), the first
// pass's tracks and a solve's output folder (camera.csv: T_W_C per solved
// frame; points.csv: point = track id; FORMATS.md "A solve's output folder").
//
// 1. Prediction. For every solved point p_W of a first-pass track and every
//    solved frame k where the track has no observation:
//      p_C = T_W_Ck^-1 p_W,  u_pred = camera_k.Project(p_C)
//    through frame k's exact non-central lens (ShotLens::CameraAtFrame), kept
//    when it lies inside the trackable area (TrackOptions::border_px +
//    template_half + 2 from the edge, outside the masks).
// 2. Search. The track's reference template (the (2h+1)^2 pixels around its
//    first observation in its first frame, the plate devignetted as the
//    tracker sees it) is aligned to frame k (template_align.h: affine warp
//    with gain and bias, inverse compositional Gauss-Newton) from u_pred and
//    the predicted warp A0: the template's neighbourhood as a plane through
//    the point, fronto-parallel in the reference camera r, carried to frame
//    k,
//      A0 e_j = (u_k(u_r + s e_j) - u_k(u_r - s e_j)) / (2 s),  s = h px,
//    u_k(x) the frame-k projection of the reference ray of x at the point's
//    depth z of C_r. Accepted when it converges with NCC >= min_ncc (corrected
//    for both frames' noise with TrackOptions::noise_corrected_ncc, as in the
//    first pass: noise_estimate.h), moves at
//    most max_offset_px from u_pred and ends outside the masks.
// 3. Merge. A first-pass track B whose observations coincide (within
//    merge_px) with the re-found observations of an older track A in at
//    least max(merge_min_frames, merge_fraction x B's frames) frames is A's
//    landmark seen again: the two are one group (union-find, transitive), and
//    the group keeps its oldest (smallest) id R. Per frame the group's
//    observation is R's own first-pass one, else R's re-found one, else a
//    member's first-pass one shifted by the member's offset from R (the two
//    templates' centres differ by a constant): a link X-Y of the group
//    measures X - Y as the median of X's re-found positions minus Y's
//    first-pass ones (or of Y's re-found minus X's, negated) over at least
//    3 frames; offsets add along the links from R (unshifted when no link
//    reaches the member). Members' own re-found observations are dropped.
// 4. Ambiguity. A re-found observation within merge_px of another group's
//    observation in the same frame is dropped (two ids on one spot).
// Output: tracks.csv rows, by frame then track; no point appears twice.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

#include "core/result.h"
#include "tracker/tracker.h"

namespace pt::tracker {

struct SecondPassOptions {
  double min_ncc = 0.85;       // template correlation to accept a re-found feature
  double max_offset_px = 2.0;  // |found - predicted| limit, pixels
  int max_iterations = 20;     // Gauss-Newton cap
  double merge_px = 1.0;       // coincidence of a first-pass track with a re-found one
  double merge_fraction = 0.5;
  int merge_min_frames = 3;

  bool Check(std::string* why = nullptr) const;
};

// A solve's output folder, as the second pass reads it.
struct SolvedScene {
  std::map<long long, Eigen::Isometry3d> T_W_C;  // frame -> camera pose (metres)
  std::map<long long, Eigen::Vector3d> points;   // track id -> p_W
};

// Reads SOLVE_DIR/camera.csv (frame,time_s,tx,ty,tz,qw,qx,qy,qz) and
// SOLVE_DIR/points.csv (point,x,y,z) with their readers (core/camera_csv.h:
// frames increasing, quaternions of unit norm within 1e-3;
// core/points_csv.h: no point twice). Errors name the file, line and column.
Result<SolvedScene> ReadSolvedScene(const std::string& solve_dir);
// The same from the two files by path (a set still under temporary names).
Result<SolvedScene> ReadSolvedScene(const std::string& camera_csv, const std::string& points_csv);

// A tracks.csv (frame,track,u,v; read by core/tracks_csv.h: a pair given
// twice is an error naming both lines) as the tracker's observations.
Result<std::vector<TrackObservation>> ReadTracksCsv(const std::string& path);

// First-pass track `merged` joined the older track `kept` (the group's root).
struct TrackMerge {
  long long kept = 0, merged = 0;
  // The link that reached `merged` from the root: frames where one's
  // re-found positions lie within merge_px of the other's first-pass ones,
  // and the median distance of their differences from the link's offset
  // (0: no link of 3 frames or more reached it).
  int coinciding_frames = 0;
  double spread_px = 0;
  // The shift applied to `merged`'s observations: kept - merged, summed
  // along the links from the root (0 when none reaches it).
  Eigen::Vector2d offset_px = Eigen::Vector2d::Zero();
};

struct SecondPassStats {
  int frames_searched = 0;
  long long tracks_with_points = 0;  // first-pass tracks with a solved point and a template
  long long candidates = 0;          // (track, frame) predictions inside the trackable area
  long long refound = 0;             // accepted by the search
  long long rejected_align = 0;      // did not converge / left the image
  long long rejected_ncc = 0;
  long long rejected_offset = 0;
  long long rejected_mask = 0;
  long long merged_tracks = 0;  // first-pass tracks joined to an older id
  long long refound_written = 0;  // re-found observations in the output
  long long ambiguous_dropped = 0;
  long long observations_in = 0, observations_out = 0;
  long long tracks_in = 0, tracks_out = 0;
  double median_refound_offset_px = 0;  // |found - predicted|
};

struct SecondPassResult {
  std::vector<TrackObservation> observations;  // by frame, then track
  std::vector<TrackObservation> refound;       // the re-found observations written
  std::vector<TrackMerge> merges;
  SecondPassStats stats;
  std::vector<std::string> warnings;
};

// Runs steps 1-4 on SHOT with the first pass's observations and a solve.
// track_options gives the masks, the template size, the border and
// devignetting (as the first pass used them). Progress: frames read of the
// two passes over the plate. Errors name the file.
Result<SecondPassResult> SecondPass(const std::string& shot_dir,
                                    const std::vector<TrackObservation>& first_pass,
                                    const SolvedScene& solve, const TrackOptions& track_options,
                                    const SecondPassOptions& options = SecondPassOptions(),
                                    const TrackProgressFn& progress = {});

// One line for a user: re-found observations, merged tracks, rejections.
std::string SecondPassSummary(const SecondPassStats& stats);

}  // namespace pt::tracker
