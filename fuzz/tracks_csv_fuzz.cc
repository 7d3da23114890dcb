// tracks.csv: its reader (core/tracks_csv.h) alone, then as the solve reads
// it, LoadSolverInput (solver/shot_input.cc: the reader with the image size,
// then the solve's own screening) with
// --no-imu, on a fixed shot (shot.json and lens_distortion.bin of the sample
// shot handheld_48 from this folder's corpora, and the first 4 rows of its
// frames.csv: a camera per frame is built at every load, so fewer frames
// mean more executions per second) and the fuzzed tracks file. Every
// observation it keeps must be finite.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/tracks_csv.h"
#include "fuzz/fuzz_util.h"
#include "solver/shot_input.h"

namespace fs = std::filesystem;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const fs::path corpus = fs::path(PT_FUZZ_DIR) / "corpus";
  const std::string dir = pt::fuzz::ScratchDir();
  fs::copy_file(corpus / "shot_json" / "handheld_48.json", dir + "/shot.json",
                fs::copy_options::overwrite_existing);
  fs::copy_file(corpus / "lens_distortion" / "handheld_48.bin", dir + "/lens_distortion.bin",
                fs::copy_options::overwrite_existing);
  std::ifstream in(corpus / "frames_csv" / "handheld_48.csv");
  std::ofstream out(dir + "/frames.csv");
  std::string line;
  for (int i = 0; i < 5 && std::getline(in, line); ++i) out << line << "\n";  // header + 4 frames
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = pt::fuzz::WriteInput(data, size, "tracks.csv");
  auto rows = pt::ReadTracksCsv(path);
  pt::fuzz::ExpectNamedError(rows, path);
  if (rows.ok()) {
    for (const auto& r : *rows)
      if (!r.uv.allFinite() || r.line < 2) __builtin_trap();
  }
  pt::SolverInputOptions o;
  o.load_imu = false;
  o.tracks_path = path;
  auto in = pt::LoadSolverInput(pt::fuzz::ScratchDir(), o);
  if (!in.ok()) {
    if (in.error().empty()) __builtin_trap();
    return 0;
  }
  for (const auto& ob : in->observations)
    if (!ob.uv.allFinite()) __builtin_trap();
  return 0;
}
