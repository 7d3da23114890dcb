// Track generation of the synthetic generator: the crane_long performance
// case (about 290 visible tracks per frame over ~6000 scene points).
#include <benchmark/benchmark.h>

#include "datasets_synth/synth.h"

namespace {

void BM_CraneLongTracks(benchmark::State& state) {
  pt::synth::SynthOptions o;
  o.scenario = "crane_long";
  o.frames = int(state.range(0));
  auto shot = pt::synth::BuildSynthShot(o);
  if (!shot.ok()) {
    state.SkipWithError(shot.error().c_str());
    return;
  }
  size_t observations = 0;
  for (auto _ : state) {
    pt::synth::Rng rng(1);
    const pt::synth::SynthTracks t =
        pt::synth::GenerateTracks(shot->scene, shot->frames, o.tracks, rng);
    observations = t.observations.size();
    benchmark::DoNotOptimize(observations);
  }
  state.counters["frames/s"] =
      benchmark::Counter(double(o.frames), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["observations"] = double(observations);
}
BENCHMARK(BM_CraneLongTracks)->Arg(200)->Unit(benchmark::kMillisecond);

void BM_SynthCameraProject(benchmark::State& state) {
  const pt::synth::SynthCamera cam(pt::synth::SynthCameraAtFocus(
      pt::synth::WideSynthLens18mm().RoundedToFloat32(), 400.0, 1920, 1080, 0.0165));
  Eigen::Vector2d uv;
  double x = 0;
  for (auto _ : state) {
    x += 1e-6;
    benchmark::DoNotOptimize(cam.Project(Eigen::Vector3d(0.4 + x, -0.2, 1.0), &uv));
  }
}
BENCHMARK(BM_SynthCameraProject);

}  // namespace
