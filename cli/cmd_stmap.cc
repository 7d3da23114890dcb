// pupiltrack stmap SHOT --frame N -o FILE.exr [--redistort]: Nuke ST maps of
// the lens's exact per-frame distortion model.
#include <iostream>
#include <memory>
#include <string>
#include <utility>

#include "cli/command.h"
#include "imageio/image_io.h"
#include "lensmodel/shot_lens.h"
#include "lensmodel/stmap.h"

namespace {

struct StMapArgs {
  std::string shot;
  long long frame = 0;
  std::string output;
  bool redistort = false;
  int threads = pt::cli::kDefaultThreads;
};

void Setup(CLI::App& app) {
  auto args = std::make_shared<StMapArgs>();
  CLI::App* cmd = pt::cli::AddCommand(
      app, "stmap", "Write a Nuke STMap (undistort / redistort) of the lens at a frame",
      "Write an ST map (Nuke STMap node convention, 32-bit float EXR) of the shot's lens\n"
      "at one frame (focus-dependent Brown-Conrady model, seed sections 13-18):\n"
      "R = s = (x + 0.5) / W and G = t = (y + 0.5) / H in Nuke's pixel coordinates\n"
      "(origin at the bottom-left corner, y up), B = 0, A = 1 where the model is valid.\n"
      "Default: the UNDISTORT map (for each undistorted output pixel, where to sample the\n"
      "distorted plate). --redistort: the REDISTORT map (for each distorted output\n"
      "pixel, where to sample the undistorted image). The undistorted image has the\n"
      "plate's pixel grid, lens centre and principal distance (no rescaling). Pixels\n"
      "where the model is not valid (the inverse fails, or outside the valid radius)\n"
      "get s = t = -1 and A = 0. Exit code 1 when a file is missing or malformed (the\n"
      "message names file and position) or the frame is not in frames.csv.\n"
      "Conventions and the exact pixel mapping: docs/stmap.md.");
  cmd->add_option("SHOT", args->shot, "shot folder (shot.json, lens_distortion.bin, frames.csv)")
      ->required();
  cmd->add_option("-f,--frame", args->frame, "video frame number (column 'frame' of frames.csv)")
      ->required();
  cmd->add_option("-o,--output", args->output, "output EXR file (32-bit float RGBA)")->required();
  cmd->add_flag("--redistort", args->redistort,
                "write the redistort map instead of the undistort map");
  pt::cli::AddThreadsOption(cmd, &args->threads);
  cmd->callback([args]() {
    const char* kCmd = "stmap";
    auto format = pt::FormatFromExtension(args->output);
    if (!format.ok()) pt::cli::Fail(kCmd, format.error());
    if (*format != pt::ImageFormat::kExr) {
      pt::cli::Fail(kCmd, args->output + ": ST maps are written as .exr (32-bit float)");
    }
    auto shot = pt::ShotLens::Load(args->shot);
    if (!shot.ok()) pt::cli::Fail(kCmd, shot.error());
    auto camera = shot->CameraAtFrame(args->frame);
    if (!camera.ok()) pt::cli::Fail(kCmd, camera.error());
    const pt::StMapKind kind =
        args->redistort ? pt::StMapKind::kRedistort : pt::StMapKind::kUndistort;
    pt::StMap map = pt::ComputeStMap(*camera, kind, args->threads);
    pt::Status st =
        pt::WriteExr(args->output, pt::FloatImageView{map.width, map.height, 4, map.data()});
    if (!st.ok()) pt::cli::Fail(kCmd, st.error());
    const Eigen::Vector2d c = camera->lens_centre_px();
    std::cout << "wrote " << args->output << ": " << map.width << "x" << map.height << " "
              << (args->redistort ? "redistort" : "undistort") << " ST map (RGBA float32), frame "
              << args->frame << ", focus " << shot->LensRowForFrame(args->frame)->focus_mm
              << " mm, f " << camera->params().f_mm << " mm = " << camera->f_px()
              << " px, lens centre (" << c.x() << ", " << c.y() << ") px\n"
              << "invalid pixels (s = t = -1, A = 0): " << map.invalid_pixels
              << "; largest displacement " << map.max_displacement_px << " px\n";
  });
}

}  // namespace

PT_REGISTER_COMMAND(62, Setup);
