// DecodeImu timing: poll unwrapping (dropped polls, gaps longer than one
// 0.437 s wrap, sequence wrap), burst unwrapping and the age check, stream
// checks (duplicates, overlaps, gaps), per-sample times (seed 5.1-5.3).
#include "imu/decode.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "core/binary_io.h"
#include "imu_test_util.h"

namespace pt {
namespace {

using testing::MakeSynthLog;
using testing::SampleShot;
using testing::SynthLog;
using testing::SynthSpec;

// Identity-like calibration: accel and gyro = raw (no quadratic term), mag = raw.
K61Calibration IdentityK61() {
  K61Calibration k;
  k.acc.leftCols<3>().setIdentity();
  k.gyro.leftCols<3>().setIdentity();
  k.mag.leftCols<3>().setIdentity();
  return k;
}

// Re-parses serialised records so offsets are those of the new byte image.
KdiLog Reparse(const std::vector<KdiRecord>& records, const std::string& name = "kdi.bin") {
  auto log = ParseKdiLog(SerializeKdiLog(records), name);
  EXPECT_TRUE(log.ok()) << log.error();
  return log.ok() ? log.value() : KdiLog{};
}

DecodedImu Decode(const KdiLog& log, double fps = 24.0, const DecodeOptions& o = {}) {
  auto d = DecodeImu(log, IdentityK61(), fps, o);
  EXPECT_TRUE(d.ok()) << d.error();
  return d.ok() ? d.value() : DecodedImu{};
}

// Index of the burst (in the sensor's stream) a decoded sample came from:
// the synthetic raw x is burst % 30000, y the sample index.
int BurstOf(const ImuSample& s) { return int(std::lround(s.value.x())); }
int SampleOf(const ImuSample& s) { return int(std::lround(s.value.y())); }

// Checks the decoded poll times equal the synthetic truth for the kept records.
void ExpectPollTimes(const DecodedImu& d, const SynthLog& truth, uint32_t first_frame) {
  for (const PollInfo& p : d.polls) {
    const size_t k = p.frame - first_frame;
    ASSERT_LT(k, truth.poll_ticks.size());
    ASSERT_EQ(p.ticks, truth.poll_ticks[k]) << "frame " << p.frame;
    EXPECT_EQ(p.t_ns, KdiTicksToNs(truth.poll_ticks[k]));
  }
}

TEST(KdiTicks, ToNs) {
  EXPECT_EQ(KdiTicksToNs(0), 0);
  EXPECT_EQ(KdiTicksToNs(3), 20000);
  EXPECT_EQ(KdiTicksToNs(150000), 1000000000);
  EXPECT_EQ(KdiTicksToNs(1), 6667);  // 6666.67
  EXPECT_EQ(KdiTicksToNs(-1), -6667);
  EXPECT_EQ(KdiTicksToNs(2), 13333);  // 13333.33
  EXPECT_EQ(KdiTicksToNs(65536), 436906667);
}

// A clean synthetic log: exact poll times, burst end times exact, interior
// samples within 0.5 tick of the true (constant-rate) sample times, first
// burst within 0.5 + 7/8 tick (extrapolated with rounded ends).
TEST(DecodeImu, CleanSyntheticLog) {
  SynthSpec spec;
  const SynthLog truth = MakeSynthLog(spec);
  const DecodedImu d = Decode(Reparse(truth.records));
  ExpectPollTimes(d, truth, spec.first_frame);
  EXPECT_EQ(d.polls.front().t_ns, 0);
  EXPECT_EQ(d.report.dropped_polls, 0);  // seq wraps 255 -> 0 inside
  EXPECT_EQ(d.report.frame_gaps, 0);
  EXPECT_EQ(d.report.age_check_failures, 0);
  EXPECT_TRUE(d.report.burst_gaps.empty());
  EXPECT_NEAR(d.report.clock_drift_ppm, spec.drift_ppm, 0.5 / double(d.polls.back().ticks) * 1e6);
  const std::vector<ImuSample>* streams[2] = {&d.accel, &d.gyro};
  for (int s = 0; s < 2; ++s) {
    const auto& st = *streams[s];
    ASSERT_EQ(st.size(), 8 * truth.burst_end_ticks[s].size());
    EXPECT_LT(st.front().t_ns, 0);  // delivered by the first poll: negative times
    const double period_s = 8.0 / spec.rate_hz[s];
    for (size_t i = 0; i < st.size(); ++i) {
      const int j = BurstOf(st[i]);
      ASSERT_EQ(size_t(j), i / 8);
      ASSERT_EQ(SampleOf(st[i]), int(i % 8));
      const double t_true = spec.first_end_s[s] + j * period_s - (7 - int(i % 8)) * period_s / 8;
      const double bound_ticks = (j == 0 ? 0.5 + 7.0 / 8.0 : 0.5) + 1e-3;
      ASSERT_NEAR(NsToSeconds(st[i].t_ns), t_true, bound_ticks / 150000) << s << " " << i;
      if (i % 8 == 7) {
        EXPECT_EQ(st[i].t_ns, KdiTicksToNs(truth.burst_end_ticks[s][size_t(j)]));
      }
    }
    const SensorStats& stats = s == 0 ? d.report.accel : d.report.gyro;
    // Rates from rounded ticks: 8 / interval with each end within 0.5 tick,
    // so an interval is off by at most 1 tick (the mean, over the whole span,
    // by less).
    const double period_ticks = period_s * 150000;
    const double dr = spec.rate_hz[s] * (period_ticks / (period_ticks - 1.0) - 1.0);
    EXPECT_NEAR(stats.rate_mean_hz, spec.rate_hz[s], dr);
    EXPECT_NEAR(stats.rate_min_hz, spec.rate_hz[s], dr);
    EXPECT_NEAR(stats.rate_max_hz, spec.rate_hz[s], dr);
  }
  ASSERT_EQ(d.mag.size(), truth.records.size());
  for (size_t k = 0; k < d.mag.size(); ++k) {
    EXPECT_EQ(d.mag[k].t_ns, d.polls[k].t_ns);
    EXPECT_EQ(d.mag[k].value.x(), double(int16_t(k)));
  }
}

// At 60 fps most polls carry no burst of a sensor; nothing changes.
TEST(DecodeImu, HighFrameRatePollsWithoutBursts) {
  SynthSpec spec;
  spec.fps = 60;
  spec.frames = 300;
  const SynthLog truth = MakeSynthLog(spec);
  size_t empty = 0;
  for (const auto& r : truth.records) empty += r.bursts.empty();
  ASSERT_GT(empty, 10u);
  const DecodedImu d = Decode(Reparse(truth.records), 60.0);
  ExpectPollTimes(d, truth, spec.first_frame);
  EXPECT_TRUE(d.report.rejected.empty());
  EXPECT_TRUE(d.report.burst_gaps.empty());
  EXPECT_EQ(d.accel.size(), 8 * truth.burst_end_ticks[0].size());
  EXPECT_EQ(d.gyro.size(), 8 * truth.burst_end_ticks[1].size());
}

// A damaged frame counter: two jumps of 1.6e9 frames count as dropped polls
// whose sum exceeds an int (found by fuzz/kdi: the sum overflowed, undefined
// behaviour); the counts are exact and the decode ends without error.
TEST(DecodeImu, FrameCounterJumpsOfBillionsAreCountedWithoutOverflow) {
  SynthSpec spec;
  const SynthLog truth = MakeSynthLog(spec);
  std::vector<KdiRecord> recs = truth.records;
  const uint32_t jump = 1600000000u;
  for (size_t k = 40; k < recs.size(); ++k) recs[k].frame += k < 80 ? jump : 2 * jump;
  auto log = ParseKdiLog(SerializeKdiLog(recs), "kdi.bin");
  ASSERT_TRUE(log.ok()) << log.error();
  auto d = DecodeImu(log.value(), IdentityK61(), 24.0);
  ASSERT_TRUE(d.ok()) << d.error();
  int64_t sum = 0;
  for (const DroppedPolls& g : d->report.dropped) sum += g.count;
  EXPECT_EQ(d->report.dropped_polls, sum);
  EXPECT_GT(d->report.dropped_polls, int64_t(2) * jump - 10);
}

// Dropped polls (records removed with their bursts): poll times unchanged,
// the drop reported with its position, burst gaps reported, samples of the
// bursts not next to a gap unchanged, those after a gap timed with the next
// interval (within 0.5 + 7/8 tick for a constant rate).
TEST(DecodeImu, DroppedPolls) {
  SynthSpec spec;
  const SynthLog truth = MakeSynthLog(spec);
  const DecodedImu full = Decode(Reparse(truth.records));
  std::vector<KdiRecord> recs = truth.records;
  recs.erase(recs.begin() + 40, recs.begin() + 43);  // frames 1041..1043
  const KdiLog log = Reparse(recs);
  const DecodedImu d = Decode(log);
  ExpectPollTimes(d, truth, spec.first_frame);
  EXPECT_EQ(d.report.dropped_polls, 3);
  ASSERT_EQ(d.report.dropped.size(), 1u);
  EXPECT_EQ(d.report.dropped[0].count, 3);
  EXPECT_EQ(d.report.dropped[0].after_frame, 1040u);
  EXPECT_EQ(d.report.dropped[0].before_frame, 1044u);
  EXPECT_EQ(d.report.dropped[0].offset, log.records[40].offset);
  EXPECT_EQ(d.report.frame_gaps, 0);
  // Each sensor lost bursts: one gap each, positioned at the first burst after it.
  std::set<int> gap_sensors;
  for (const BurstGap& g : d.report.burst_gaps) {
    gap_sensors.insert(g.sensor);
    EXPECT_GT(g.missing_bursts, 2.0);
    bool found = false;
    for (const KdiBurst& b : log.records[40].bursts) found |= b.offset == g.offset;
    EXPECT_TRUE(found) << "gap offset " << g.offset;
  }
  EXPECT_EQ(gap_sensors, (std::set<int>{0, 1}));
  const std::vector<ImuSample>* a[2] = {&full.accel, &full.gyro};
  const std::vector<ImuSample>* b[2] = {&d.accel, &d.gyro};
  for (int s = 0; s < 2; ++s) {
    const double period_s = 8.0 / spec.rate_hz[s];
    size_t lost = 0;
    for (int k = 40; k < 43; ++k)
      for (const KdiBurst& kb : truth.records[size_t(k)].bursts) lost += kb.sensor == s;
    ASSERT_EQ(b[s]->size(), a[s]->size() - 8 * lost);
    // Map by burst id.
    std::vector<const ImuSample*> by_id(a[s]->size());
    for (const ImuSample& x : *a[s]) by_id[size_t(BurstOf(x) * 8 + SampleOf(x))] = &x;
    for (const ImuSample& x : *b[s]) {
      const int j = BurstOf(x);
      const bool burst_after_gap =
          j > 0 && std::none_of(b[s]->begin(), b[s]->end(),
                                [&](const ImuSample& y) { return BurstOf(y) == j - 1; });
      if (!burst_after_gap) {
        EXPECT_EQ(x.t_ns, by_id[size_t(j * 8 + SampleOf(x))]->t_ns);
      } else {
        const double t_true = spec.first_end_s[s] + j * period_s - (7 - SampleOf(x)) * period_s / 8;
        EXPECT_NEAR(NsToSeconds(x.t_ns), t_true, (0.5 + 7.0 / 8.0 + 1e-3) / 150000);
      }
    }
  }
}

// A dropped poll whose bursts the lens keeps and delivers with the next
// poll: the older bursts pass the age check (j-th older within (j + 1) x the
// bound), no burst gap, every sample time equals the undamaged decode.
TEST(DecodeImu, DroppedPollBurstsDeliveredLater) {
  SynthSpec spec;
  const SynthLog truth = MakeSynthLog(spec);
  const DecodedImu full = Decode(Reparse(truth.records));
  std::vector<KdiRecord> recs = truth.records;
  for (int k : {70, 30}) {  // two separate drops, later index first
    auto& next = recs[size_t(k) + 1].bursts;
    next.insert(next.begin(), recs[size_t(k)].bursts.begin(), recs[size_t(k)].bursts.end());
    recs.erase(recs.begin() + k);
  }
  const DecodedImu d = Decode(Reparse(recs));
  ExpectPollTimes(d, truth, spec.first_frame);
  EXPECT_EQ(d.report.dropped_polls, 2);
  EXPECT_TRUE(d.report.rejected.empty());
  EXPECT_TRUE(d.report.burst_gaps.empty());
  ASSERT_EQ(d.accel.size(), full.accel.size());
  ASSERT_EQ(d.gyro.size(), full.gyro.size());
  for (size_t i = 0; i < d.accel.size(); ++i) EXPECT_EQ(d.accel[i].t_ns, full.accel[i].t_ns);
  for (size_t i = 0; i < d.gyro.size(); ++i) EXPECT_EQ(d.gyro[i].t_ns, full.gyro[i].t_ns);
}

// Gaps longer than one wrap (0.437 s) and sequence gaps of 256 and more,
// with a lens clock drifting 80 ppm against the frames: poll times exact.
TEST(DecodeImu, GapsLongerThanOneWrap) {
  SynthSpec spec;
  spec.frames = 1400;  // 58 s
  spec.drift_ppm = 80;
  const SynthLog truth = MakeSynthLog(spec);
  // (first removed index, count): 11 polls = 0.46 s > one wrap; 30; 255;
  // 256 (sequence number repeats); 300; 511; and a 1-poll drop.
  const std::vector<std::pair<int, int>> cuts = {{5, 11},    {30, 30},  {100, 255}, {400, 256},
                                                 {700, 300}, {1010, 1}, {1020, 1},  {1030, 320}};
  std::vector<KdiRecord> recs;
  std::vector<bool> keep(truth.records.size(), true);
  int removed = 0;
  for (auto [a, n] : cuts)
    for (int k = a; k < a + n; ++k) keep[size_t(k)] = false, ++removed;
  for (size_t k = 0; k < keep.size(); ++k)
    if (keep[k]) recs.push_back(truth.records[k]);
  const KdiLog log = Reparse(recs);
  const DecodedImu d = Decode(log);
  ExpectPollTimes(d, truth, spec.first_frame);
  EXPECT_EQ(d.report.dropped_polls, removed);
  EXPECT_EQ(d.report.dropped.size(), cuts.size());
  EXPECT_EQ(d.report.frame_gaps, 0);
  EXPECT_EQ(d.report.age_check_failures, 0);
  for (int s = 0; s < 2; ++s) {
    const auto& st = s == 0 ? d.accel : d.gyro;
    for (size_t i = 1; i < st.size(); ++i) ASSERT_LT(st[i - 1].t_ns, st[i].t_ns);
    // Every burst end time exact.
    for (size_t i = 7; i < st.size(); i += 8)
      ASSERT_EQ(st[i].t_ns, KdiTicksToNs(truth.burst_end_ticks[s][size_t(BurstOf(st[i]))]));
  }
}

// The same on a sample shot from the independent writer: records removed
// (a 20-poll gap of 0.83 s, a 3-poll drop), the remaining polls keep exactly
// the times of the full decode.
TEST(DecodeImu, SampleShotWithRecordsRemoved) {
  auto bytes = ReadFileBytes(SampleShot("cooke_example") + "/kdi.bin");
  ASSERT_TRUE(bytes.ok()) << bytes.error();
  auto log = ParseKdiLog(bytes.value(), "kdi.bin");
  ASSERT_TRUE(log.ok()) << log.error();
  auto k61 = ReadK61(SampleShot("cooke_example") + "/lens_k61.bin");
  ASSERT_TRUE(k61.ok());
  auto full = DecodeImu(log.value(), k61.value(), 24.0);
  ASSERT_TRUE(full.ok()) << full.error();
  std::vector<KdiRecord> recs;
  for (size_t k = 0; k < log->records.size(); ++k)
    if (!(k >= 100 && k < 120) && !(k >= 200 && k < 203)) recs.push_back(log->records[k]);
  auto cut = DecodeImu(Reparse(recs), k61.value(), 24.0);
  ASSERT_TRUE(cut.ok()) << cut.error();
  EXPECT_EQ(cut->report.dropped_polls, 23);
  for (const PollInfo& p : cut->polls) {
    auto t = PollTimeNs(full.value(), p.frame);
    ASSERT_TRUE(t.has_value());
    EXPECT_EQ(p.t_ns, *t) << "frame " << p.frame;
  }
  EXPECT_EQ(cut->report.burst_gaps.size(), 4u);  // both sensors, two gaps
  // Burst end samples that survive keep their time exactly.
  for (int s = 0; s < 2; ++s) {
    const auto& a = s == 0 ? full->accel : full->gyro;
    const auto& b = s == 0 ? cut->accel : cut->gyro;
    std::set<int64_t> ends;
    for (size_t i = 7; i < a.size(); i += 8) ends.insert(a[i].t_ns);
    for (size_t i = 7; i < b.size(); i += 8) EXPECT_EQ(ends.count(b[i].t_ns), 1u);
  }
}

// Frames that have no poll although the sequence numbers run on (the camera
// skipped frames): reported as frame/sequence mismatches, not dropped polls.
TEST(DecodeImu, FrameStepWithoutSequenceGap) {
  SynthSpec spec;
  SynthLog truth = MakeSynthLog(spec);
  std::vector<KdiRecord> recs = truth.records;
  recs.erase(recs.begin() + 50);
  for (size_t k = 50; k < recs.size(); ++k) recs[k].seq = uint8_t(recs[k].seq - 1);
  const DecodedImu d = Decode(Reparse(recs));
  ExpectPollTimes(d, truth, spec.first_frame);
  EXPECT_EQ(d.report.dropped_polls, 0);
  EXPECT_EQ(d.report.frame_gaps, 1);
}

// Finds, in record k of `log`, the index of the newest / oldest burst of sensor s.
int NewestOf(const KdiRecord& r, int s) {
  for (int j = int(r.bursts.size()) - 1; j >= 0; --j)
    if (r.bursts[size_t(j)].sensor == s) return j;
  return -1;
}

// The newest burst of a poll is too old (50 ms > 35.4 ms): an age-check
// failure at its byte offset; its 8 samples are not used (a burst gap is
// reported where they are missing); nothing else changes.
TEST(DecodeImu, AgeCheckFailureTooOld) {
  SynthSpec spec;
  const SynthLog truth = MakeSynthLog(spec);
  std::vector<KdiRecord> recs = truth.records;
  const int j = NewestOf(recs[60], 0);
  ASSERT_GE(j, 0);
  KdiBurst& b = recs[60].bursts[size_t(j)];
  b.ticks = uint16_t(recs[60].poll_ticks - 7500);  // 50 ms before the poll
  const KdiLog log = Reparse(recs);
  const DecodedImu full = Decode(Reparse(truth.records));
  const DecodedImu d = Decode(log);
  EXPECT_EQ(d.report.age_check_failures, 1);
  ASSERT_EQ(d.report.rejected.size(), 1u);
  EXPECT_EQ(d.report.rejected[0].offset, log.records[60].bursts[size_t(j)].offset);
  EXPECT_EQ(d.report.rejected[0].sensor, 0);
  EXPECT_EQ(d.report.rejected[0].frame, recs[60].frame);
  EXPECT_NEAR(d.report.rejected[0].age_s, 0.05, 1e-9);
  EXPECT_NE(d.report.rejected[0].reason.find("age"), std::string::npos);
  EXPECT_EQ(d.report.accel.rejected_bursts, 1u);
  EXPECT_EQ(d.accel.size(), full.accel.size() - 8);
  EXPECT_EQ(d.gyro.size(), full.gyro.size());
  ASSERT_EQ(d.report.burst_gaps.size(), 1u);
  EXPECT_EQ(d.report.burst_gaps[0].sensor, 0);
  // The report names the file and the burst's byte offset.
  bool warned = false;
  for (const auto& w : d.report.warnings) {
    warned |= w.rfind("kdi.bin: ", 0) == 0 &&
              w.find("byte " + std::to_string(d.report.rejected[0].offset)) != std::string::npos;
  }
  EXPECT_TRUE(warned);
  const std::string text = FormatDecodeReport(d);
  EXPECT_NE(text.find("byte " + std::to_string(d.report.rejected[0].offset) + ": accel burst"),
            std::string::npos)
      << text;
}

// A whole-wrap slip: the burst's timestamp is a little AFTER its poll (an
// age of -0.2 ms wraps to 0.4367 s): rejected, reported.
TEST(DecodeImu, AgeCheckFailureWrapSlip) {
  SynthSpec spec;
  const SynthLog truth = MakeSynthLog(spec);
  std::vector<KdiRecord> recs = truth.records;
  const int j = NewestOf(recs[20], 1);
  ASSERT_GE(j, 0);
  recs[20].bursts[size_t(j)].ticks = uint16_t(recs[20].poll_ticks + 30);
  const KdiLog log = Reparse(recs);
  const DecodedImu d = Decode(log);
  EXPECT_EQ(d.report.age_check_failures, 1);
  ASSERT_EQ(d.report.rejected.size(), 1u);
  EXPECT_EQ(d.report.rejected[0].offset, log.records[20].bursts[size_t(j)].offset);
  EXPECT_EQ(d.report.rejected[0].sensor, 1);
  EXPECT_NEAR(d.report.rejected[0].age_s, (65536 - 30) / 150000.0, 1e-12);
}

// An older burst whose age is not larger than the newer one's in the same
// poll (so it cannot be earlier): rejected at its offset.
TEST(DecodeImu, AgeCheckFailureOlderBurstNotOlder) {
  SynthSpec spec;
  const SynthLog truth = MakeSynthLog(spec);
  std::vector<KdiRecord> recs = truth.records;
  // A record with two accel bursts.
  size_t k = 1;
  int older = -1, newer = -1;
  for (; k < recs.size(); ++k) {
    std::vector<int> idx;
    for (size_t j = 0; j < recs[k].bursts.size(); ++j)
      if (recs[k].bursts[j].sensor == 0) idx.push_back(int(j));
    if (idx.size() == 2) {
      older = idx[0];
      newer = idx[1];
      break;
    }
  }
  ASSERT_LT(k, recs.size());
  recs[k].bursts[size_t(older)].ticks = uint16_t(recs[k].bursts[size_t(newer)].ticks + 10);
  const KdiLog log = Reparse(recs);
  const DecodedImu d = Decode(log);
  ASSERT_EQ(d.report.rejected.size(), 1u);
  EXPECT_EQ(d.report.age_check_failures, 1);
  EXPECT_EQ(d.report.rejected[0].offset, log.records[k].bursts[size_t(older)].offset);
  EXPECT_NE(d.report.rejected[0].reason.find("not older"), std::string::npos);
}

// The same burst delivered again by the next poll: reported as a duplicate
// at the copy's offset, the copy not used; a burst overlapping the previous
// one (ends 10 ms after it): reported as an overlap, not used.
TEST(DecodeImu, DuplicateAndOverlappingBursts) {
  SynthSpec spec;
  const SynthLog truth = MakeSynthLog(spec);
  const DecodedImu full = Decode(Reparse(truth.records));
  std::vector<KdiRecord> recs = truth.records;
  // Pick k whose newest accel burst is young enough that a copy still passes
  // the age check in poll k + 1 (age + 1/24 s <= 2 x 35.4 ms).
  size_t k = 1;
  for (; k + 2 < recs.size(); ++k) {
    const int j = NewestOf(recs[k], 0);
    if (j < 0 || NewestOf(recs[k + 1], 0) < 0) continue;
    const int age = uint16_t(recs[k].poll_ticks - recs[k].bursts[size_t(j)].ticks);
    if (age + 6250 < 2 * 5300) break;
  }
  ASSERT_LT(k + 2, recs.size());
  const KdiBurst copy = recs[k].bursts[size_t(NewestOf(recs[k], 0))];
  recs[k + 1].bursts.insert(recs[k + 1].bursts.begin(), copy);
  // Overlap in record k + 10: a gyro burst 10 ms after the previous gyro burst.
  const size_t m = k + 10;
  int prev_rec = int(m) - 1;
  while (NewestOf(recs[size_t(prev_rec)], 1) < 0) --prev_rec;
  KdiBurst over = recs[size_t(prev_rec)].bursts[size_t(NewestOf(recs[size_t(prev_rec)], 1))];
  over.ticks = uint16_t(over.ticks + 1500);
  over.raw[0][2] = 99;
  recs[m].bursts.insert(recs[m].bursts.begin(), over);
  const KdiLog log = Reparse(recs);
  const DecodedImu d = Decode(log);
  EXPECT_EQ(d.report.duplicate_bursts, 1);
  EXPECT_EQ(d.report.overlapping_bursts, 1);
  EXPECT_EQ(d.report.age_check_failures, 0);
  ASSERT_EQ(d.report.rejected.size(), 2u);
  EXPECT_EQ(d.report.rejected[0].offset, log.records[k + 1].bursts[0].offset);
  EXPECT_NE(d.report.rejected[0].reason.find("duplicate"), std::string::npos);
  EXPECT_EQ(d.report.rejected[1].offset, log.records[m].bursts[0].offset);
  EXPECT_NE(d.report.rejected[1].reason.find("overlap"), std::string::npos);
  // The streams equal the undamaged decode.
  ASSERT_EQ(d.accel.size(), full.accel.size());
  ASSERT_EQ(d.gyro.size(), full.gyro.size());
  for (size_t i = 0; i < d.accel.size(); ++i) EXPECT_EQ(d.accel[i].t_ns, full.accel[i].t_ns);
  for (size_t i = 0; i < d.gyro.size(); ++i) EXPECT_EQ(d.gyro[i].t_ns, full.gyro[i].t_ns);
  EXPECT_TRUE(d.report.burst_gaps.empty());
}

TEST(DecodeImu, AgeBoundOptionIsUsed) {
  SynthSpec spec;
  const SynthLog truth = MakeSynthLog(spec);
  DecodeOptions strict;
  strict.max_newest_age_s = 0.010;  // most newest bursts are older than this
  const DecodedImu d = Decode(Reparse(truth.records), 24.0, strict);
  EXPECT_GT(d.report.age_check_failures, 10);
  for (const RejectedBurst& r : d.report.rejected) EXPECT_GT(r.age_s, 0.010);
}

TEST(DecodeImu, Errors) {
  SynthSpec spec;
  const SynthLog truth = MakeSynthLog(spec);
  const KdiLog log = Reparse(truth.records, "shot/kdi.bin");
  for (double fps : {0.0, -24.0, std::nan("")}) {
    auto d = DecodeImu(log, IdentityK61(), fps);
    ASSERT_FALSE(d.ok());
    EXPECT_EQ(d.error().rfind("shot/kdi.bin: ", 0), 0u) << d.error();
  }
  // Two polls with the same timestamp cannot be unwrapped.
  std::vector<KdiRecord> recs = truth.records;
  recs[31].poll_ticks = recs[30].poll_ticks;
  const KdiLog bad = Reparse(recs, "shot/kdi.bin");
  auto d = DecodeImu(bad, IdentityK61(), 24.0);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().find("shot/kdi.bin: byte " + std::to_string(bad.records[31].offset) + ":"),
            std::string::npos)
      << d.error();
}

TEST(DecodeImu, ShotFolderErrorsNameTheFile) {
  const std::string dir = testing::ScratchDir("imudec_shot_errors");
  auto d = DecodeShotImu(dir);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().find(dir + "/shot.json"), std::string::npos) << d.error();
  // A complete shot folder but without kdi.bin.
  for (const char* f : {"shot.json", "lens_k61.bin"}) {
    std::filesystem::copy_file(SampleShot("handheld_48") + "/" + f, dir + "/" + f);
  }
  d = DecodeShotImu(dir);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().find(dir + "/kdi.bin"), std::string::npos) << d.error();
  std::filesystem::copy_file(SampleShot("handheld_48") + "/kdi.bin", dir + "/kdi.bin");
  d = DecodeShotImu(dir);
  EXPECT_TRUE(d.ok()) << d.error();
}

TEST(DecodeImu, PollAndFrameTimeLookup) {
  SynthSpec spec;
  const SynthLog truth = MakeSynthLog(spec);
  std::vector<KdiRecord> recs = truth.records;
  recs.erase(recs.begin() + 10, recs.begin() + 12);  // frames 1011, 1012
  const DecodedImu d = Decode(Reparse(recs));
  EXPECT_EQ(PollTimeNs(d, 1001), 0);
  EXPECT_EQ(PollTimeNs(d, 1010), KdiTicksToNs(truth.poll_ticks[9]));
  EXPECT_FALSE(PollTimeNs(d, 1011).has_value());
  EXPECT_FALSE(PollTimeNs(d, 1000).has_value());
  EXPECT_FALSE(PollTimeNs(d, 5000).has_value());
  // Interpolated between frames 1010 and 1013.
  const int64_t a = KdiTicksToNs(truth.poll_ticks[9]), b = KdiTicksToNs(truth.poll_ticks[12]);
  ASSERT_TRUE(FrameTimeNs(d, 1011).has_value());
  EXPECT_NEAR(double(*FrameTimeNs(d, 1011)), a + (b - a) / 3.0, 1.0);
  EXPECT_EQ(FrameTimeNs(d, 1013), b);
  EXPECT_FALSE(FrameTimeNs(d, 1000).has_value());
  EXPECT_FALSE(FrameTimeNs(d, 1001 + uint32_t(spec.frames)).has_value());
}

TEST(DecodeImu, ReportTextNamesEverything) {
  SynthSpec spec;
  const SynthLog truth = MakeSynthLog(spec);
  std::vector<KdiRecord> recs = truth.records;
  recs.erase(recs.begin() + 40, recs.begin() + 43);
  const DecodedImu d = Decode(Reparse(recs));
  const std::string text = FormatDecodeReport(d);
  for (const char* s : {"polls:", "frames 1001 .. 1120", "dropped polls:  3", "accel:", "gyro:",
                        "rate mean", "burst gaps:     2", "age-check failures: 0"})
    EXPECT_NE(text.find(s), std::string::npos) << s << "\n" << text;
}

}  // namespace
}  // namespace pt
