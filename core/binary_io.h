// Little-endian binary helpers and float32 blob files (lens_k61.bin,
// lens_distortion.bin, lens_shading.bin; ../shared/spec/FORMATS.md).
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "core/result.h"

namespace pt {

// Reads a whole file. Error: "<path>: cannot open (<reason>)".
Result<std::vector<uint8_t>> ReadFileBytes(const std::string& path);
Status WriteFileBytes(const std::string& path, const std::vector<uint8_t>& bytes);

// Little-endian loads from a byte pointer (no alignment requirement).
inline uint16_t LoadU16(const uint8_t* p) { return uint16_t(p[0] | (uint16_t(p[1]) << 8)); }
inline int16_t LoadI16(const uint8_t* p) { return int16_t(LoadU16(p)); }
inline uint32_t LoadU32(const uint8_t* p) {
  return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24);
}
inline float LoadF32(const uint8_t* p) {
  const uint32_t u = LoadU32(p);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}
inline void AppendU8(std::vector<uint8_t>& b, uint8_t v) { b.push_back(v); }
inline void AppendU16(std::vector<uint8_t>& b, uint16_t v) {
  b.push_back(uint8_t(v & 0xff));
  b.push_back(uint8_t(v >> 8));
}
inline void AppendI16(std::vector<uint8_t>& b, int16_t v) { AppendU16(b, uint16_t(v)); }
inline void AppendU32(std::vector<uint8_t>& b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(uint8_t((v >> (8 * i)) & 0xff));
}
inline void AppendF32(std::vector<uint8_t>& b, float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  AppendU32(b, u);
}

// Reads a file of little-endian float32 values whose count must be one of
// `allowed_counts`. Errors name the file and, for a non-finite value, its
// 1-based value index and byte offset:
//   "lens_k61.bin: 176 bytes, expected 180 (45 float32)"
//   "lens_k61.bin: value 7 (byte 24) is not finite (nan)"
Result<std::vector<float>> ReadFloat32File(const std::string& path,
                                           const std::vector<int>& allowed_counts);
Status WriteFloat32File(const std::string& path, const std::vector<float>& values);

}  // namespace pt
