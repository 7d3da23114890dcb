#include "core/binary_io.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace pt {

Result<std::vector<uint8_t>> ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return Result<std::vector<uint8_t>>::Fail(path + ": cannot open (" +
                                              std::strerror(errno) + ")");
  }
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
  if (in.bad()) return Result<std::vector<uint8_t>>::Fail(path + ": read error");
  return bytes;
}

Status WriteFileBytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status::Fail(path + ": cannot write (" + std::strerror(errno) + ")");
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  if (!out) return Status::Fail(path + ": write error");
  return Status::Ok();
}

Result<std::vector<float>> ReadFloat32File(const std::string& path,
                                           const std::vector<int>& allowed_counts) {
  auto bytes = ReadFileBytes(path);
  if (!bytes) return Result<std::vector<float>>::Fail(bytes.error());
  const size_t n = bytes->size();
  bool size_ok = false;
  for (int c : allowed_counts) size_ok |= (n == size_t(4 * c));
  if (!size_ok) {
    std::ostringstream msg;
    msg << path << ": " << n << " bytes, expected ";
    for (size_t i = 0; i < allowed_counts.size(); ++i) {
      if (i) msg << " or ";
      msg << 4 * allowed_counts[i] << " (" << allowed_counts[i] << " float32)";
    }
    return Result<std::vector<float>>::Fail(msg.str());
  }
  std::vector<float> v(n / 4);
  for (size_t i = 0; i < v.size(); ++i) {
    v[i] = LoadF32(bytes->data() + 4 * i);
    if (!std::isfinite(v[i])) {
      std::ostringstream msg;
      msg << path << ": value " << i + 1 << " (byte " << 4 * i << ") is not finite (" << v[i]
          << ")";
      return Result<std::vector<float>>::Fail(msg.str());
    }
  }
  return v;
}

Status WriteFloat32File(const std::string& path, const std::vector<float>& values) {
  std::vector<uint8_t> b;
  b.reserve(4 * values.size());
  for (float f : values) AppendF32(b, f);
  return WriteFileBytes(path, b);
}

}  // namespace pt
