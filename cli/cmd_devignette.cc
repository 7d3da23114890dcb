// pupiltrack devignette SHOT --frame N IN -o OUT: flat-field correction of a
// plate frame by the shading model (divide by v).
#include <iomanip>
#include <iostream>
#include <memory>
#include <string>

#include "cli/command.h"
#include "imageio/flat_field.h"
#include "imageio/image_io.h"
#include "lensmodel/frame_vignetting.h"
#include "lensmodel/shading.h"

namespace {

struct DevignetteArgs {
  std::string shot;
  long long frame = 0;
  std::string input, output;
  double min_v = 0.01;
  double tstop = 0;
  int threads = pt::cli::kDefaultThreads;
};

void Setup(CLI::App& app) {
  auto args = std::make_shared<DevignetteArgs>();
  CLI::App* cmd = pt::cli::AddCommand(
      app, "devignette", "Flat-field a plate frame by the lens's vignetting",
      "Flat-field a plate frame: divide every colour sample by the lens's vignetting v\n"
      "at that pixel (seed sections 8-10; the frame's focus gives the lens centre, its\n"
      "T-stop the iris), leaving alpha unchanged. IN is an 8- or 16-bit PNG (grey, RGB,\n"
      "RGBA) or a float EXR of the shot's image size; OUT has the same format and depth\n"
      "(its extension must match). Integer outputs are rounded to nearest and clipped\n"
      "to the depth's range; the number of clipped pixels is reported. v below\n"
      "--min-v is replaced by --min-v (largest gain 1 / min-v), and those pixels are\n"
      "counted. Exit code 1 when a file is missing or malformed (the message names it),\n"
      "the frame is not in frames.csv or the image size differs from shot.json.\n"
      "Conventions: docs/shading.md.");
  cmd->add_option("SHOT", args->shot,
                  "shot folder (shot.json, lens_shading.bin, lens_distortion.bin, frames.csv)")
      ->required();
  cmd->add_option("-f,--frame", args->frame, "video frame number (column 'frame' of frames.csv)")
      ->required();
  cmd->add_option("IN", args->input, "input image (.png 8/16-bit or .exr float)")->required();
  cmd->add_option("-o,--output", args->output, "output image, same format and depth as IN")
      ->required();
  cmd->add_option("--min-v", args->min_v, "smallest v divided by (default 0.01)")
      ->check(CLI::Range(1e-6, 1.0));
  cmd->add_option("--tstop", args->tstop, "use this T-stop instead of the frame's")
      ->check(CLI::PositiveNumber);
  pt::cli::AddThreadsOption(cmd, &args->threads);
  cmd->callback([args]() {
    const char* kCmd = "devignette";
    auto out_format = pt::FormatFromExtension(args->output);
    if (!out_format.ok()) pt::cli::Fail(kCmd, out_format.error());
    auto fv = pt::ComputeFrameVignetting(args->shot, args->frame, args->tstop, args->threads);
    if (!fv.ok()) pt::cli::Fail(kCmd, fv.error());
    auto image = pt::ReadImage(args->input);
    if (!image.ok()) pt::cli::Fail(kCmd, image.error());
    const pt::ImageFormat in_format =
        image->is_float() ? pt::ImageFormat::kExr : pt::ImageFormat::kPng;
    if (*out_format != in_format) {
      pt::cli::Fail(kCmd, args->output + ": output format must match the input (" + args->input +
                              " is " + (in_format == pt::ImageFormat::kExr ? "EXR" : "PNG") + ")");
    }
    const pt::ShotManifest& m = fv->manifest;
    if (image->width != m.width || image->height != m.height) {
      pt::cli::Fail(kCmd, args->input + ": image is " + std::to_string(image->width) + "x" +
                              std::to_string(image->height) + ", the shot (shot.json) is " +
                              std::to_string(m.width) + "x" + std::to_string(m.height));
    }
    const double tstop = fv->tstop;
    const std::vector<float>& v = fv->v;
    pt::FlatFieldOptions options;
    options.min_v = args->min_v;
    auto stats = pt::ApplyFlatField(&image.value(), v, options);
    if (!stats.ok()) pt::cli::Fail(kCmd, args->input + ": " + stats.error());
    pt::Status st = pt::WriteImage(args->output, *image);
    if (!st.ok()) pt::cli::Fail(kCmd, st.error());
    const double pct = 100.0 * double(stats->clipped_pixels) / double(stats->pixels);
    std::cout << "wrote " << args->output << ": " << image->width << "x" << image->height << " "
              << pt::PixelDepthName(image->depth) << " x" << image->channels << ", frame "
              << args->frame << ", T" << tstop << ", largest gain " << stats->max_gain << "\n"
              << "clipped pixels: " << stats->clipped_pixels << " (" << std::setprecision(3) << pct
              << "%)" << (image->is_float() ? " (float output: never clipped)" : "") << "\n"
              << "pixels with v < " << args->min_v << " (gain capped): " << stats->guarded_pixels
              << "\n";
  });
}

}  // namespace

PT_REGISTER_COMMAND(61, Setup);
