#include "solver/segments.h"

#include <algorithm>
#include <numeric>

#include "solver/state.h"

namespace pt {

namespace {

int Find(std::vector<int>& parent, int a) {
  while (parent[a] != a) {
    parent[a] = parent[parent[a]];
    a = parent[a];
  }
  return a;
}

}  // namespace

std::vector<VisionSegment> VisionSegments(const SolverInput& in,
                                          const VisionSegmentOptions& options) {
  const int nf = int(in.frames.size());
  std::vector<std::vector<int>> tracks_of(nf);
  for (const Observation& o : in.observations) tracks_of[o.frame_index].push_back(o.landmark_index);
  for (auto& t : tracks_of) {
    std::sort(t.begin(), t.end());
    t.erase(std::unique(t.begin(), t.end()), t.end());
  }
  std::vector<int> solvable;
  for (int k = 0; k < nf; ++k) {
    if (int(tracks_of[k].size()) >= options.min_frame_observations) solvable.push_back(k);
  }
  auto whole = [&]() {
    VisionSegment s;
    s.frames.resize(size_t(nf));
    std::iota(s.frames.begin(), s.frames.end(), 0);
    s.label = "whole";
    return std::vector<VisionSegment>{s};
  };
  if (solvable.empty()) return whole();
  const int ns = int(solvable.size());
  std::vector<int> parent(static_cast<size_t>(ns));
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<int> common;
  for (int a = 0; a < ns; ++a) {
    for (int b = a + 1; b < ns && b <= a + options.link_window; ++b) {
      const auto& ta = tracks_of[size_t(solvable[size_t(a)])];
      const auto& tb = tracks_of[size_t(solvable[size_t(b)])];
      common.clear();
      std::set_intersection(ta.begin(), ta.end(), tb.begin(), tb.end(), std::back_inserter(common));
      if (int(common.size()) >= options.min_common_tracks) {
        parent[size_t(Find(parent, a))] = Find(parent, b);
      }
    }
  }
  // Parts in frame order (by their first solvable frame).
  std::vector<int> first(size_t(ns), -1), last(size_t(ns), -1), count(size_t(ns), 0);
  for (int a = 0; a < ns; ++a) {
    const int r = Find(parent, a);
    if (first[size_t(r)] < 0) first[size_t(r)] = solvable[size_t(a)];
    last[size_t(r)] = solvable[size_t(a)];
    ++count[size_t(r)];
  }
  std::vector<std::pair<int, int>> ranges;
  for (int r = 0; r < ns; ++r) {
    if (first[size_t(r)] >= 0 && count[size_t(r)] >= options.min_segment_frames) {
      ranges.push_back({first[size_t(r)], last[size_t(r)]});
    }
  }
  std::sort(ranges.begin(), ranges.end());
  // Parts that interleave (a track-sharing window spans another part) are
  // one range: merge overlapping ranges, so that segments stay disjoint.
  std::vector<std::pair<int, int>> merged;
  for (const auto& r : ranges) {
    if (!merged.empty() && r.first <= merged.back().second) {
      merged.back().second = std::max(merged.back().second, r.second);
    } else {
      merged.push_back(r);
    }
  }
  if (merged.size() <= 1) return whole();
  std::vector<VisionSegment> out;
  for (size_t n = 0; n < merged.size(); ++n) {
    VisionSegment s;
    for (int k = merged[n].first; k <= merged[n].second; ++k) s.frames.push_back(k);
    s.label = "segment_" + std::to_string(n + 1) + "_frames_" +
              std::to_string(in.frames[size_t(merged[n].first)].frame) + "-" +
              std::to_string(in.frames[size_t(merged[n].second)].frame);
    out.push_back(std::move(s));
  }
  return out;
}

SolveResult ExpandToShot(const SolverInput& in, const std::vector<int>& frames,
                         const SolveResult& sub, const std::vector<std::string>& outside_note) {
  const size_t nf = in.frames.size();
  SolveResult r = sub;
  SolveState& s = r.state;
  const SolveState& t = sub.state;
  s.T_W_B.assign(nf, {0, 0, 0, 1, 0, 0, 0});
  s.v_W.assign(nf, {});
  s.bias.assign(nf, {});
  s.frame_valid.assign(nf, false);
  s.window_rejected.clear();
  if (!t.window_rejected.empty()) s.window_rejected.assign(nf > 0 ? nf - 1 : 0, false);
  r.frames.assign(nf, {});
  for (size_t k = 0; k < nf; ++k) {
    r.frames[k].frame = in.frames[k].frame;
    r.frames[k].note = k < outside_note.size() && !outside_note[k].empty()
                           ? outside_note[k]
                           : "not in this solve's segment";
  }
  std::vector<int> map(nf, -1);
  for (size_t n = 0; n < frames.size(); ++n) {
    const size_t k = size_t(frames[n]);
    map[k] = int(n);
    s.T_W_B[k] = t.T_W_B[n];
    s.v_W[k] = t.v_W[n];
    s.bias[k] = t.bias[n];
    s.frame_valid[k] = t.frame_valid[n];
    r.frames[k] = sub.frames[n];
    if (!t.window_rejected.empty() && n + 1 < frames.size() && size_t(frames[n + 1]) == k + 1) {
      s.window_rejected[k] = t.window_rejected[n];
    }
  }
  // Observations: SubsetFrames keeps those of the sub-shot's frames in their
  // order in `in`.
  r.inlier.assign(in.observations.size(), false);
  size_t m = 0;
  for (size_t i = 0; i < in.observations.size(); ++i) {
    if (map[size_t(in.observations[i].frame_index)] < 0) continue;
    if (m < sub.inlier.size()) r.inlier[i] = sub.inlier[m];
    ++m;
  }
  return r;
}

}  // namespace pt
