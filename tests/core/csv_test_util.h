// Shared by the tests of core/'s file readers: a scratch folder per test
// under the build tree and a file written into it.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

namespace pt::testing {

// PT_BINARY_DIR/test_scratch/core_<name>/, emptied.
inline std::string ScratchDir(const std::string& name) {
  const std::filesystem::path p =
      std::filesystem::path(PT_BINARY_DIR) / "test_scratch" / ("core_" + name);
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

// Writes `text` to dir/name and returns the path.
inline std::string WriteFile(const std::string& dir, const std::string& name,
                             const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

}  // namespace pt::testing
