#include "pipeline/demo.h"

#include <chrono>
#include <filesystem>
#include <fstream>

#include "core/camera_csv.h"
#include "datasets_synth/synth.h"
#include "solver/outputs.h"

namespace pt::pipeline {

Status PrepareDemoFolder(const std::string& out) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path dir(out);
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    return Status::Fail(out + ": exists and is not a folder");
  }
  const bool marked = fs::exists(dir / kDemoMarker, ec);
  for (const char* sub : {"shot", "solve"}) {
    const fs::path p = dir / sub;
    if (!fs::exists(p, ec)) continue;
    if (!marked) {
      return Status::Fail(p.string() + ": exists and was not written by pupiltrack demo (no " +
                          kDemoMarker + " in " + out +
                          "); nothing was removed; choose another folder with -o");
    }
    fs::remove_all(p, ec);
    if (ec) return Status::Fail(p.string() + ": cannot remove the previous demo's folder: " + ec.message());
  }
  fs::create_directories(dir, ec);
  if (ec) return Status::Fail(out + ": cannot create folder: " + ec.message());
  std::ofstream m(dir / kDemoMarker);
  m << "written by pupiltrack demo: shot/ and solve/ here are replaced by the next demo run\n";
  if (!m) return Status::Fail((dir / kDemoMarker).string() + ": cannot write");
  return Status::Ok();
}

Result<DemoResult> RunDemo(const DemoOptions& o) {
  namespace fs = std::filesystem;
  DemoResult r;
  r.shot_dir = (fs::path(o.out) / "shot").string();
  r.solve_dir = (fs::path(o.out) / "solve").string();
  synth::SynthOptions so;
  so.scenario = "handheld";
  so.seed = o.seed;
  so.UseRealTake();
  r.track_noise_px = so.tracks.noise_px;

  if (o.stage) o.stage(1, r);
  if (Status st = PrepareDemoFolder(o.out); !st.ok()) return Result<DemoResult>::Fail(st.error());
  if (Status gen = synth::GenerateSynthShot(so, r.shot_dir); !gen.ok()) {
    return Result<DemoResult>::Fail(gen.error());
  }

  if (o.stage) o.stage(2, r);
  SolveOptions opt;
  opt.num_threads = o.threads;
  opt.progress = o.progress;
  SolverInput input;
  const auto t0 = std::chrono::steady_clock::now();
  auto res = SolveShot(r.shot_dir, opt, &input);
  if (!res.ok()) return Result<DemoResult>::Fail(res.error());
  if (Status ws = WriteSolveOutputs(r.solve_dir, input, *res, opt); !ws.ok()) {
    return Result<DemoResult>::Fail(ws.error());
  }
  r.solve_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.frames = int(input.frames.size());
  r.solve = std::move(res.value());

  if (o.stage) o.stage(3, r);
  auto ev = eval::EvaluateSolve(r.shot_dir, r.solve_dir);
  if (!ev.ok()) return Result<DemoResult>::Fail(ev.error());
  r.eval = std::move(ev.value());
  {
    std::ofstream f(r.solve_dir + "/eval.json");
    f << eval::EvalJson(r.eval);
    if (!f) return Result<DemoResult>::Fail(r.solve_dir + "/eval.json: cannot write");
  }
  auto est = ReadCameraCsv(r.solve_dir + "/camera.csv");
  auto truth = ReadCameraCsv(r.shot_dir + "/truth/camera.csv");
  if (!est.ok()) return Result<DemoResult>::Fail(est.error());
  if (!truth.ok()) return Result<DemoResult>::Fail(truth.error());
  // The yaw gauge removed from the rotations themselves (docs/solver.md "The
  // rotation target and the tilt limit"): what is left is the tilt.
  r.own_yaw = AlignAndScore(*est, *truth, AlignMode::kYawTranslation, /*min_spread_m=*/1e9);
  return r;
}

}  // namespace pt::pipeline
