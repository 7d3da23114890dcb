// Decoding an hour of 24 fps shot data from a byte buffer: 86400 polls, and
// accel + gyro bursts at 238 / 236.5 Hz (8 samples each: about 1.24 bursts
// per sensor per poll, 107100 + 106425 bursts, 1.71 M samples).
//   ./build/bench/bench_decode
#include <benchmark/benchmark.h>

#include <cmath>

#include "imu/decode.h"
#include "imu/kdi.h"

namespace {

std::vector<uint8_t> HourOfKdi() {
  const double fps = 24.0, drift = -20e-6;
  const double rate[2] = {238.0, 236.5};
  const double first_end[2] = {-0.061, -0.0497};
  const int frames = 86400;
  std::vector<pt::KdiRecord> records;
  records.reserve(frames);
  long next[2] = {0, 0};
  for (int k = 0; k < frames; ++k) {
    const double tp = k * (1.0 + drift) / fps;
    pt::KdiRecord r;
    r.frame = 1001 + uint32_t(k);
    r.seq = uint8_t(k);
    r.poll_ticks = uint16_t((std::llround(tp * 150000) + 40000) & 0xffff);
    r.mag_raw = {int16_t(k & 0x7fff), 12, -300};
    while (true) {
      int s = -1;
      double te = 0;
      for (int j = 0; j < 2; ++j) {
        const double t = first_end[j] + double(next[j]) * 8.0 / rate[j];
        if (t <= tp && (s < 0 || t < te)) s = j, te = t;
      }
      if (s < 0) break;
      pt::KdiBurst b;
      b.sensor = uint8_t(s);
      b.ticks = uint16_t((std::llround(te * 150000) + 40000) & 0xffff);
      for (int i = 0; i < 8; ++i)
        b.raw[size_t(i)] = {int16_t((next[s] * 8 + i) % 20000 - 10000), int16_t(i * 100), 8000};
      r.bursts.push_back(b);
      ++next[s];
    }
    records.push_back(std::move(r));
  }
  return pt::SerializeKdiLog(records);
}

const std::vector<uint8_t>& Bytes() {
  static const std::vector<uint8_t> bytes = HourOfKdi();
  return bytes;
}

pt::K61Calibration SomeK61() {
  pt::K61Calibration k;
  k.acc.leftCols<3>() = Eigen::Matrix3d::Identity() * 1.2e-3;
  k.gyro.leftCols<3>() = Eigen::Matrix3d::Identity() * 3.1e-4;
  k.gyro.middleCols<3>(3) = Eigen::Matrix3d::Identity() * 1e-12;
  k.mag.leftCols<3>() = Eigen::Matrix3d::Identity() * 1.4e-8;
  return k;
}

void BM_ParseKdiLog(benchmark::State& state) {
  const auto& bytes = Bytes();
  for (auto _ : state) {
    auto log = pt::ParseKdiLog(bytes, "kdi.bin");
    benchmark::DoNotOptimize(log);
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(bytes.size()));
}

void BM_DecodeImu(benchmark::State& state) {
  const auto log = pt::ParseKdiLog(Bytes(), "kdi.bin").value();
  const auto k61 = SomeK61();
  size_t samples = 0;
  for (auto _ : state) {
    auto d = pt::DecodeImu(log, k61, 24.0);
    samples = d->accel.size() + d->gyro.size();
    benchmark::DoNotOptimize(d);
  }
  state.counters["samples"] = double(samples);
  state.counters["polls"] = double(log.records.size());
}

// The whole job from a byte buffer: parse + time + calibrate.
void BM_ParseAndDecodeHour(benchmark::State& state) {
  const auto& bytes = Bytes();
  const auto k61 = SomeK61();
  for (auto _ : state) {
    auto log = pt::ParseKdiLog(bytes, "kdi.bin");
    auto d = pt::DecodeImu(log.value(), k61, 24.0);
    benchmark::DoNotOptimize(d);
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(bytes.size()));
}

BENCHMARK(BM_ParseKdiLog)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DecodeImu)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ParseAndDecodeHour)->Unit(benchmark::kMillisecond);

}  // namespace
