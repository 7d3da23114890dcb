// kdi.bin reader: layout, every malformed case FORMATS.md names (error names
// the file and the right byte offset), the truncated last record, and a
// randomised corruption loop (never a crash).
#include "imu/kdi.h"

#include <gtest/gtest.h>

#include <random>

#include "core/binary_io.h"
#include "imu/decode.h"
#include "imu_test_util.h"

namespace pt {
namespace {

using testing::SampleShot;

std::vector<uint8_t> SampleBytes(const std::string& shot = "cooke_example") {
  auto b = ReadFileBytes(SampleShot(shot) + "/kdi.bin");
  EXPECT_TRUE(b.ok()) << b.error();
  return b.ok() ? b.value() : std::vector<uint8_t>{};
}

KdiLog SampleLog() {
  auto log = ParseKdiLog(SampleBytes(), "kdi.bin");
  EXPECT_TRUE(log.ok()) << log.error();
  return log.value();
}

// The error must name the file and contain "byte <offset>:".
void ExpectErrorAt(const Result<KdiLog>& r, const std::string& file, size_t offset,
                   const std::string& what) {
  ASSERT_FALSE(r.ok()) << "expected an error at byte " << offset;
  const std::string& e = r.error();
  EXPECT_EQ(e.rfind(file + ": ", 0), 0u) << e;
  EXPECT_NE(e.find("byte " + std::to_string(offset) + ":"), std::string::npos) << e;
  EXPECT_NE(e.find(what), std::string::npos) << e;
}

TEST(KdiReader, LayoutOfHandBuiltRecord) {
  // One record built byte by byte from FORMATS.md.
  std::vector<uint8_t> b = {'K', 'D', 'I', 'L', 'O', 'G', '1', '\n'};
  AppendU32(b, 77);            // frame
  AppendU16(b, 10 + 51 * 1);   // L
  AppendU8(b, 200);            // seq
  AppendU16(b, 0xBEEF);        // poll ticks
  AppendI16(b, -1);            // mag x
  AppendI16(b, 2);             // mag y
  AppendI16(b, -32768);        // mag z
  AppendU8(b, 1);              // N
  AppendU8(b, 1);              // gyro
  AppendU16(b, 0x1234);        // burst ticks
  for (int i = 0; i < 8; ++i)  // sample-major: x, y, z of sample i
    for (int a = 0; a < 3; ++a) AppendI16(b, int16_t(100 * i + a - 400));
  auto log = ParseKdiLog(b, "x.bin");
  ASSERT_TRUE(log.ok()) << log.error();
  ASSERT_EQ(log->records.size(), 1u);
  const KdiRecord& r = log->records[0];
  EXPECT_EQ(r.frame, 77u);
  EXPECT_EQ(r.seq, 200);
  EXPECT_EQ(r.poll_ticks, 0xBEEF);
  EXPECT_EQ(r.mag_raw[0], -1);
  EXPECT_EQ(r.mag_raw[1], 2);
  EXPECT_EQ(r.mag_raw[2], -32768);
  EXPECT_EQ(r.offset, 8u);
  ASSERT_EQ(r.bursts.size(), 1u);
  EXPECT_EQ(r.bursts[0].sensor, 1);
  EXPECT_EQ(r.bursts[0].ticks, 0x1234);
  EXPECT_EQ(r.bursts[0].offset, 8u + 6 + 10);
  for (int i = 0; i < 8; ++i)
    for (int a = 0; a < 3; ++a) EXPECT_EQ(r.bursts[0].raw[size_t(i)][a], 100 * i + a - 400);
  EXPECT_FALSE(log->truncated_tail);
  EXPECT_EQ(SerializeKdiLog(log->records), b);
}

TEST(KdiReader, SerializeRoundTripsSampleShots) {
  for (const char* shot : {"cooke_example", "handheld_48"}) {
    const auto bytes = SampleBytes(shot);
    auto log = ParseKdiLog(bytes, "kdi.bin");
    ASSERT_TRUE(log.ok()) << log.error();
    EXPECT_EQ(SerializeKdiLog(log->records), bytes) << shot;
  }
}

TEST(KdiReader, EmptyLogAfterMagicIsValidButDecodeFails) {
  const std::vector<uint8_t> b(kKdiMagic, kKdiMagic + kKdiMagicSize);
  auto log = ParseKdiLog(b, "k.bin");
  ASSERT_TRUE(log.ok());
  EXPECT_TRUE(log->records.empty());
  auto d = DecodeImu(log.value(), K61Calibration{}, 24.0);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.error().rfind("k.bin: ", 0), 0u) << d.error();
}

TEST(KdiReader, BadMagic) {
  auto b = SampleBytes();
  b[6] = '2';
  ExpectErrorAt(ParseKdiLog(b, "shot/kdi.bin"), "shot/kdi.bin", 0, "bad magic");
  b = SampleBytes();
  b[7] = '\r';  // the newline byte is part of the magic
  ExpectErrorAt(ParseKdiLog(b, "shot/kdi.bin"), "shot/kdi.bin", 0, "bad magic");
  ExpectErrorAt(ParseKdiLog(std::vector<uint8_t>{'K', 'D'}, "k.bin"), "k.bin", 0, "bad magic");
  ExpectErrorAt(ParseKdiLog(std::vector<uint8_t>{}, "k.bin"), "k.bin", 0, "bad magic");
}

TEST(KdiReader, ReadKdiLogNamesMissingFile) {
  auto r = ReadKdiLog("/nonexistent/dir/kdi.bin");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("/nonexistent/dir/kdi.bin"), std::string::npos) << r.error();
}

TEST(KdiReader, WrongLengthField) {
  const KdiLog good = SampleLog();
  for (size_t k : {size_t(0), size_t(5), good.records.size() - 2}) {
    auto b = SampleBytes();
    const size_t off = good.records[k].offset;
    const uint16_t len = LoadU16(b.data() + off + 4);
    for (int delta : {+1, -1, +51, -51}) {
      if (int(len) + delta < 10) continue;
      auto c = b;
      const uint16_t bad = uint16_t(len + delta);
      c[off + 4] = uint8_t(bad & 0xff);
      c[off + 5] = uint8_t(bad >> 8);
      ExpectErrorAt(ParseKdiLog(c, "kdi.bin"), "kdi.bin", off + 4, "length field");
    }
  }
}

TEST(KdiReader, LengthBelowFixedPart) {
  const KdiLog good = SampleLog();
  auto b = SampleBytes();
  const size_t off = good.records[3].offset;
  b[off + 4] = 9;
  b[off + 5] = 0;
  ExpectErrorAt(ParseKdiLog(b, "kdi.bin"), "kdi.bin", off + 4, "< 10");
}

TEST(KdiReader, BurstCountDisagreesWithLength) {
  // Changing N (not L) is the same inconsistency, reported at the L field.
  const KdiLog good = SampleLog();
  auto b = SampleBytes();
  const size_t off = good.records[7].offset;
  b[off + 6 + 9] = uint8_t(b[off + 6 + 9] + 1);
  ExpectErrorAt(ParseKdiLog(b, "kdi.bin"), "kdi.bin", off + 4, "L = 10 + 51 N");
}

TEST(KdiReader, UnknownSensorType) {
  const KdiLog good = SampleLog();
  for (size_t k : {size_t(0), size_t(100)}) {
    for (size_t j = 0; j < good.records[k].bursts.size(); ++j) {
      auto b = SampleBytes();
      const size_t boff = good.records[k].bursts[j].offset;
      for (uint8_t bad : {uint8_t(2), uint8_t(255)}) {
        b[boff] = bad;
        ExpectErrorAt(ParseKdiLog(b, "kdi.bin"), "kdi.bin", boff, "unknown sensor type");
      }
    }
  }
}

TEST(KdiReader, FrameNumbersMustIncrease) {
  const KdiLog good = SampleLog();
  auto records = good.records;
  records[10].frame = records[9].frame;  // equal
  ExpectErrorAt(ParseKdiLog(SerializeKdiLog(records), "kdi.bin"), "kdi.bin",
                good.records[10].offset, "does not increase");
  records = good.records;
  records[200].frame = records[199].frame - 5;  // decreasing
  ExpectErrorAt(ParseKdiLog(SerializeKdiLog(records), "kdi.bin"), "kdi.bin",
                good.records[200].offset, "does not increase");
}

// A truncated LAST record is reported and skipped; everything before it is
// decoded. Cut at every byte of the last record.
TEST(KdiReader, TruncatedLastRecordIsReportedAndSkipped) {
  const auto bytes = SampleBytes();
  const KdiLog good = SampleLog();
  const KdiRecord& last = good.records.back();
  for (size_t cut = last.offset + 1; cut < bytes.size(); ++cut) {
    std::vector<uint8_t> b(bytes.begin(), bytes.begin() + long(cut));
    auto log = ParseKdiLog(b, "kdi.bin");
    ASSERT_TRUE(log.ok()) << "cut at " << cut << ": " << log.error();
    EXPECT_TRUE(log->truncated_tail);
    EXPECT_EQ(log->truncated_offset, last.offset);
    EXPECT_EQ(log->truncated_bytes, cut - last.offset);
    ASSERT_EQ(log->records.size(), good.records.size() - 1);
    EXPECT_EQ(log->records.back().offset, good.records[good.records.size() - 2].offset);
  }
  // And the decoder reports it, with everything else decoded.
  std::vector<uint8_t> b(bytes.begin(), bytes.begin() + long(last.offset + 20));
  auto log = ParseKdiLog(b, "kdi.bin");
  ASSERT_TRUE(log.ok());
  auto full = DecodeImu(good, K61Calibration{}, 24.0);
  auto cut = DecodeImu(log.value(), K61Calibration{}, 24.0);
  ASSERT_TRUE(full.ok() && cut.ok());
  EXPECT_TRUE(cut->report.truncated_tail);
  EXPECT_EQ(cut->report.truncated_offset, last.offset);
  EXPECT_EQ(cut->report.skipped_records, 1);
  EXPECT_EQ(cut->polls.size(), full->polls.size() - 1);
  bool warned = false;
  for (const auto& w : cut->report.warnings)
    warned |= w.find("byte " + std::to_string(last.offset)) != std::string::npos;
  EXPECT_TRUE(warned);
  size_t last_bursts[2] = {0, 0};
  for (const KdiBurst& kb : last.bursts) ++last_bursts[kb.sensor];
  EXPECT_EQ(cut->accel.size(), full->accel.size() - 8 * last_bursts[0]);
  EXPECT_EQ(cut->gyro.size(), full->gyro.size() - 8 * last_bursts[1]);
}

// A record cut short in the MIDDLE of the file is not a truncated tail: the
// next bytes are read as a record and fail (here: the length check).
TEST(KdiReader, MissingBytesInTheMiddleAreAnError) {
  const auto bytes = SampleBytes();
  const KdiLog good = SampleLog();
  for (size_t k : {size_t(1), size_t(50), size_t(120)}) {
    auto b = bytes;
    const size_t off = good.records[k].offset;
    b.erase(b.begin() + long(off + 30), b.begin() + long(off + 40));
    auto r = ParseKdiLog(b, "kdi.bin");
    ASSERT_FALSE(r.ok()) << "10 bytes missing in record " << k << " went unnoticed";
    EXPECT_EQ(r.error().rfind("kdi.bin: byte ", 0), 0u) << r.error();
  }
}

// Flip random bytes of a valid file (and cut it at random lengths): the
// reader and the decoder return an error or a report, never crash, and any
// success still satisfies the format's invariants.
TEST(KdiReader, RandomCorruptionNeverCrashes) {
  const auto bytes = SampleBytes();
  std::mt19937 rng(12345);
  int errors = 0, ok = 0;
  for (int trial = 0; trial < 200; ++trial) {
    auto b = bytes;
    const int flips = 1 + int(rng() % 8);
    for (int f = 0; f < flips; ++f) b[rng() % b.size()] ^= uint8_t(1 + rng() % 255);
    if (trial % 4 == 3) b.resize(rng() % b.size());
    auto log = ParseKdiLog(b, "kdi.bin");
    if (!log.ok()) {
      ++errors;
      EXPECT_EQ(log.error().rfind("kdi.bin: byte ", 0), 0u) << log.error();
      continue;
    }
    ++ok;
    for (size_t k = 1; k < log->records.size(); ++k)
      ASSERT_GT(log->records[k].frame, log->records[k - 1].frame);
    for (const auto& r : log->records)
      for (const auto& kb : r.bursts) ASSERT_LE(kb.sensor, 1);
    auto d = DecodeImu(log.value(), K61Calibration{}, 24.0);
    if (d.ok()) {
      for (const auto* s : {&d->accel, &d->gyro, &d->mag})
        for (size_t i = 1; i < s->size(); ++i) ASSERT_LE((*s)[i - 1].t_ns, (*s)[i].t_ns);
    } else {
      EXPECT_EQ(d.error().rfind("kdi.bin: ", 0), 0u) << d.error();
    }
  }
  EXPECT_GT(errors, 0);
  EXPECT_GT(ok, 0);
}

}  // namespace
}  // namespace pt
