// Reading kdi.bin, the log of a shot's Kdi responses
// (../shared/spec/FORMATS.md "kdi.bin"; seed section 3.1).
//
// File: the 8-byte magic "KDILOG1\n", then records until the end of the file:
//   u32 frame (video frame of the poll), u16 L, then L bytes of response:
//   u8 seq, u16 poll ticks (150 kHz), i16 x3 magnetometer raw, u8 N,
//   N bursts of 51 bytes: u8 sensor (0 accel, 1 gyro), u16 ticks of the
//   burst's LAST sample, 8 samples x (x, y, z) i16, sample-major.
// All little-endian. L must equal 10 + 51 N.
//
// Errors (the reader stops; the message names the file and the byte offset):
// bad magic, L < 10, L != 10 + 51 N, unknown sensor type, frame numbers not
// strictly increasing. A truncated LAST record (the file ends inside the
// record header or inside a response whose length field is consistent with
// its burst count) is reported in KdiLog::truncated_tail and skipped; every
// record before it is returned. Never crashes on any input.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/result.h"

namespace pt {

constexpr char kKdiMagic[] = "KDILOG1\n";  // 8 bytes, no terminator in the file
constexpr size_t kKdiMagicSize = 8;
constexpr size_t kKdiRecordHeaderSize = 6;  // u32 frame + u16 L
constexpr size_t kKdiResponseFixedSize = 10;
constexpr size_t kKdiBurstSize = 51;
constexpr int kKdiSamplesPerBurst = 8;
constexpr double kKdiTickHz = 150000.0;      // poll and burst clock
constexpr int64_t kKdiTicksPerWrap = 65536;  // 16-bit: 0.436907 s

enum class KdiSensor : uint8_t { kAccel = 0, kGyro = 1 };

struct KdiBurst {
  uint8_t sensor = 0;  // 0 accelerometer, 1 gyro
  uint16_t ticks = 0;  // timestamp of the LAST (8th) sample, 150 kHz, wraps
  std::array<std::array<int16_t, 3>, 8> raw{};  // raw[i] = sample i (x, y, z)
  size_t offset = 0;                            // byte offset of the burst's first byte in the file
};

struct KdiRecord {
  uint32_t frame = 0;                // video frame number at which the poll was sent
  uint8_t seq = 0;                   // sequence number, +1 per poll (mod 256)
  uint16_t poll_ticks = 0;           // poll receive time, 150 kHz, wraps
  std::array<int16_t, 3> mag_raw{};  // magnetometer sample at the poll
  std::vector<KdiBurst> bursts;      // in file order
  size_t offset = 0;                 // byte offset of the record (its u32 frame) in the file
};

struct KdiLog {
  std::string path;  // the name errors and reports use
  size_t file_size = 0;
  std::vector<KdiRecord> records;
  // A truncated last record (reported, skipped).
  bool truncated_tail = false;
  size_t truncated_offset = 0;  // where the truncated record starts
  size_t truncated_bytes = 0;   // bytes present from there to the end of file
  std::string truncated_what;   // human-readable description
};

// Decodes a whole kdi.bin image from memory; `path` only names it in errors.
Result<KdiLog> ParseKdiLog(const uint8_t* data, size_t size, const std::string& path);
inline Result<KdiLog> ParseKdiLog(const std::vector<uint8_t>& bytes, const std::string& path) {
  return ParseKdiLog(bytes.data(), bytes.size(), path);
}
// Reads and decodes a kdi.bin file.
Result<KdiLog> ReadKdiLog(const std::string& path);

// Serialises records as a kdi.bin image (magic + records; L = 10 + 51 N).
// The offsets stored in the records are ignored. For tests and tools.
std::vector<uint8_t> SerializeKdiLog(const std::vector<KdiRecord>& records);
void AppendKdiRecord(std::vector<uint8_t>& out, const KdiRecord& record);

}  // namespace pt
