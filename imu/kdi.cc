#include "imu/kdi.h"

#include <cstring>
#include <sstream>
#include <stdexcept>

#include "core/binary_io.h"

namespace pt {

namespace {

Result<KdiLog> Fail(const std::string& path, size_t offset, const std::string& what) {
  std::ostringstream s;
  s << path << ": byte " << offset << ": " << what;
  return Result<KdiLog>::Fail(s.str());
}

std::string HexMagic(const uint8_t* data, size_t n) {
  std::ostringstream s;
  for (size_t i = 0; i < n; ++i) {
    const uint8_t c = data[i];
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      s << char(c);
    } else {
      static const char* kHex = "0123456789abcdef";
      s << "\\x" << kHex[c >> 4] << kHex[c & 15];
    }
  }
  return s.str();
}

}  // namespace

Result<KdiLog> ParseKdiLog(const uint8_t* data, size_t size, const std::string& path) {
  KdiLog log;
  log.path = path;
  log.file_size = size;
  if (size < kKdiMagicSize || std::memcmp(data, kKdiMagic, kKdiMagicSize) != 0) {
    const size_t n = size < kKdiMagicSize ? size : kKdiMagicSize;
    return Fail(path, 0,
                "bad magic '" + HexMagic(data, n) + "' (" + std::to_string(size) +
                    " bytes in file), expected 'KDILOG1\\x0a'");
  }
  // A generous guess: most records carry two bursts.
  log.records.reserve((size - kKdiMagicSize) /
                          (kKdiRecordHeaderSize + kKdiResponseFixedSize + 2 * kKdiBurstSize) +
                      1);
  size_t off = kKdiMagicSize;
  while (off < size) {
    const size_t remaining = size - off;
    auto truncated = [&](const std::string& what) {
      log.truncated_tail = true;
      log.truncated_offset = off;
      log.truncated_bytes = remaining;
      log.truncated_what = what;
    };
    if (remaining < kKdiRecordHeaderSize) {
      truncated("record header cut short: " + std::to_string(remaining) + " of " +
                std::to_string(kKdiRecordHeaderSize) + " bytes");
      break;
    }
    const uint8_t* p = data + off;
    const uint32_t frame = LoadU32(p);
    const uint16_t len = LoadU16(p + 4);
    if (len < kKdiResponseFixedSize) {
      return Fail(path, off + 4,
                  "record of frame " + std::to_string(frame) + ": length field L = " +
                      std::to_string(len) + " < 10 (the fixed part of a Kdi response)");
    }
    const size_t body = off + kKdiRecordHeaderSize;
    const size_t body_avail = size - body;
    if (body_avail < kKdiResponseFixedSize) {
      // Cannot read N: the length field cannot be checked.
      truncated("record of frame " + std::to_string(frame) +
                " cut short: " + std::to_string(body_avail) + " of " + std::to_string(len) +
                " response bytes present");
      break;
    }
    const uint8_t* r = data + body;
    const uint8_t n_bursts = r[9];
    const size_t expected = kKdiResponseFixedSize + kKdiBurstSize * n_bursts;
    if (len != expected) {
      return Fail(path, off + 4,
                  "record of frame " + std::to_string(frame) + ": length field L = " +
                      std::to_string(len) + " but N = " + std::to_string(n_bursts) +
                      " bursts need L = 10 + 51 N = " + std::to_string(expected));
    }
    if (!log.records.empty() && frame <= log.records.back().frame) {
      return Fail(path, off,
                  "frame number " + std::to_string(frame) + " does not increase (previous " +
                      std::to_string(log.records.back().frame) + " at byte " +
                      std::to_string(log.records.back().offset) + ")");
    }
    if (body_avail < len) {
      truncated("record of frame " + std::to_string(frame) +
                " cut short: " + std::to_string(body_avail) + " of " + std::to_string(len) +
                " response bytes present");
      break;
    }
    KdiRecord rec;
    rec.frame = frame;
    rec.offset = off;
    rec.seq = r[0];
    rec.poll_ticks = LoadU16(r + 1);
    for (int a = 0; a < 3; ++a) rec.mag_raw[a] = LoadI16(r + 3 + 2 * a);
    rec.bursts.resize(n_bursts);
    for (size_t b = 0; b < n_bursts; ++b) {
      const size_t boff = body + kKdiResponseFixedSize + kKdiBurstSize * b;
      const uint8_t* q = data + boff;
      KdiBurst& burst = rec.bursts[b];
      burst.offset = boff;
      burst.sensor = q[0];
      if (burst.sensor > 1) {
        return Fail(path, boff,
                    "record of frame " + std::to_string(frame) + ", burst " +
                        std::to_string(b + 1) + " of " + std::to_string(n_bursts) +
                        ": unknown sensor type " + std::to_string(burst.sensor) +
                        " (0 accelerometer, 1 gyro)");
      }
      burst.ticks = LoadU16(q + 1);
      const uint8_t* s = q + 3;
      for (int i = 0; i < kKdiSamplesPerBurst; ++i)
        for (int a = 0; a < 3; ++a) burst.raw[i][a] = LoadI16(s + 6 * i + 2 * a);
    }
    log.records.push_back(std::move(rec));
    off = body + len;
  }
  return log;
}

Result<KdiLog> ReadKdiLog(const std::string& path) {
  auto bytes = ReadFileBytes(path);
  if (!bytes.ok()) return Result<KdiLog>::Fail(bytes.error());
  return ParseKdiLog(bytes->data(), bytes->size(), path);
}

void AppendKdiRecord(std::vector<uint8_t>& out, const KdiRecord& record) {
  if (record.bursts.size() > 255) {
    throw std::invalid_argument("AppendKdiRecord: " + std::to_string(record.bursts.size()) +
                                " bursts, at most 255 fit the u8 count");
  }
  AppendU32(out, record.frame);
  AppendU16(out, uint16_t(kKdiResponseFixedSize + kKdiBurstSize * record.bursts.size()));
  AppendU8(out, record.seq);
  AppendU16(out, record.poll_ticks);
  for (int a = 0; a < 3; ++a) AppendI16(out, record.mag_raw[a]);
  AppendU8(out, uint8_t(record.bursts.size()));
  for (const KdiBurst& b : record.bursts) {
    AppendU8(out, b.sensor);
    AppendU16(out, b.ticks);
    for (int i = 0; i < kKdiSamplesPerBurst; ++i)
      for (int a = 0; a < 3; ++a) AppendI16(out, b.raw[i][a]);
  }
}

std::vector<uint8_t> SerializeKdiLog(const std::vector<KdiRecord>& records) {
  std::vector<uint8_t> out(kKdiMagic, kKdiMagic + kKdiMagicSize);
  for (const KdiRecord& r : records) AppendKdiRecord(out, r);
  return out;
}

}  // namespace pt
