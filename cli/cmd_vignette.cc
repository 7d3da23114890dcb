// pupiltrack vignette SHOT --frame N -o FILE.exr: the shading model's
// vignetting map v at one frame, as a 32-bit float EXR.
#include <algorithm>
#include <iostream>
#include <memory>
#include <string>

#include "cli/command.h"
#include "imageio/image_io.h"
#include "lensmodel/frame_vignetting.h"
#include "lensmodel/shading.h"

namespace {

struct VignetteArgs {
  std::string shot;
  long long frame = 0;
  std::string output;
  double tstop = 0;  // 0: the frame's T-stop from frames.csv
  int threads = pt::cli::kDefaultThreads;
};

void Setup(CLI::App& app) {
  auto args = std::make_shared<VignetteArgs>();
  CLI::App* cmd = pt::cli::AddCommand(
      app, "vignette", "Write the lens's vignetting map at a frame (float EXR)",
      "Write the lens's vignetting map v (seed sections 8-10) at one frame as a 32-bit\n"
      "float EXR with v in R, G and B: the light at each pixel relative to the lens\n"
      "centre with the iris stopped down (1 = no falloff). Multiply a CG render by it\n"
      "to match the plate's shading; divide the plate by it to flatten it (see\n"
      "'pupiltrack devignette'). Reads shot.json (image size, pixel pitch, lens type),\n"
      "lens_shading.bin (12 spherical / 19 anamorphic KKi values), lens_distortion.bin\n"
      "and the frame's row of frames.csv: the focus gives the lens centre (cx, cy), the\n"
      "T-stop the iris a = 1 / T. Position x is the distance from the lens centre in\n"
      "mm over r0 (spherical) or w0 / 2 (anamorphic). Exit code 1 when a file is\n"
      "missing or malformed (the message names file and position) or the frame is not\n"
      "in frames.csv. Conventions: docs/shading.md.");
  cmd->add_option("SHOT", args->shot,
                  "shot folder (shot.json, lens_shading.bin, lens_distortion.bin, frames.csv)")
      ->required();
  cmd->add_option("-f,--frame", args->frame, "video frame number (column 'frame' of frames.csv)")
      ->required();
  cmd->add_option("-o,--output", args->output, "output EXR file (32-bit float, R = G = B = v)")
      ->required();
  cmd->add_option("--tstop", args->tstop, "use this T-stop instead of the frame's")
      ->check(CLI::PositiveNumber);
  pt::cli::AddThreadsOption(cmd, &args->threads);
  cmd->callback([args]() {
    const char* kCmd = "vignette";
    auto format = pt::FormatFromExtension(args->output);
    if (!format.ok()) pt::cli::Fail(kCmd, format.error());
    if (*format != pt::ImageFormat::kExr) {
      pt::cli::Fail(kCmd, args->output + ": the vignetting map is written as .exr (float)");
    }
    auto fv = pt::ComputeFrameVignetting(args->shot, args->frame, args->tstop, args->threads);
    if (!fv.ok()) pt::cli::Fail(kCmd, fv.error());
    const pt::ShotManifest& m = fv->manifest;
    const double tstop = fv->tstop;
    const std::vector<float>& v = fv->v;
    pt::Image im = pt::Image::Make(m.width, m.height, 3, pt::PixelDepth::kF32);
    for (size_t p = 0; p < v.size(); ++p) {
      std::fill_n(im.f32.begin() + std::ptrdiff_t(3 * p), 3, v[p]);
    }
    pt::Status st = pt::WriteExr(args->output, im);
    if (!st.ok()) pt::cli::Fail(kCmd, st.error());
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    std::cout << "wrote " << args->output << ": " << m.width << "x" << m.height
              << " float32 RGB vignetting map, frame " << args->frame << ", "
              << pt::LensTypeName(fv->type) << " lens, T" << tstop << " (iris a = " << 1.0 / tstop
              << "), focus " << fv->row.focus_mm << " mm, lens centre (" << fv->params.cx_mm << ", "
              << fv->params.cy_mm << ") mm from the image centre\n"
              << "v: min " << *lo << ", max " << *hi << "\n";
  });
}

}  // namespace

PT_REGISTER_COMMAND(60, Setup);
