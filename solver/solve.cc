// The solve's dispatch (solver/solve.h): a long shot to the keyframed solve
// (solver/keyframes.h), any other to the solve on every frame
// (solver/solve_frames.h); then the assessment of the result (the inertial
// windows' chi-squares, the verdict, the depth warning).
#include "solver/solve.h"

#include <sstream>

#include "core/csv.h"
#include "solver/keyframes.h"
#include "solver/outliers.h"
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
  auto res = SolveLoaded(in.value(), options);
  if (res.ok()) res->timings.insert(res->timings.begin(), {"load", load_s});
  if (input_out) *input_out = std::move(in.value());
  return res;
}

}  // namespace pt
