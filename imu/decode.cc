#include "imu/decode.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/shot.h"

namespace pt {

namespace {

constexpr int64_t kWrap = kKdiTicksPerWrap;

int64_t Mod(int64_t a, int64_t m) {
  const int64_t r = a % m;
  return r < 0 ? r + m : r;
}

std::string Fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// Ticks (sub-divided by 8, the samples of a burst) -> ns, rounded.
// ns = x / 8 * 1e9 / 150000 = x * 2500 / 3.
int64_t EighthTicksToNs(int64_t x) {
  const int64_t num = x * 2500;
  return num >= 0 ? (num + 1) / 3 : -((-num + 1) / 3);
}

const char* SensorName(int s) { return s == 0 ? "accel" : "gyro"; }

// A burst that passed the per-poll checks, before the stream checks.
struct Candidate {
  const KdiBurst* burst;
  uint32_t frame;
  int64_t ticks;  // unwrapped end time, ticks from the first poll
  int64_t age;    // ticks
};

// The two streams of accepted bursts (accel, gyro), oldest first.
using BurstStreams = std::array<std::vector<Candidate>, 2>;

// Burst period at the nominal rate, ticks.
double NominalBurstPeriodTicks(const DecodeOptions& options) {
  return kKdiSamplesPerBurst * kKdiTickHz / options.nominal_rate_hz;
}

// The report's frame range and the reader's truncated tail.
void StartReport(const KdiLog& log, DecodedImu* out) {
  DecodeReport& rep = out->report;
  const auto& recs = log.records;
  rep.path = log.path;
  rep.polls = recs.size();
  rep.first_frame = recs.front().frame;
  rep.last_frame = recs.back().frame;
  if (log.truncated_tail) {
    rep.truncated_tail = true;
    rep.truncated_offset = log.truncated_offset;
    rep.truncated_bytes = log.truncated_bytes;
    rep.skipped_records = 1;
    rep.warnings.push_back(log.path + ": byte " + std::to_string(log.truncated_offset) +
                           ": truncated last record skipped (" + log.truncated_what + ")");
  }
}

// 5.1: poll times, unwrapped against the frame numbers; dropped polls from
// the sequence numbers; the lens clock's rate against fps. An error when two
// polls cannot be told apart in time.
Status TimePolls(const KdiLog& log, double fps, DecodedImu* out) {
  const std::string& path = log.path;
  DecodeReport& rep = out->report;
  const auto& recs = log.records;
  const size_t n = recs.size();
  const double nominal_tpf = kKdiTickHz / fps;
  out->polls.resize(n);
  int timing_warnings = 0;
  for (size_t k = 0; k < n; ++k) {
    PollInfo& p = out->polls[k];
    p.frame = recs[k].frame;
    p.seq = recs[k].seq;
    p.offset = recs[k].offset;
    if (k == 0) {
      p.ticks = 0;
      continue;
    }
    const KdiRecord& a = recs[k - 1];
    const KdiRecord& b = recs[k];
    const int64_t df = int64_t(b.frame) - int64_t(a.frame);  // >= 1 (reader checks)
    // Ticks per frame: measured over the polls so far when they agree with
    // the nominal rate within 1%, else nominal.
    double tpf = nominal_tpf;
    const int64_t frames_so_far = int64_t(a.frame) - int64_t(recs[0].frame);
    if (k >= 2 && frames_so_far > 0) {
      const double measured = double(out->polls[k - 1].ticks) / double(frames_so_far);
      if (std::abs(measured / nominal_tpf - 1.0) < 0.01) tpf = measured;
    }
    const double predicted = double(df) * tpf;
    const int64_t d = Mod(int64_t(b.poll_ticks) - int64_t(a.poll_ticks), kWrap);
    int64_t wraps = std::llround((predicted - double(d)) / double(kWrap));
    if (wraps < 0) wraps = 0;
    const int64_t step = d + kWrap * wraps;
    if (step == 0) {
      return Status::Fail(path + ": byte " + std::to_string(b.offset) + ": poll of frame " +
                          std::to_string(b.frame) + " has the same timestamp (" +
                          std::to_string(b.poll_ticks) + " ticks) as the poll of frame " +
                          std::to_string(a.frame) + " at byte " + std::to_string(a.offset) +
                          ": the poll times cannot be unwrapped");
    }
    p.ticks = out->polls[k - 1].ticks + step;
    const double residual = double(step) - predicted;
    if (std::abs(residual) > 0.25 * nominal_tpf + 1e-4 * predicted) {
      if (timing_warnings++ < 10) {
        rep.warnings.push_back(path + ": byte " + std::to_string(b.offset) + ": poll of frame " +
                               std::to_string(b.frame) + " is " +
                               Fmt("%.2f", residual / kKdiTickHz * 1e3) +
                               " ms off the time the frame numbers predict (" + std::to_string(df) +
                               " frames after the previous poll)");
      }
    }

    // Sequence numbers: polls elapsed = the value congruent to the seq step
    // (mod 256) nearest to the frame step.
    const int64_t ds = Mod(int64_t(b.seq) - int64_t(a.seq), 256);
    const int64_t min_polls = ds == 0 ? 256 : ds;
    int64_t polls = ds + 256 * std::llround(double(df - ds) / 256.0);
    if (polls < min_polls) polls = min_polls;
    if (polls > 1) {
      DroppedPolls dp;
      dp.after_frame = a.frame;
      dp.before_frame = b.frame;
      dp.seq_before = a.seq;
      dp.seq_after = b.seq;
      dp.count = polls - 1;
      dp.offset = b.offset;
      rep.dropped.push_back(dp);
      rep.dropped_polls += dp.count;
    }
    if (polls != df) {
      ++rep.frame_gaps;
      if (rep.frame_gaps <= 10) {
        rep.warnings.push_back(path + ": byte " + std::to_string(b.offset) + ": frame step " +
                               std::to_string(df) + " (" + std::to_string(a.frame) + " -> " +
                               std::to_string(b.frame) + ") but sequence step " +
                               std::to_string(polls) + " (" + std::to_string(a.seq) + " -> " +
                               std::to_string(b.seq) + ")");
      }
    }
  }
  if (timing_warnings > 10) {
    rep.warnings.push_back(std::to_string(timing_warnings - 10) + " more poll-timing warnings");
  }
  for (PollInfo& p : out->polls) p.t_ns = KdiTicksToNs(p.ticks);
  const int64_t frame_span = int64_t(rep.last_frame) - int64_t(rep.first_frame);
  if (frame_span > 0) {
    rep.ticks_per_frame = double(out->polls.back().ticks) / double(frame_span);
    rep.clock_drift_ppm = (rep.ticks_per_frame / nominal_tpf - 1.0) * 1e6;
    rep.poll_rate_hz = double(n - 1) * kKdiTickHz / double(out->polls.back().ticks);
    if (std::abs(rep.clock_drift_ppm) > 1000) {
      rep.warnings.push_back(path + ": poll clock differs from " + Fmt("%g", fps) + " fps by " +
                             Fmt("%.0f", rep.clock_drift_ppm) +
                             " ppm: is the frame rate in shot.json right?");
    }
  }
  return Status::Ok();
}

// The magnetometer: one sample per poll, at the poll's time.
void AddMagSamples(const KdiLog& log, const K61Calibration& k61, DecodedImu* out) {
  const size_t n = log.records.size();
  out->mag.reserve(n);
  for (size_t k = 0; k < n; ++k) {
    out->mag.push_back({out->polls[k].t_ns, k61.Mag(log.records[k].mag_raw)});
  }
  out->report.mag_samples = n;
}

// A burst not used, with the reason (DecodeReport::rejected).
void RejectBurst(int sensor, const KdiRecord& rec, const KdiBurst& b, int64_t age,
                 const std::string& reason, DecodeReport* rep) {
  RejectedBurst rb;
  rb.sensor = sensor;
  rb.frame = rec.frame;
  rb.offset = b.offset;
  rb.age_s = double(age) / kKdiTickHz;
  rb.reason = reason;
  rep->rejected.push_back(rb);
  (sensor == 0 ? rep->accel : rep->gyro).rejected_bursts++;
}

// 5.2: each burst's end time from its poll and age; the age checks within a
// poll (newest first), then the stream checks against the last accepted
// burst of the sensor (duplicates, overlaps).
BurstStreams SelectBursts(const KdiLog& log, const DecodeOptions& options, DecodedImu* out) {
  DecodeReport& rep = out->report;
  const auto& recs = log.records;
  const size_t n = recs.size();
  const int64_t max_age = int64_t(std::floor(options.max_newest_age_s * kKdiTickHz));
  const int64_t min_sep = int64_t(std::ceil(0.5 * NominalBurstPeriodTicks(options)));
  BurstStreams stream;
  for (auto& s : stream) s.reserve(2 * n);
  std::vector<int> idx;
  for (size_t k = 0; k < n; ++k) {
    const KdiRecord& rec = recs[k];
    for (int s = 0; s < 2; ++s) {
      idx.clear();
      for (size_t j = 0; j < rec.bursts.size(); ++j)
        if (rec.bursts[j].sensor == s) idx.push_back(int(j));
      // Newest (last in file order) first.
      std::vector<Candidate> accepted;
      int64_t newer_age = -1;
      for (int r = int(idx.size()) - 1, j = 0; r >= 0; --r, ++j) {
        const KdiBurst& b = rec.bursts[size_t(idx[size_t(r)])];
        const int64_t age = Mod(int64_t(rec.poll_ticks) - int64_t(b.ticks), kWrap);
        const int64_t bound = max_age * (j + 1);
        std::string why;
        if (age > bound) {
          why = "age " + Fmt("%.4f", double(age) / kKdiTickHz) + " s > " +
                Fmt("%.4f", double(bound) / kKdiTickHz) + " s (" +
                (j == 0 ? std::string("newest burst") : std::to_string(j) + " bursts older") +
                " of its poll)";
        } else if (age <= newer_age) {
          why = "age " + Fmt("%.4f", double(age) / kKdiTickHz) +
                " s not older than the later burst of the same sensor in its poll (" +
                Fmt("%.4f", double(newer_age) / kKdiTickHz) + " s)";
        }
        if (!why.empty()) {
          ++rep.age_check_failures;
          RejectBurst(s, rec, b, age, "age check: " + why, &rep);
          continue;
        }
        newer_age = age;
        accepted.push_back({&b, rec.frame, out->polls[k].ticks - age, age});
      }
      // Stream order (oldest first); stream checks against the last accepted.
      for (auto it = accepted.rbegin(); it != accepted.rend(); ++it) {
        std::vector<Candidate>& st = stream[size_t(s)];
        if (!st.empty()) {
          const Candidate& prev = st.back();
          const int64_t dt = it->ticks - prev.ticks;
          if (dt == 0 && prev.burst->raw == it->burst->raw) {
            ++rep.duplicate_bursts;
            RejectBurst(s, rec, *it->burst, it->age,
                        "duplicate of the burst at byte " + std::to_string(prev.burst->offset),
                        &rep);
            continue;
          }
          if (dt < min_sep) {
            ++rep.overlapping_bursts;
            RejectBurst(s, rec, *it->burst, it->age,
                        "ends " + Fmt("%.4f", double(dt) / kKdiTickHz) +
                            " s after the burst at byte " + std::to_string(prev.burst->offset) +
                            " (less than half a burst period: overlap)",
                        &rep);
            continue;
          }
        }
        st.push_back(*it);
      }
    }
  }
  return stream;
}

// 5.3 for one sensor (0 accel, 1 gyro): burst gaps and rates from the
// intervals between burst ends, each sample's time interpolated within its
// burst (the first burst after a gap extrapolated), calibrated values, the
// samples at the int16 full scale.
void TimeSamples(int s, const std::vector<Candidate>& st, const K61Calibration& k61,
                 const DecodeOptions& options, DecodedImu* out) {
  DecodeReport& rep = out->report;
  SensorStats& stats = s == 0 ? rep.accel : rep.gyro;
  std::vector<ImuSample>& samples = s == 0 ? out->accel : out->gyro;
  const size_t m = st.size();
  stats.bursts = m;
  samples.reserve(m * kKdiSamplesPerBurst);
  if (m == 0) return;
  std::vector<int64_t> d(m, 0);  // d[k] = t_k - t_{k-1}, k >= 1
  for (size_t k = 1; k < m; ++k) d[k] = st[k].ticks - st[k - 1].ticks;
  double median = NominalBurstPeriodTicks(options);
  if (m >= 2) {
    std::vector<int64_t> tmp(d.begin() + 1, d.end());
    std::nth_element(tmp.begin(), tmp.begin() + tmp.size() / 2, tmp.end());
    median = double(tmp[tmp.size() / 2]);
  }
  const double gap_limit = options.gap_factor * median;
  std::vector<char> gap(m, 0);
  int64_t sum = 0;
  size_t count = 0;
  double rmin = 0, rmax = 0;
  for (size_t k = 1; k < m; ++k) {
    if (double(d[k]) > gap_limit) {
      gap[k] = 1;
      BurstGap g;
      g.sensor = s;
      g.t_start_ns = KdiTicksToNs(st[k - 1].ticks);
      g.t_end_ns = KdiTicksToNs(st[k].ticks);
      g.missing_bursts = double(d[k]) / median - 1.0;
      g.offset = st[k].burst->offset;
      rep.burst_gaps.push_back(g);
      continue;
    }
    const double rate = kKdiSamplesPerBurst * kKdiTickHz / double(d[k]);
    rmin = count == 0 ? rate : std::min(rmin, rate);
    rmax = count == 0 ? rate : std::max(rmax, rate);
    sum += d[k];
    ++count;
  }
  if (count > 0) {
    stats.rate_mean_hz = double(kKdiSamplesPerBurst * count) * kKdiTickHz / double(sum);
    stats.rate_min_hz = rmin;
    stats.rate_max_hz = rmax;
  }
  const int64_t median_ticks = std::max<int64_t>(1, std::llround(median));
  for (size_t k = 0; k < m; ++k) {
    int64_t period;
    if (k >= 1 && !gap[k]) {
      period = d[k];  // interpolation between this burst's end and the previous one's
    } else if (k + 1 < m && !gap[k + 1]) {
      period = d[k + 1];  // extrapolate with the next interval
    } else if (k >= 2 && !gap[k - 1]) {
      period = d[k - 1];
    } else {
      period = median_ticks;
    }
    const KdiBurst& b = *st[k].burst;
    const int64_t end8 = st[k].ticks * kKdiSamplesPerBurst;
    for (int i = 0; i < kKdiSamplesPerBurst; ++i) {
      const int64_t t8 = end8 - int64_t(kKdiSamplesPerBurst - 1 - i) * period;
      const Eigen::Vector3d v = s == 0 ? k61.Accel(b.raw[size_t(i)]) : k61.Gyro(b.raw[size_t(i)]);
      samples.push_back({EighthTicksToNs(t8), v});
      const auto& r = b.raw[size_t(i)];
      bool clipped = false;
      for (int16_t c : r) clipped = clipped || c == INT16_MAX || c == INT16_MIN;
      if (clipped) {
        (s == 0 ? out->accel_clipped_ns : out->gyro_clipped_ns).push_back(samples.back().t_ns);
        ++stats.clipped_samples;
      }
    }
  }
  stats.samples = samples.size();
  stats.first_t_ns = samples.front().t_ns;
  stats.last_t_ns = samples.back().t_ns;
}

// The summary warnings: saturated samples, dropped polls, bursts not used,
// burst gaps (the first of each named).
void SummaryWarnings(DecodedImu* out) {
  DecodeReport& rep = out->report;
  const std::string& path = rep.path;
  std::sort(out->accel_clipped_ns.begin(), out->accel_clipped_ns.end());
  std::sort(out->gyro_clipped_ns.begin(), out->gyro_clipped_ns.end());
  for (int s = 0; s < 2; ++s) {
    const std::vector<int64_t>& c = s == 0 ? out->accel_clipped_ns : out->gyro_clipped_ns;
    if (c.empty()) continue;
    std::ostringstream m;
    m.precision(6);
    m << path << ": " << c.size() << (s == 0 ? " accelerometer" : " gyro")
      << " samples at the int16 full scale (the sensor saturated), first at " << double(c.front()) * 1e-9
      << " s, last at " << double(c.back()) * 1e-9
      << " s: the solve leaves the frame windows holding them out";
    rep.warnings.push_back(m.str());
  }
  if (rep.dropped_polls > 0) {
    rep.warnings.push_back(path + ": " + std::to_string(rep.dropped_polls) +
                           " dropped poll(s) in " + std::to_string(rep.dropped.size()) +
                           " gap(s), first before byte " + std::to_string(rep.dropped[0].offset));
  }
  if (!rep.rejected.empty()) {
    const RejectedBurst& r = rep.rejected.front();
    rep.warnings.push_back(path + ": " + std::to_string(rep.rejected.size()) +
                           " burst(s) not used (" + std::to_string(rep.age_check_failures) +
                           " age-check failures, " + std::to_string(rep.duplicate_bursts) +
                           " duplicates, " + std::to_string(rep.overlapping_bursts) +
                           " overlaps); first: byte " + std::to_string(r.offset) + ", " +
                           SensorName(r.sensor) + " burst of frame " + std::to_string(r.frame) +
                           ": " + r.reason);
  }
  if (!rep.burst_gaps.empty()) {
    const BurstGap& g = rep.burst_gaps.front();
    rep.warnings.push_back(path + ": " + std::to_string(rep.burst_gaps.size()) +
                           " gap(s) in the burst streams; first: " + SensorName(g.sensor) + " " +
                           Fmt("%.6f", NsToSeconds(g.t_start_ns)) + " s -> " +
                           Fmt("%.6f", NsToSeconds(g.t_end_ns)) + " s (about " +
                           Fmt("%.1f", g.missing_bursts) + " bursts missing) before byte " +
                           std::to_string(g.offset));
  }
}

}  // namespace

// The stages of seed section 5 in order (each above, named by its section).
Result<DecodedImu> DecodeImu(const KdiLog& log, const K61Calibration& k61, double fps,
                             const DecodeOptions& options) {
  using R = Result<DecodedImu>;
  const std::string& path = log.path;
  if (!(fps > 0) || !std::isfinite(fps)) {
    return R::Fail(path + ": frame rate " + Fmt("%g", fps) + " fps is not positive");
  }
  if (log.records.empty()) {
    return R::Fail(path + ": no complete Kdi record (" + std::to_string(log.file_size) + " bytes)");
  }
  DecodedImu out;
  StartReport(log, &out);
  const Status polls = TimePolls(log, fps, &out);
  if (!polls.ok()) return R::Fail(polls.error());
  AddMagSamples(log, k61, &out);
  const BurstStreams streams = SelectBursts(log, options, &out);
  for (int s = 0; s < 2; ++s) TimeSamples(s, streams[size_t(s)], k61, options, &out);
  SummaryWarnings(&out);
  return out;
}

Result<DecodedImu> DecodeShotImu(const std::string& shot_dir, const DecodeOptions& options) {
  using R = Result<DecodedImu>;
  auto manifest = ReadShotManifest(shot_dir);
  if (!manifest.ok()) return R::Fail(manifest.error());
  auto k61 = ReadK61(ShotPath(shot_dir, "lens_k61.bin"));
  if (!k61.ok()) return R::Fail(k61.error());
  auto log = ReadKdiLog(ShotPath(shot_dir, "kdi.bin"));
  if (!log.ok()) return R::Fail(log.error());
  return DecodeImu(log.value(), k61.value(), manifest->fps, options);
}

std::optional<int64_t> PollTimeNs(const DecodedImu& imu, uint32_t frame) {
  const auto& p = imu.polls;
  auto it = std::lower_bound(p.begin(), p.end(), frame,
                             [](const PollInfo& a, uint32_t f) { return a.frame < f; });
  if (it == p.end() || it->frame != frame) return std::nullopt;
  return it->t_ns;
}

std::optional<int64_t> FrameTimeNs(const DecodedImu& imu, uint32_t frame) {
  const auto& p = imu.polls;
  auto it = std::lower_bound(p.begin(), p.end(), frame,
                             [](const PollInfo& a, uint32_t f) { return a.frame < f; });
  if (it == p.end()) return std::nullopt;
  if (it->frame == frame) return it->t_ns;
  if (it == p.begin()) return std::nullopt;
  const PollInfo& b = *it;
  const PollInfo& a = *(it - 1);
  const double w = double(frame - a.frame) / double(b.frame - a.frame);
  return a.t_ns + std::llround(w * double(b.t_ns - a.t_ns));
}

std::string FormatDecodeReport(const DecodedImu& imu) {
  const DecodeReport& r = imu.report;
  std::ostringstream s;
  s << "kdi log:        " << r.path << "\n";
  s << "polls:          " << r.polls << " (frames " << r.first_frame << " .. " << r.last_frame
    << ")";
  if (r.poll_rate_hz > 0) s << ", " << Fmt("%.4f", r.poll_rate_hz) << " polls/s of lens clock";
  s << "\n";
  if (r.ticks_per_frame > 0) {
    s << "lens clock:     " << Fmt("%.3f", r.ticks_per_frame) << " ticks per frame, "
      << Fmt("%+.2f", r.clock_drift_ppm) << " ppm against the shot's frame rate\n";
  }
  s << "dropped polls:  " << r.dropped_polls;
  if (!r.dropped.empty()) {
    s << " in " << r.dropped.size() << " gap(s):";
    for (size_t i = 0; i < r.dropped.size() && i < 5; ++i) {
      const DroppedPolls& d = r.dropped[i];
      s << " [" << d.count << " between frames " << d.after_frame << " and " << d.before_frame
        << ", seq " << int(d.seq_before) << " -> " << int(d.seq_after) << ", byte " << d.offset
        << "]";
    }
    if (r.dropped.size() > 5) s << " ...";
  }
  s << "\n";
  if (r.frame_gaps > 0) s << "frame/sequence mismatches: " << r.frame_gaps << "\n";
  const SensorStats* st[2] = {&r.accel, &r.gyro};
  const std::vector<ImuSample>* smp[2] = {&imu.accel, &imu.gyro};
  for (int k = 0; k < 2; ++k) {
    const SensorStats& x = *st[k];
    s << (k == 0 ? "accel:          " : "gyro:           ") << x.samples << " samples in "
      << x.bursts << " bursts";
    if (x.rate_mean_hz > 0) {
      s << ", rate mean " << Fmt("%.2f", x.rate_mean_hz) << " Hz (min "
        << Fmt("%.2f", x.rate_min_hz) << ", max " << Fmt("%.2f", x.rate_max_hz) << ")";
    }
    if (!smp[k]->empty()) {
      s << ", t " << Fmt("%.6f", NsToSeconds(x.first_t_ns)) << " .. "
        << Fmt("%.6f", NsToSeconds(x.last_t_ns)) << " s";
    }
    if (x.rejected_bursts) s << ", " << x.rejected_bursts << " bursts not used";
    s << "\n";
  }
  s << "mag:            " << r.mag_samples << " samples (one per poll)";
  if (!imu.mag.empty()) {
    s << ", t " << Fmt("%.6f", NsToSeconds(imu.mag.front().t_ns)) << " .. "
      << Fmt("%.6f", NsToSeconds(imu.mag.back().t_ns)) << " s";
  }
  s << "\n";
  s << "age-check failures: " << r.age_check_failures
    << ", duplicate bursts: " << r.duplicate_bursts
    << ", overlapping bursts: " << r.overlapping_bursts << "\n";
  for (size_t i = 0; i < r.rejected.size() && i < 10; ++i) {
    const RejectedBurst& b = r.rejected[i];
    s << "  byte " << b.offset << ": " << SensorName(b.sensor) << " burst of frame " << b.frame
      << ": " << b.reason << "\n";
  }
  if (r.rejected.size() > 10) s << "  ... " << r.rejected.size() - 10 << " more\n";
  s << "burst gaps:     " << r.burst_gaps.size() << "\n";
  for (size_t i = 0; i < r.burst_gaps.size() && i < 10; ++i) {
    const BurstGap& g = r.burst_gaps[i];
    s << "  " << SensorName(g.sensor) << " " << Fmt("%.6f", NsToSeconds(g.t_start_ns)) << " s -> "
      << Fmt("%.6f", NsToSeconds(g.t_end_ns)) << " s, about " << Fmt("%.1f", g.missing_bursts)
      << " bursts missing (before byte " << g.offset << ")\n";
  }
  if (r.burst_gaps.size() > 10) s << "  ... " << r.burst_gaps.size() - 10 << " more\n";
  s << "damaged/skipped records: " << r.skipped_records;
  if (r.truncated_tail) {
    s << " (truncated last record at byte " << r.truncated_offset << ", " << r.truncated_bytes
      << " bytes)";
  }
  s << "\n";
  if (!r.warnings.empty()) {
    s << "warnings:\n";
    for (const std::string& w : r.warnings) s << "  " << w << "\n";
  }
  return s.str();
}

}  // namespace pt
