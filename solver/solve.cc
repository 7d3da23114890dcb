// The solve's dispatch (solver/solve.h): a long shot to the keyframed solve
// (solver/keyframes.h), any other to the solve on every frame
// (solver/solve_frames.h); then the assessment of the result (the inertial
// windows' chi-squares, the verdict, the depth warning).
#include "solver/solve.h"

#include <algorithm>
#include <memory>
#include <sstream>

#include "core/csv.h"
#include "solver/keyframes.h"
#include "solver/outliers.h"
#include "solver/segments.h"
#include "solver/solve_frames.h"
#include "solver/verdict.h"

namespace pt {

Result<SolveResult> SolveLoaded(const SolverInput& in, const SolveOptions& opt) {
  if (std::string why; !opt.Check(&why)) return Result<SolveResult>::Fail("solve: " + why);
  const int stride = KeyframeStride(opt, in);
  auto res = stride > 1 ? SolveKeyframed(in, opt, stride, SolveLoaded) : SolveEveryFrame(in, opt);
  if (res.ok()) {
    if (opt.use_imu) res->imu_windows = ReportImuWindows(in, opt, res.value());
    res->verdict = AssessSolve(in, res.value(), opt.use_imu);
    ApplyVerdictToDetermination(res->verdict, &res->uncertainty);
    const SolveVerdict& v = res->verdict;
    if (v.points_depth_undetermined > 0 && !(v.median_parallax_deg < VerdictOptions{}.min_parallax_deg)) {
      res->warnings.push_back(
          std::to_string(v.points_depth_undetermined) + " of " + std::to_string(v.points_checked) +
          " points are seen over less than " + FormatDouble(VerdictOptions{}.depth_undetermined_deg) +
          " deg (e.g. only while the camera rests): their depths are not determined, points.csv "
          "holds them where the weak depth prior left them; their track ids are in report.json "
          "verdict.figures.points_depth_undetermined_ids");
    }
  }
  return res;
}

namespace {

// The vision-only shot that does not link whole (solver/segments.h): each
// segment solved on its own sub-shot; the result is the segment with the
// most solved frames, carried over to the whole shot, holding all of them.
Result<SolveResult> SolveSegments(const SolverInput& in, const SolveOptions& opt,
                                  const std::vector<VisionSegment>& segments) {
  {
    std::string list;
    for (const auto& s : segments) list += (list.empty() ? "" : ", ") + s.label;
    Progress(opt, "--no-imu: no tracks link the shot whole: " + std::to_string(segments.size()) +
                      " segments solved separately (" + list + ")");
  }
  std::vector<SegmentSolve> solves;
  std::vector<std::string> failures;
  for (const VisionSegment& seg : segments) {
    SolveOptions so = opt;
    if (opt.progress) {
      so.progress = [&opt, &seg](const std::string& m) { opt.progress(seg.label + ": " + m); };
    }
    SegmentSolve ss;
    ss.segment = seg;
    ss.input = SubsetFrames(in, seg.frames);
    auto r = SolveLoaded(ss.input, so);
    if (!r.ok()) {
      failures.push_back(seg.label + ": " + r.error());
      continue;
    }
    ss.result = std::make_shared<const SolveResult>(std::move(r.value()));
    solves.push_back(std::move(ss));
  }
  if (solves.empty()) {
    std::string all;
    for (const auto& f : failures) all += (all.empty() ? "" : "; ") + f;
    return Result<SolveResult>::Fail("solve: every segment failed: " + all);
  }
  size_t main = 0;
  for (size_t n = 1; n < solves.size(); ++n) {
    if (solves[n].result->verdict.frames_solved > solves[main].result->verdict.frames_solved) {
      main = n;
    }
  }
  std::vector<std::string> note(in.frames.size(),
                                "in no segment: too few observations, or too few tracks shared "
                                "with its neighbours, for a vision-only solve");
  for (const SegmentSolve& ss : solves) {
    for (int k : ss.segment.frames) {
      note[size_t(k)] = "in " + ss.segment.label + " (segments/" + ss.segment.label +
                        "/: its own solve, up to its own similarity; vision alone does not link "
                        "it to this one)";
    }
  }
  for (const VisionSegment& seg : segments) {
    const bool solved = std::any_of(solves.begin(), solves.end(), [&](const SegmentSolve& ss) {
      return ss.segment.label == seg.label;
    });
    if (solved) continue;
    for (int k : seg.frames) note[size_t(k)] = "in " + seg.label + ", whose solve failed";
  }
  SolveResult res = ExpandToShot(in, solves[main].segment.frames, *solves[main].result, note);
  res.segment = solves[main].segment.label;
  for (const std::string& f : failures) res.warnings.push_back("segment failed: " + f);
  res.verdict = AssessSolve(in, res, false);
  {
    VerdictReason why;
    why.check = "segments";
    why.level = VerdictLevel::kDegraded;
    std::string list;
    for (const SegmentSolve& ss : solves) {
      if (ss.segment.label == res.segment) continue;
      list += (list.empty() ? "" : ", ") + ss.segment.label;
      why.frames.push_back(in.frames[size_t(ss.segment.frames.front())].frame);
    }
    why.message = "vision alone cannot link the shot (no tracks shared across its breaks): " +
                  std::to_string(segments.size()) + " segments; this solve is " + res.segment +
                  (list.empty() ? std::string(", the others failed")
                                : ", the others are separate solves, each up to its own "
                                  "similarity, in segments/ (" + list + ")");
    res.verdict.reasons.push_back(why);
    if (res.verdict.level == VerdictLevel::kGood) res.verdict.level = VerdictLevel::kDegraded;
  }
  ApplyVerdictToDetermination(res.verdict, &res.uncertainty);
  res.warnings.push_back("--no-imu: the shot is solved in " + std::to_string(segments.size()) +
                         " separate segments (report.json \"segments\"); camera.csv holds " +
                         res.segment);
  res.segments = std::move(solves);
  return res;
}

}  // namespace

Result<SolveResult> SolveShot(const std::string& shot_dir, const SolveOptions& options,
                              SolverInput* input_out) {
  const auto t0 = SolveClock::now();
  const SolverInputOptions io = options.LoadOptions();
  Progress(options, "loading " + shot_dir);
  auto in = LoadSolverInput(shot_dir, io);
  if (!in.ok()) return Result<SolveResult>::Fail(in.error());
  const double load_s = SecondsSince(t0);
  {
    std::ostringstream m;
    m << "loaded " << in->frames.size() << " frames, " << in->track_ids.size() << " tracks, "
      << in->observations.size() << " observations, " << in->imu.accel.size() << " accel / "
      << in->imu.gyro.size() << " gyro samples";
    Progress(options, m.str());
  }
  Result<SolveResult> res = Result<SolveResult>::Fail("solve: not run");
  std::vector<VisionSegment> segments;
  if (!options.use_imu) {
    VisionSegmentOptions so;
    so.min_frame_observations = options.outliers.min_observations_per_frame;
    segments = VisionSegments(in.value(), so);
  }
  if (segments.size() > 1) {
    if (std::string why; !options.Check(&why)) return Result<SolveResult>::Fail("solve: " + why);
    res = SolveSegments(in.value(), options, segments);
  } else {
    res = SolveLoaded(in.value(), options);
  }
  if (res.ok()) res->timings.insert(res->timings.begin(), {"load", load_s});
  if (input_out) *input_out = std::move(in.value());
  return res;
}

}  // namespace pt
