// Shared by the libFuzzer harnesses (fuzz/*_fuzz.cc): the readers take file
// paths, so each input is written to a file in a per-process scratch folder
// under $TMPDIR (never anywhere else) and read back through the real reader.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace pt::fuzz {

// $TMPDIR/pupiltrack_fuzz_<pid>/, created once.
inline const std::string& ScratchDir() {
  static const std::string dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::filesystem::path p = std::filesystem::path(tmp && *tmp ? tmp : "/tmp") /
                              ("pupiltrack_fuzz_" + std::to_string(getpid()));
    std::filesystem::create_directories(p);
    return p.string();
  }();
  return dir;
}

// Writes the input to ScratchDir()/name and returns the path.
inline std::string WriteInput(const uint8_t* data, size_t size, const std::string& name) {
  const std::string path = ScratchDir() + "/" + name;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

// A reader must either succeed or give an error naming the file: an empty
// message or one without the path is a finding (abort -> libFuzzer crash).
template <class R>
void ExpectNamedError(const R& r, const std::string& path) {
  if (r.ok()) return;
  const std::string name = std::filesystem::path(path).filename().string();
  if (r.error().empty() || r.error().find(name) == std::string::npos) {
    std::fprintf(stderr, "error does not name the file: '%s'\n", r.error().c_str());
    std::abort();
  }
}

}  // namespace pt::fuzz
