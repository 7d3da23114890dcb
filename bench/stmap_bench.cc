// ST-map generation speed: a 4096 x 2160 map (4K DCI-ish plate) of the
// handheld_48 sample lens (its lens data and first frame's focus), with the
// pixel pitch scaled so that the sensor keeps the sample's 31.68 mm width.
// Arguments: threads (1 or 2).
#include <benchmark/benchmark.h>

#include <stdexcept>
#include <string>

#include "lensmodel/shading.h"
#include "lensmodel/shot_lens.h"
#include "lensmodel/stmap.h"

namespace {

pt::CookeCamera Camera4K() {
  static const auto shot =
      pt::ShotLens::Load(std::string(PT_SHARED_DIR) + "/reference/sample_shots/handheld_48");
  if (!shot.ok()) throw std::runtime_error(shot.error());
  const auto& frame = shot->frames().front();
  const auto params = shot->ParamsAtFrame(frame.frame);
  const double pitch = 1920 * shot->manifest().pixel_pitch_mm / 4096;
  return pt::CookeCamera(4096, 2160, pitch, shot->lens_data().a_nom_mm, *params,
                         frame.entrance_pupil_mm);
}

void BM_StMap(benchmark::State& state, pt::StMapKind kind) {
  const pt::CookeCamera cam = Camera4K();
  const int threads = int(state.range(0));
  int64_t invalid = 0;
  for (auto _ : state) {
    pt::StMap m = pt::ComputeStMap(cam, kind, threads);
    invalid = m.invalid_pixels;
    benchmark::DoNotOptimize(m.rgba.get());
  }
  state.counters["Mpix_per_s"] = benchmark::Counter(double(state.iterations()) * 4096 * 2160 / 1e6,
                                                    benchmark::Counter::kIsRate);
  state.counters["invalid_px"] = double(invalid);
}

void BM_Vignette(benchmark::State& state) {
  const auto model =
      pt::LoadShotShading(std::string(PT_SHARED_DIR) + "/reference/sample_shots/handheld_48");
  if (!model.ok()) throw std::runtime_error(model.error());
  pt::VignetteGrid g{4096, 2160, 1920 * 0.0165 / 4096, -0.0365, 0.0121};
  for (auto _ : state) {
    auto v = pt::VignettingMap(*model, g, 2.8, int(state.range(0)));
    benchmark::DoNotOptimize(v.data());
  }
}

BENCHMARK_CAPTURE(BM_StMap, undistort, pt::StMapKind::kUndistort)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_StMap, redistort, pt::StMapKind::kRedistort)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Vignette)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
