// pupiltrack lens SHOT [--frame N]: the per-frame Cooke camera of a shot.
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "cli/command.h"
#include "lensmodel/lens_report.h"
#include "lensmodel/shot_lens.h"

namespace {

struct LensArgs {
  std::string shot;
  long long frame = 0;
  bool no_pupil_shift = false;
  bool fixed_focus = false;
};

void Setup(CLI::App& app) {
  auto args = std::make_shared<LensArgs>();
  CLI::App* cmd = pt::cli::AddCommand(
      app, "lens", "Print the shot's camera at a frame: f, centre, distortion, pupil",
      "Print a shot's camera at one frame, from shot.json (image size, pixel pitch),\n"
      "lens_distortion.bin (the 42 Cooke /i lens values) and the frame's row of\n"
      "frames.csv (focus, T-stop, entrance pupil): d_n = S_min / S, principal distance\n"
      "f and lens centre (cx, cy) in mm and pixels, distortion correction K1-K3, P1-P2,\n"
      "entrance pupil off-axis shift S1-S2, entrance pupil position, horizontal /\n"
      "vertical / diagonal field of view, the valid region of the distortion model and\n"
      "the pose T_B_C of the camera frame C (x right, y down, z forward, at the\n"
      "entrance pupil) in the lens body (IMU) frame B. Exit code 1 when a file is\n"
      "missing or malformed (the message names file and position) or the frame is not\n"
      "in frames.csv. Conventions: docs/lensmodel.md.");
  cmd->add_option("SHOT", args->shot, "shot folder (shot.json, lens_distortion.bin, frames.csv)")
      ->required();
  auto* frame_opt = cmd->add_option("-f,--frame", args->frame,
                                    "video frame number (column 'frame' of frames.csv); default: "
                                    "the first frame");
  cmd->add_flag("--no-pupil-shift", args->no_pupil_shift,
                "set S1 = S2 = 0 (central camera), as the solver's ablation");
  cmd->add_flag("--fixed-focus", args->fixed_focus,
                "use the first frame's focus and entrance pupil for every frame, as the "
                "solver's ablation");
  cmd->callback([args, frame_opt]() {
    pt::ShotLensOptions options;
    options.camera.pupil_shift = !args->no_pupil_shift;
    options.fixed_focus = args->fixed_focus;
    auto shot = pt::ShotLens::Load(args->shot, options);
    if (!shot.ok()) pt::cli::Fail("lens", shot.error(), 1);
    std::optional<long long> frame;
    if (frame_opt->count() > 0) frame = args->frame;
    auto report = pt::FormatLensReport(shot.value(), frame, args->shot);
    if (!report.ok()) pt::cli::Fail("lens", report.error(), 1);
    std::cout << report.value();
  });
}

}  // namespace

PT_REGISTER_COMMAND(30, Setup);
