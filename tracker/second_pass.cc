// SecondPass, ReadSolvedScene, ReadTracksCsv (second_pass.h).
#include "tracker/second_pass.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <optional>
#include <set>
#include <unordered_map>

#include "core/camera_csv.h"
#include "core/points_csv.h"
#include "core/tracks_csv.h"
#include "lensmodel/shading.h"
#include "lensmodel/shot_lens.h"
#include "tracker/image_sequence.h"
#include "tracker/noise_estimate.h"
#include "tracker/plate.h"
#include "tracker/template_align.h"

namespace pt::tracker {

bool SecondPassOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(min_ncc > -1 && min_ncc <= 1)) return fail("second pass: min_ncc must be in (-1, 1]");
  if (!(max_offset_px > 0)) return fail("second pass: max_offset_px must be > 0");
  if (max_iterations < 1) return fail("second pass: max_iterations must be >= 1");
  if (!(merge_px > 0)) return fail("second pass: merge_px must be > 0");
  if (!(merge_fraction > 0 && merge_fraction <= 1)) {
    return fail("second pass: merge_fraction must be in (0, 1]");
  }
  if (merge_min_frames < 1) return fail("second pass: merge_min_frames must be >= 1");
  return true;
}

Result<std::vector<TrackObservation>> ReadTracksCsv(const std::string& path) {
  using R = Result<std::vector<TrackObservation>>;
  auto rows = pt::ReadTracksCsv(path);
  if (!rows.ok()) return R::Fail(rows.error());
  std::vector<TrackObservation> out;
  out.reserve(rows->size());
  for (const TrackRow& r : *rows) out.push_back({r.frame, r.track, r.uv.x(), r.uv.y()});
  return out;
}

Result<SolvedScene> ReadSolvedScene(const std::string& solve_dir) {
  namespace fs = std::filesystem;
  return ReadSolvedScene((fs::path(solve_dir) / "camera.csv").string(),
                         (fs::path(solve_dir) / "points.csv").string());
}

Result<SolvedScene> ReadSolvedScene(const std::string& camera_csv, const std::string& points_csv) {
  using R = Result<SolvedScene>;
  auto cameras = ReadCameraCsv(camera_csv);
  if (!cameras.ok()) return R::Fail(cameras.error());
  auto points = ReadPointsCsv(points_csv);
  if (!points.ok()) return R::Fail(points.error());
  SolvedScene s;
  for (const CameraRow& c : *cameras) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = c.q.toRotationMatrix();
    T.translation() = c.t;
    s.T_W_C.emplace(c.frame, T);
  }
  for (const PointRow& p : *points) s.points.emplace(p.point, p.p_W);
  return s;
}

namespace {

struct TrackInfo {
  std::map<long long, Eigen::Vector2d> obs;  // frame -> first-pass pixel
  bool has_point = false;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  bool has_template = false;
  FeatureTemplate tpl;
  double tpl_noise_var = 0;  // noise variance of the template's frame (plate units)
};
using TrackMap = std::map<long long, TrackInfo>;

// Frames of the shot and of the solve: the image of each frame, the lens of
// each solved frame with an image.
using ImageMap = std::map<long long, const SequenceFrame*>;
using CameraMap = std::map<long long, CookeCamera>;
using Refound = std::map<long long, std::map<long long, Eigen::Vector2d>>;  // track -> frame -> uv
using FrameObservations =  // frame -> (track, uv)
    std::map<long long, std::vector<std::pair<long long, Eigen::Vector2d>>>;
using Coincidences =  // (A, B) -> A's re-found uv - B's first-pass uv, per frame
    std::map<std::pair<long long, long long>, std::vector<Eigen::Vector2d>>;
using PairOffsets = std::map<std::pair<long long, long long>, Eigen::Vector2d>;  // (A, B): A - B
using Members = std::map<long long, std::vector<long long>>;  // group root -> ids, root first

struct Candidate {
  long long track = 0;
  Eigen::Vector2d uv_pred = Eigen::Vector2d::Zero();
  Eigen::Matrix2d A0 = Eigen::Matrix2d::Identity();
};

// A group's observation in a frame (step 3) and whether it was re-found.
struct Out {
  Eigen::Vector2d uv;
  bool is_refound;
};
using Composed = std::map<long long, std::map<long long, Out>>;  // root -> frame -> observation

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Union-find keeping the smallest id as the root.
struct Groups {
  std::map<long long, long long> parent;
  long long Find(long long x) {
    auto it = parent.find(x);
    if (it == parent.end()) return x;
    if (it->second == x) return x;
    const long long r = Find(it->second);
    parent[x] = r;
    return r;
  }
  void Unite(long long a, long long b) {
    a = Find(a);
    b = Find(b);
    if (a == b) return;
    if (b < a) std::swap(a, b);
    parent[a] = a;
    parent[b] = a;
  }
};

// Inside the trackable area of step 1 (border_px + template_half + 2 from
// the edge).
struct TrackableArea {
  double border;
  int width, height;
  bool operator()(const Eigen::Vector2d& uv) const {
    return uv.x() >= border && uv.y() >= border && uv.x() <= width - 1 - border &&
           uv.y() <= height - 1 - border;
  }
};

// Progress over the two passes over the plate: frames done of total.
struct Progress {
  const TrackProgressFn& fn;
  int total;
  int done = 0;
  void Step() {
    if (fn) fn(++done, total);
  }
};

// Stage 1: the first pass by track (a (track, frame) pair given twice is an
// error) with the solve's points; counts the input and warns of solved
// points without a track.
Result<TrackMap> GroupFirstPass(const std::vector<TrackObservation>& first_pass,
                                const SolvedScene& solve, SecondPassResult* result) {
  using R = Result<TrackMap>;
  SecondPassStats& st = result->stats;
  TrackMap tracks;
  for (const auto& o : first_pass) {
    if (!tracks[o.track].obs.emplace(o.frame, Eigen::Vector2d(o.u, o.v)).second) {
      return R::Fail("first-pass tracks: track " + std::to_string(o.track) +
                     " observed twice in frame " + std::to_string(o.frame));
    }
  }
  st.observations_in = (long long)first_pass.size();
  st.tracks_in = (long long)tracks.size();
  long long unknown_points = 0;
  for (const auto& [id, p] : solve.points) {
    auto it = tracks.find(id);
    if (it == tracks.end()) {
      ++unknown_points;
      continue;
    }
    it->second.has_point = true;
    it->second.p_W = p;
  }
  if (unknown_points > 0) {
    result->warnings.push_back(std::to_string(unknown_points) +
                               " solved point(s) have no first-pass track (ignored)");
  }
  return tracks;
}

// Stage 2: the lens of every solved frame that has an image.
Result<CameraMap> SolvedCameras(const ShotLens& lens, const SolvedScene& solve,
                                const ImageMap& image_of) {
  using R = Result<CameraMap>;
  CameraMap cameras;
  for (const auto& [frame, T] : solve.T_W_C) {
    if (!image_of.count(frame)) continue;
    auto cam = lens.CameraAtFrame(frame);
    if (!cam.ok()) return R::Fail(cam.error());
    cameras.emplace(frame, std::move(cam.value()));
  }
  return cameras;
}

// Stage 3 (first read of the plate): the reference template of every track
// with a solved point, in its first frame (if that frame has an image), and
// that frame's noise variance.
Status MakeReferenceTemplates(const ImageMap& image_of,
                              const std::map<long long, std::vector<long long>>& first_of,
                              const TrackOptions& topt, int width, int height,
                              PlateReader* plate, TrackMap* tracks, SecondPassStats* st,
                              Progress* progress, std::vector<float>* grey) {
  for (const auto& [frame, ids] : first_of) {
    const Status rs = plate->Read(*image_of.at(frame), grey);
    if (!rs.ok()) return rs;
    const FloatPlane im{width, height, grey->data()};
    const double sigma = topt.noise_corrected_ncc ? EstimateNoiseSigma(im) : 0.0;
    for (long long id : ids) {
      TrackInfo& t = tracks->at(id);
      t.has_template = MakeTemplate(im, t.obs.begin()->second, topt.template_half, &t.tpl) &&
                       t.tpl.h_ok;
      t.tpl_noise_var = sigma * sigma;
      if (t.has_template) ++st->tracks_with_points;
    }
    progress->Step();
  }
  return Status::Ok();
}

// Step 2's predicted warp of track t into frame k (camera cam, T_Ck_W): the
// reference neighbourhood (the template's half side s) as a plane at the
// point's depth in its first frame r, carried to k by central differences;
// the identity when the first frame was not solved, and when a ray or a
// projection fails.
Eigen::Matrix2d PredictedWarp(const TrackInfo& t, const CookeCamera& cam,
                              const Eigen::Isometry3d& T_Ck_W, const CameraMap& cameras,
                              const SolvedScene& solve, int template_half) {
  Eigen::Matrix2d A0 = Eigen::Matrix2d::Identity();
  const long long fr = t.obs.begin()->first;
  auto rc = cameras.find(fr);
  auto rp = solve.T_W_C.find(fr);
  if (rc == cameras.end() || rp == solve.T_W_C.end()) return A0;
  const Eigen::Isometry3d T_Ck_Cr = T_Ck_W * rp->second;
  const double z = (rp->second.inverse() * t.p_W).z();
  const double s = template_half;
  bool ok = z > 0;
  for (int j = 0; j < 2 && ok; ++j) {
    Eigen::Vector2d e = Eigen::Vector2d::Zero();
    e[j] = s;
    Eigen::Vector2d u2[2];
    for (int sgn = 0; sgn < 2 && ok; ++sgn) {
      const CameraRay ray = rc->second.RayFromPixel(t.obs.begin()->second + (sgn ? -e : e));
      ok = ray.direction_C.z() > 1e-6;
      if (!ok) break;
      const Eigen::Vector3d q =
          ray.origin_C + ((z - ray.origin_C.z()) / ray.direction_C.z()) * ray.direction_C;
      ok = cam.Project(T_Ck_Cr * q, &u2[sgn]);
    }
    if (ok) A0.col(j) = (u2[0] - u2[1]) / (2 * s);
  }
  if (!ok) A0.setIdentity();
  return A0;
}

// Stage 4a (step 1): the predictions in solved frame k: every track with a
// template and no first-pass observation in k whose point projects inside
// the trackable area and outside the static mask, with its predicted warp.
std::vector<Candidate> PredictCandidates(long long frame, const CookeCamera& cam,
                                         const TrackMap& tracks, const CameraMap& cameras,
                                         const SolvedScene& solve, const TrackOptions& topt,
                                         const TrackableArea& inside, const TrackMask& mask) {
  const Eigen::Isometry3d T_Ck_W = solve.T_W_C.at(frame).inverse();
  std::vector<Candidate> cands;
  for (const auto& [id, t] : tracks) {
    if (!t.has_template || t.obs.count(frame)) continue;
    Candidate c;
    c.track = id;
    if (!cam.Project(T_Ck_W * t.p_W, &c.uv_pred) || !inside(c.uv_pred)) continue;
    c.A0 = PredictedWarp(t, cam, T_Ck_W, cameras, solve, topt.template_half);
    if (mask.has_static() && mask.Masked(c.uv_pred.x(), c.uv_pred.y())) continue;
    cands.push_back(c);
  }
  return cands;
}

// Stage 4b (step 2): the search in frame k (its plate `im`, noise sigma
// `sigma`, its mask set): each candidate's template aligned from its
// prediction, accepted or counted by the reason it was rejected. Accepted
// positions go to *refound, their offsets from the prediction to *offsets.
void SearchFrame(long long frame, const std::vector<Candidate>& cands, const FloatPlane& im,
                 double sigma, const TrackMap& tracks, const TrackOptions& topt,
                 const SecondPassOptions& opt, const TrackableArea& inside,
                 const TrackMask& mask, SecondPassStats* st, Refound* refound,
                 std::vector<double>* offsets) {
  for (const Candidate& c : cands) {
    if (mask.Masked(c.uv_pred.x(), c.uv_pred.y())) continue;
    ++st->candidates;
    const TrackInfo& t = tracks.at(c.track);
    AlignResult a = AlignTemplate(t.tpl, im, c.uv_pred, opt.max_iterations, 1e-3, c.A0);
    if (!a.ok) {
      ++st->rejected_align;
      continue;
    }
    if (topt.noise_corrected_ncc) {
      const Eigen::Vector2d d = a.p - t.tpl.f;
      const double f = BilinearNoiseFactor(d.x() - std::floor(d.x()), d.y() - std::floor(d.y()));
      a.ncc = NoiseCorrectedNcc(a.ncc, a.template_var, t.tpl_noise_var, a.sample_var,
                                f * sigma * sigma);
    }
    if (a.ncc < opt.min_ncc) {
      ++st->rejected_ncc;
      continue;
    }
    const double off = (a.p - c.uv_pred).norm();
    if (!(off <= opt.max_offset_px)) {
      ++st->rejected_offset;
      continue;
    }
    if (!inside(a.p) || mask.Masked(a.p.x(), a.p.y())) {
      ++st->rejected_mask;
      continue;
    }
    ++st->refound;
    offsets->push_back(off);
    (*refound)[c.track][frame] = a.p;
  }
}

// Stage 5a (step 3): the (A, B) pairs where A's re-found observation lies
// within merge_px of first-pass track B's in the same frame, with the
// differences.
Coincidences FindCoincidences(const TrackMap& tracks, const Refound& refound, double merge_px) {
  FrameObservations by_frame;  // first pass
  for (const auto& [id, t] : tracks) {
    for (const auto& [f, uv] : t.obs) by_frame[f].push_back({id, uv});
  }
  Coincidences coincide;
  for (const auto& [a, frames] : refound) {
    for (const auto& [f, uv] : frames) {
      auto it = by_frame.find(f);
      if (it == by_frame.end()) continue;
      for (const auto& [b, uvb] : it->second) {
        if (b != a && (uvb - uv).norm() <= merge_px) coincide[{a, b}].push_back(uv - uvb);
      }
    }
  }
  return coincide;
}

// Stage 5b: the pairs that coincide in enough of B's frames are united;
// their offsets (A - B, the per-axis medians of the differences).
PairOffsets UniteCoinciding(const Coincidences& coincide, const TrackMap& tracks,
                            const SecondPassOptions& opt, Groups* groups) {
  PairOffsets pair_offset;
  for (const auto& [ab, d] : coincide) {
    const size_t b_frames = tracks.at(ab.second).obs.size();
    const double need = std::max(double(opt.merge_min_frames), opt.merge_fraction * double(b_frames));
    if (double(d.size()) < need) continue;
    groups->Unite(ab.first, ab.second);
    std::vector<double> dx, dy;
    for (const auto& v : d) {
      dx.push_back(v.x());
      dy.push_back(v.y());
    }
    pair_offset[ab] = Eigen::Vector2d(Median(dx), Median(dy));
  }
  return pair_offset;
}

// Stage 5c: each member's offset from its root's template centre (root -
// member), along the links of the group from the root: a link (X, Y)
// measures X - Y by X's re-found positions about Y's first-pass ones (or
// Y's about X's, negated); links shown by fewer than 3 frames are not used
// (the member is then unshifted). One TrackMerge per member goes to
// *merges. Returns member -> root - member.
std::map<long long, Eigen::Vector2d> MemberShifts(const Members& members,
                                                  const Coincidences& coincide,
                                                  const PairOffsets& pair_offset, Groups* groups,
                                                  std::vector<TrackMerge>* merges) {
  struct Link {
    long long other;
    Eigen::Vector2d d;  // this - other
    int frames;
    double spread;
  };
  std::map<long long, std::vector<Link>> links;
  for (const auto& [ab, d] : coincide) {
    auto po = pair_offset.find(ab);
    if (po == pair_offset.end() || d.size() < 3) continue;
    std::vector<double> dev;
    for (const auto& v : d) dev.push_back((v - po->second).norm());
    const double spread = Median(dev);
    links[ab.first].push_back({ab.second, po->second, int(d.size()), spread});
    links[ab.second].push_back({ab.first, -po->second, int(d.size()), spread});
  }
  std::map<long long, Eigen::Vector2d> shift_of;  // member -> root - member
  for (const auto& [root, ids] : members) {
    if (ids.size() < 2) continue;
    std::map<long long, Eigen::Vector2d> reached = {{root, Eigen::Vector2d::Zero()}};
    std::map<long long, const Link*> via;
    std::vector<long long> queue = {root};
    for (size_t qi = 0; qi < queue.size(); ++qi) {
      const long long x = queue[qi];
      for (const Link& l : links[x]) {
        if (reached.count(l.other) || groups->Find(l.other) != root) continue;
        // root - other = (root - x) + (x - other)
        reached[l.other] = reached[x] + l.d;
        via[l.other] = &l;
        queue.push_back(l.other);
      }
    }
    for (long long m : ids) {
      if (m == root) continue;
      TrackMerge x;
      x.kept = root;
      x.merged = m;
      auto r = reached.find(m);
      shift_of[m] = r != reached.end() ? r->second : Eigen::Vector2d::Zero();
      x.offset_px = shift_of[m];
      if (via.count(m)) {
        x.coinciding_frames = via[m]->frames;
        x.spread_px = via[m]->spread;
      }
      merges->push_back(x);
    }
  }
  return shift_of;
}

// Stage 6 (step 3): per group and frame one observation: the root's own
// first-pass one, else its re-found one, else a member's first-pass one
// shifted by the member's offset.
Composed Compose(const Members& members, const TrackMap& tracks, const Refound& refound,
                 const std::map<long long, Eigen::Vector2d>& shift_of) {
  Composed out;
  for (const auto& [root, ids] : members) {
    auto& o = out[root];
    for (const auto& [f, uv] : tracks.at(root).obs) o[f] = {uv, false};
    auto rf = refound.find(root);
    if (rf != refound.end()) {
      for (const auto& [f, uv] : rf->second) o.emplace(f, Out{uv, true});
    }
    for (long long m : ids) {
      if (m == root) continue;
      const Eigen::Vector2d shift = shift_of.at(m);
      for (const auto& [f, uv] : tracks.at(m).obs) o.emplace(f, Out{uv + shift, false});
    }
  }
  return out;
}

// Stage 7 (step 4): the (root, frame) of every re-found observation within
// merge_px of another group's observation in the same frame.
std::set<std::pair<long long, long long>> AmbiguousObservations(const Composed& out,
                                                                double merge_px) {
  FrameObservations final_by_frame;
  for (const auto& [root, frames] : out) {
    for (const auto& [f, ob] : frames) final_by_frame[f].push_back({root, ob.uv});
  }
  std::set<std::pair<long long, long long>> drop;  // (root, frame)
  for (const auto& [f, list] : final_by_frame) {
    for (const auto& [root, uv] : list) {
      if (!out.at(root).at(f).is_refound) continue;
      for (const auto& [other, uvo] : list) {
        if (other != root && (uvo - uv).norm() <= merge_px) {
          drop.insert({root, f});
          break;
        }
      }
    }
  }
  return drop;
}

// Stage 8: the output rows (by frame, then track) without the dropped
// ones, the re-found rows written, and the output counts.
void WriteRows(const Composed& out, const std::set<std::pair<long long, long long>>& drop,
               SecondPassResult* result) {
  SecondPassStats& st = result->stats;
  std::map<long long, std::vector<TrackObservation>> rows;  // frame -> rows
  std::set<long long> out_tracks;
  for (const auto& [root, frames] : out) {
    for (const auto& [f, ob] : frames) {
      if (drop.count({root, f})) continue;
      const TrackObservation row{f, root, ob.uv.x(), ob.uv.y()};
      rows[f].push_back(row);
      out_tracks.insert(root);
      if (ob.is_refound) result->refound.push_back(row);
    }
  }
  for (auto& [f, r] : rows) {
    std::sort(r.begin(), r.end(), [](const TrackObservation& a, const TrackObservation& b) {
      return a.track < b.track;
    });
    result->observations.insert(result->observations.end(), r.begin(), r.end());
  }
  st.refound_written = (long long)result->refound.size();
  st.observations_out = (long long)result->observations.size();
  st.tracks_out = (long long)out_tracks.size();
}

}  // namespace

// The stages above, in order (second_pass.h's steps): 1 the first pass by
// track, 2 the solved frames' lenses, 3 the reference templates (first read
// of the plate), 4 per solved frame the predictions and the search (second
// read), 5 the merges, 6 one observation per group and frame, 7 the
// ambiguous ones dropped, 8 the rows.
Result<SecondPassResult> SecondPass(const std::string& shot_dir,
                                    const std::vector<TrackObservation>& first_pass,
                                    const SolvedScene& solve, const TrackOptions& topt,
                                    const SecondPassOptions& opt,
                                    const TrackProgressFn& progress) {
  using R = Result<SecondPassResult>;
  std::string why;
  if (!topt.Check(&why)) return R::Fail("track options: " + why);
  if (!opt.Check(&why)) return R::Fail(why);
  auto seq = ListShotImages(shot_dir);
  if (!seq.ok()) return R::Fail(seq.error());
  auto lens = ShotLens::Load(shot_dir);
  if (!lens.ok()) return R::Fail(lens.error());
  const ShotManifest& man = lens->manifest();
  SecondPassResult result;
  SecondPassStats& st = result.stats;
  PlateReader plate(shot_dir, &lens.value(), PlateShading(shot_dir, topt, &result.warnings),
                    topt.threads);
  auto mask = TrackMask::Make(topt, man.width, man.height);
  if (!mask.ok()) return R::Fail(mask.error());
  const TrackableArea inside{double(topt.border_px + topt.template_half + 2), man.width,
                             man.height};

  auto grouped = GroupFirstPass(first_pass, solve, &result);
  if (!grouped.ok()) return R::Fail(grouped.error());
  TrackMap& tracks = grouped.value();

  ImageMap image_of;
  for (const auto& sf : seq->frames) image_of[sf.frame] = &sf;
  auto solved_cameras = SolvedCameras(lens.value(), solve, image_of);
  if (!solved_cameras.ok()) return R::Fail(solved_cameras.error());
  const CameraMap& cameras = solved_cameras.value();

  std::map<long long, std::vector<long long>> first_of;  // frame -> tracks starting there
  for (const auto& [id, t] : tracks) {
    if (t.has_point && image_of.count(t.obs.begin()->first)) {
      first_of[t.obs.begin()->first].push_back(id);
    }
  }
  std::vector<float> grey;
  Progress prog{progress, int(first_of.size() + cameras.size())};
  const Status ts = MakeReferenceTemplates(image_of, first_of, topt, man.width, man.height,
                                           &plate, &tracks, &st, &prog, &grey);
  if (!ts.ok()) return R::Fail(ts.error());

  Refound refound;
  std::vector<double> offsets;
  for (const auto& [frame, cam] : cameras) {
    const std::vector<Candidate> cands =
        PredictCandidates(frame, cam, tracks, cameras, solve, topt, inside, *mask);
    if (cands.empty()) {
      prog.Step();
      continue;
    }
    const Status rs = plate.Read(*image_of.at(frame), &grey);
    if (!rs.ok()) return R::Fail(rs.error());
    const Status ms = mask->SetFrame(frame);
    if (!ms.ok()) return R::Fail(ms.error());
    ++st.frames_searched;
    const FloatPlane im{man.width, man.height, grey.data()};
    // The correlation corrected for the noise of both frames, as in the
    // first pass (TrackOptions::noise_corrected_ncc, noise_estimate.h).
    const double sigma = topt.noise_corrected_ncc ? EstimateNoiseSigma(im) : 0.0;
    SearchFrame(frame, cands, im, sigma, tracks, topt, opt, inside, *mask, &st, &refound,
                &offsets);
    prog.Step();
  }
  st.median_refound_offset_px = Median(offsets);

  const Coincidences coincide = FindCoincidences(tracks, refound, opt.merge_px);
  Groups groups;
  const PairOffsets pair_offset = UniteCoinciding(coincide, tracks, opt, &groups);
  Members members;
  for (const auto& [id, t] : tracks) members[groups.Find(id)].push_back(id);
  for (const auto& [root, ids] : members) st.merged_tracks += (long long)ids.size() - 1;
  const std::map<long long, Eigen::Vector2d> shift_of =
      MemberShifts(members, coincide, pair_offset, &groups, &result.merges);

  const Composed out = Compose(members, tracks, refound, shift_of);
  const std::set<std::pair<long long, long long>> drop =
      AmbiguousObservations(out, opt.merge_px);
  st.ambiguous_dropped = (long long)drop.size();
  WriteRows(out, drop, &result);
  return result;
}

std::string SecondPassSummary(const SecondPassStats& s) {
  char buf[640];
  std::snprintf(buf, sizeof buf,
                "%lld observations re-found (%lld written; median %.3f px from the solved "
                "camera's prediction) of %lld predictions in %d frames for %lld tracks with a "
                "solved point; rejected: alignment %lld, correlation %lld, offset %lld, mask %lld; "
                "%lld tracks merged into older ids, %lld ambiguous dropped; %lld -> %lld tracks, "
                "%lld -> %lld observations",
                s.refound, s.refound_written, s.median_refound_offset_px, s.candidates,
                s.frames_searched, s.tracks_with_points, s.rejected_align, s.rejected_ncc,
                s.rejected_offset, s.rejected_mask, s.merged_tracks, s.ambiguous_dropped,
                s.tracks_in, s.tracks_out, s.observations_in, s.observations_out);
  return buf;
}

}  // namespace pt::tracker
