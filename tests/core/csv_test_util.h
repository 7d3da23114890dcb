// Shared by the tests of core/'s file readers: a scratch folder per test
// under the build tree, a file written into it, and a table of bad files
// each of which must be an error naming the file and saying what is wrong.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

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

// A file the reader must refuse: written as dir/<name>.csv from `text`; the
// error must name that path and contain `says` (the line, the column, what).
struct BadFile {
  std::string name, text, says;
};

// Reads each bad file with `read` (path -> Result) and checks its error.
template <class ReadFn>
void ExpectErrorsNameFileAndLine(const std::string& dir, const std::vector<BadFile>& cases,
                                 ReadFn read) {
  for (const BadFile& b : cases) {
    const std::string path = WriteFile(dir, b.name + ".csv", b.text);
    auto r = read(path);
    ASSERT_FALSE(r.ok()) << b.name;
    EXPECT_NE(r.error().find(path), std::string::npos) << r.error();
    EXPECT_NE(r.error().find(b.says), std::string::npos) << b.name << ": " << r.error();
  }
}

}  // namespace pt::testing
