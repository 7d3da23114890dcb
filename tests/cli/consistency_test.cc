// The things every command does the same way (issue 15, "the small things a
// new user tripped on"): `pupiltrack --help` is a short list, one line per
// command, with the details in each command's own --help; every output is
// `-o, --output`; every command that runs on worker threads takes the same
// `--threads` (default, range, help text).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/cli/cli_test_util.h"

namespace {

namespace fs = std::filesystem;
using pt::cli_test::Pupiltrack;
using pt::cli_test::RunResult;

const std::vector<std::string> kCommands = {"demo",       "imu",   "lens",  "solve",
                                            "vignette",   "devignette", "stmap", "track",
                                            "synth",      "eval",  "export"};

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

// The "Subcommands:" section of `pupiltrack --help`: name -> its line(s).
std::map<std::string, std::vector<std::string>> CommandList(const std::string& help) {
  std::map<std::string, std::vector<std::string>> list;
  bool in_list = false;
  std::string current;
  for (const std::string& l : Lines(help)) {
    if (l == "Subcommands:") {
      in_list = true;
      continue;
    }
    if (!in_list || l.empty()) continue;
    std::smatch m;
    if (std::regex_match(l, m, std::regex("  (\\S+) +\\S.*"))) {
      current = m[1];
      list[current].push_back(l);
    } else if (!current.empty()) {
      list[current].push_back(l);  // a continuation line
    }
  }
  return list;
}

TEST(CliConsistency, TopLevelHelpIsAShortList) {
  const RunResult r = Pupiltrack("--help");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto list = CommandList(r.output);
  for (const std::string& c : kCommands) {
    SCOPED_TRACE(c);
    ASSERT_EQ(list.count(c), 1u) << r.output;
    ASSERT_EQ(list.at(c).size(), 1u) << "more than one line for " << c << ":\n" << r.output;
    EXPECT_LE(list.at(c)[0].size(), 100u) << list.at(c)[0];
  }
  EXPECT_EQ(list.size(), kCommands.size()) << r.output;
  EXPECT_LE(Lines(r.output).size(), 30u) << r.output;
  EXPECT_NE(r.output.find("pupiltrack COMMAND --help"), std::string::npos) << r.output;
}

// Each command's own --help opens with the summary of the list, then its
// details (which the list no longer shows).
TEST(CliConsistency, CommandHelpKeepsItsDetails) {
  const auto list = CommandList(Pupiltrack("--help").output);
  const std::map<std::string, std::string> detail = {
      {"demo", "Takes a few seconds."},
      {"imu", "Decisions: docs/imu_decoding.md."},
      {"lens", "Conventions: docs/lensmodel.md."},
      {"solve", "Exit code: 0 the solve is good"},
      {"vignette", "Conventions: docs/shading.md."},
      {"devignette", "Integer outputs are rounded to nearest"},
      {"stmap", "Conventions and the exact pixel mapping: docs/stmap.md."},
      {"track", "Details: docs/tracker.md."},
      {"synth", "Scenarios:\n  cooke_example: "},  // scripts/scenario_table.py reads it
      {"eval", "docs/eval.md"},
      {"export", "Conventions: docs/exports.md."},
  };
  for (const std::string& c : kCommands) {
    SCOPED_TRACE(c);
    ASSERT_EQ(list.count(c), 1u);
    const std::string summary =
        std::regex_replace(list.at(c)[0], std::regex("^  \\S+ +"), std::string());
    const RunResult h = Pupiltrack(c + " --help");
    ASSERT_EQ(h.code, 0) << h.output;
    EXPECT_EQ(h.output.rfind(summary + "\n", 0), 0u) << "summary: " << summary << "\n" << h.output;
    EXPECT_NE(h.output.find(detail.at(c)), std::string::npos) << h.output;
    // The details come first, then the usage and the options.
    const size_t usage = h.output.find("Usage: pupiltrack " + c + " ");
    ASSERT_NE(usage, std::string::npos) << h.output;
    EXPECT_LT(h.output.find(detail.at(c)), usage) << h.output;
  }
}

// Every command that writes an output folder or file takes it as -o, --output
// (the demo's earlier --out still parses, out of --help).
TEST(CliConsistency, OutputIsDashOEverywhere) {
  for (const std::string& c : kCommands) {
    SCOPED_TRACE(c);
    const RunResult h = Pupiltrack(c + " --help");
    ASSERT_EQ(h.code, 0) << h.output;
    if (c != "lens") {
      EXPECT_NE(h.output.find("  -o,--output "), std::string::npos) << h.output;
    }
    // No other spelling of it in --help (--out, --out-dir, --output-dir, ...;
    // synth's --outliers is not an output).
    EXPECT_FALSE(std::regex_search(h.output, std::regex("--out(?![a-z])|--out-|--output[-_a-z]")))
        << h.output;
  }
  // --out is still the demo's output folder: a file there is refused by name
  // (exit 1), not an unknown option.
  const fs::path dir = pt::cli_test::Scratch("cli_consistency");
  const fs::path file = dir / "not_a_folder";
  std::ofstream(file) << "keep\n";
  const RunResult r = Pupiltrack("demo -q --out " + file.string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find(file.string() + ": exists and is not a folder"), std::string::npos)
      << r.output;
  std::ifstream in(file);
  std::string kept;
  std::getline(in, kept);
  EXPECT_EQ(kept, "keep");
}

}  // namespace
