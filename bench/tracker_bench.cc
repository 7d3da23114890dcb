// Tracking speed at 1920x1080 (tracker/tracker.h FeatureTracker), frames in
// memory: 24 frames of the handheld scenario (frames 12-35, the whip pans) rendered once through
// the exact lens (datasets_synth PlateRenderer, 16-bit with noise), then per iteration a new
// tracker runs over the whole sequence (first-frame detection included) with
// gyro prediction and geometric verification (the rotation between frames
// from the scenario's body truth; the cameras from the shot's lens files).
// Not included: PNG decoding and the vignetting division (TrackShot does
// those; see docs/tracker.md for the end-to-end figure). Counters: fps (wall),
// features per frame, and cpu_ms_per_frame (CPU of all the process's
// threads per frame).
//
//   build*/bench/bench_tracker --benchmark_repetitions=3
#include <benchmark/benchmark.h>

#include <sys/resource.h>

#include <filesystem>
#include <memory>

#include "datasets_synth/render.h"
#include "datasets_synth/synth.h"
#include "lensmodel/shot_lens.h"
#include "tracker/tracker.h"

namespace {

struct Sequence {
  int width = 0, height = 0;
  std::vector<std::vector<float>> frames;
  std::vector<long long> numbers;
  std::vector<pt::CookeCamera> cameras;
  std::vector<Eigen::Isometry3d> T_B_C;
  std::vector<Eigen::Matrix3d> R_Bprev_B;
};

const Sequence& Frames() {
  static const Sequence* seq = [] {
    auto* s = new Sequence;
    pt::synth::SynthOptions o;
    o.scenario = "handheld";
    o.seed = 1;
    // The default 48-frame timeline; frames 12-35 are rendered (the whip pans).
    auto shot = pt::synth::BuildSynthShot(o);
    if (!shot.ok()) throw std::runtime_error(shot.error());
    const std::string dir =
        (std::filesystem::temp_directory_path() / "pt_bench_tracker_shot").string();
    auto st = pt::synth::WriteSynthShot(dir, *shot);
    if (!st.ok()) throw std::runtime_error(st.error());
    auto lens = pt::ShotLens::Load(dir);
    if (!lens.ok()) throw std::runtime_error(lens.error());
    pt::synth::RenderOptions r;
    r.seed = 1;
    pt::synth::PlateRenderer renderer(*shot, shot->scene, r);
    s->width = renderer.width();
    s->height = renderer.height();
    std::vector<uint16_t> px;
    for (size_t i = 12; i < 36; ++i) {
      renderer.RenderPixels(i, &px);
      std::vector<float> f(px.size());
      for (size_t k = 0; k < px.size(); ++k) f[k] = float(px[k]) / 65535.0f;
      s->frames.push_back(std::move(f));
      const auto& ft = shot->frames[i];
      s->numbers.push_back(ft.frame);
      s->cameras.push_back(*lens->CameraAtFrame(ft.frame));
      s->T_B_C.push_back(s->cameras.back().T_B_C());
      const Eigen::Matrix3d R = ft.body.R_W_B.matrix();
      const Eigen::Matrix3d Rp = shot->frames[i - 1].body.R_W_B.matrix();
      s->R_Bprev_B.push_back(Rp.transpose() * R);
    }
    return s;
  }();
  return *seq;
}

// CPU seconds of the whole process (all threads: OpenCV's workers too).
double ProcessCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

void BM_TrackSequence1080p(benchmark::State& state) {
  const Sequence& s = Frames();
  pt::tracker::TrackOptions opt;
  opt.gyro_prediction = state.range(0) != 0;
  if (state.range(1) == 0) {
    // The reference template before issue 13's real-plate work: 15 x 15,
    // the detected corner tracked (for the before / after comparison).
    opt.template_half = 7;
    opt.centre_min_variance = false;
  } else if (state.range(1) == 2) {
    // The defaults with the template clipped to the image near the edge.
    opt.clip_templates = true;
  }
  long long frames = 0, obs = 0;
  const double cpu0 = ProcessCpuSeconds();
  for (auto _ : state) {
    pt::tracker::FeatureTracker tracker(s.width, s.height, opt);
    std::vector<pt::tracker::TrackObservation> out;
    for (size_t i = 0; i < s.frames.size(); ++i) {
      pt::tracker::FrameGeometry g;
      g.camera = &s.cameras[i];
      g.T_B_C = s.T_B_C[i];
      if (i > 0) g.R_Bprev_B = s.R_Bprev_B[i];
      tracker.AddFrame(s.numbers[i], s.frames[i].data(), &g, false, &out);
    }
    tracker.Finish();
    frames += long(s.frames.size());
    obs += long(out.size());
  }
  state.counters["fps"] = benchmark::Counter(double(frames), benchmark::Counter::kIsRate);
  state.counters["features_per_frame"] = double(obs) / double(frames);
  // All threads' CPU per frame: the figure a loaded machine cannot blur
  // (wall time there depends on the other jobs).
  state.counters["cpu_ms_per_frame"] = 1e3 * (ProcessCpuSeconds() - cpu0) / double(frames);
}
// Args: gyro prediction (1 on, 0 off), template (1 the defaults: 21 x 21 with
// the minimum-variance point; 0 the former 15 x 15 at the corner; 2 the
// defaults with clip_templates).
BENCHMARK(BM_TrackSequence1080p)
    ->Args({1, 1})
    ->Args({0, 1})
    ->Args({1, 0})
    ->Args({0, 0})
    ->Args({1, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
