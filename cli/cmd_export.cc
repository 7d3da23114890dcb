// pupiltrack export SHOT SOLVE_DIR: the solved camera for other tools.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "cli/command.h"
#include "exports/nuke_chan.h"

namespace {

struct ExportArgs {
  std::string shot, solve, camera, output;
  bool quiet = false;
};

void Setup(CLI::App& app) {
  auto args = std::make_shared<ExportArgs>();
  CLI::App* cmd = pt::cli::AddCommand(
      app, "export", "Write the solved camera for other tools (Nuke .chan)",
      "Write a solve's camera for other tools (FORMATS.md: exports named by their tool).\n"
      "Nuke: SOLVE_DIR/nuke.chan, one line per solved frame: frame tx ty tz rx ry rz vfov,\n"
      "Nuke's y-up world, metres, degrees, rot_order ZXY, vfov = vertical field of view at\n"
      "the frame's focus (the lens breathes). In Nuke: Camera > import chan file, set\n"
      "rot_order ZXY and vaperture = image height x pixel pitch (printed). Distortion is\n"
      "not in a .chan: use `pupiltrack stmap`. Conventions: docs/exports.md.");
  cmd->add_option("SHOT", args->shot,
                  "the shot folder (shot.json, frames.csv, lens_distortion.bin)")
      ->required();
  cmd->add_option("SOLVE_DIR", args->solve, "the solve's output folder (camera.csv)")->required();
  cmd->add_option("--camera", args->camera,
                  "another camera.csv to export instead of SOLVE_DIR/camera.csv (e.g. truth)");
  cmd->add_option("-o,--output", args->output, "the .chan path (default SOLVE_DIR/nuke.chan)");
  cmd->add_flag("-q,--quiet", args->quiet, "print nothing on success");
  cmd->callback([args]() {
    const std::string camera = args->camera.empty()
                                   ? (std::filesystem::path(args->solve) / "camera.csv").string()
                                   : args->camera;
    const std::string out = args->output.empty()
                                ? (std::filesystem::path(args->solve) / "nuke.chan").string()
                                : args->output;
    const pt::Status s = pt::ExportNukeChan(args->shot, camera, out);
    if (!s.ok()) pt::cli::Fail("export", s.error(), 1);
    if (!args->quiet) std::cout << "wrote " << out << " (Nuke .chan from " << camera << ")\n";
  });
}

}  // namespace

PT_REGISTER_COMMAND(96, Setup);
