// pupiltrack track SHOT: feature tracking on the plate -> tracks.csv.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include "cli/command.h"
#include "cli/progress.h"
#include "core/shot.h"
#include "tracker/second_pass.h"
#include "tracker/tracker.h"

namespace {

struct TrackArgs {
  std::string shot;
  std::string output;
  std::string mask;
  bool no_gyro = false;
  bool no_verify = false;
  bool no_devignette = false;
  bool no_noise_correction = false;
  bool to_edge = false;
  int features = 0;
  int min_length = 3;
  std::string frame_stats;
  double td_ms = 0;
  bool quiet = false;
  int threads = pt::cli::kDefaultThreads;
  std::string second_pass, first_pass;
  double refind_ncc = 0.85, refind_px = 2.0, merge_px = 1.0;
};

// ~175 lines on purpose: the command's help text and one add_option /
// add_flag per option, each with its text and check, then the callback
// that maps them onto the library's options; split up, the option list
// would only be scattered over functions that each run once.
void Setup(CLI::App& app) {
  auto args = std::make_shared<TrackArgs>();
  CLI::App* cmd = pt::cli::AddCommand(
      app, "track", "Track features on a shot's plate into tracks.csv",
      "Track features on a shot's plate (SHOT/images/frame_%06d.png or .exr) and write\n"
      "tracks.csv (frame,track,u,v: measured, distorted pixel positions; FORMATS.md).\n"
      "Per frame: vignetting divided out (the shading model at the frame's T-stop);\n"
      "each feature's position predicted through the exact lens and the gyro rotation\n"
      "between the frames (kdi.bin, zero bias); pyramidal KLT from the prediction with a\n"
      "forward-backward check; refinement against the feature's own reference template\n"
      "(no drift along a track); geometric verification of the frame-to-frame motion with\n"
      "the known rotation and the lens's rays (outliers end); new corners in under-filled\n"
      "grid cells. A gap in the frame numbers ends every track. Never reads truth/.\n"
      "With --second-pass SOLVE_DIR (a solve of the first pass's tracks): features that\n"
      "left the frame or were occluded are re-found where the solved camera predicts\n"
      "them (their own reference template, searched about the projection of their solved\n"
      "point through each frame's lens) and keep their ids; a later track that is an\n"
      "earlier one seen again is merged into the older id. The long-range loops close.\n"
      "Details: docs/tracker.md.");
  cmd->add_option("SHOT", args->shot, "shot folder with images/")->required();
  cmd->add_option("-o,--output", args->output, "output tracks.csv (default SHOT/tracks.csv)");
  cmd->add_option("--mask", args->mask,
                  "regions not to track: an image of the frame size (.png/.exr, non-zero = "
                  "masked), a text file of rectangles, one 'x0,y0,x1,y1' (pixels) per line, or "
                  "a per-frame image sequence (moving actors) as a pattern with the frame "
                  "number as %d / %04d, e.g. masks/actor.%04d.png (every frame needs its "
                  "file; a track entering its frame's mask ends there)");
  cmd->add_flag("--no-gyro-prediction", args->no_gyro,
                "start KLT at the previous position instead of the gyro/lens prediction");
  cmd->add_flag("--no-verify", args->no_verify, "no geometric verification");
  cmd->add_flag("--no-devignette", args->no_devignette, "track the plate as it is");
  cmd->add_flag("--no-noise-correction", args->no_noise_correction,
                "end a feature on its measured template correlation (below 0.85) instead of "
                "the one corrected for each frame's estimated sensor noise (docs/tracker.md "
                "\"Real plates\")");
  cmd->add_flag("--track-to-edge", args->to_edge,
                "follow features up to 1 px from the image edge (as stock KLT does): near the "
                "edge the 21 x 21 reference template is clipped to the image, not shrunk "
                "(default: features end 8 px from the edge, detection 17 px in); on the real "
                "EuRoC plate 363 full-length tracks instead of 339, the near-edge ones at 0.046 px "
                "jitter (docs/tracker.md)");
  cmd->add_option("--features", args->features, "live features wanted per frame (default 600)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--min-length", args->min_length,
                  "leave out tracks with fewer observations (default 3: a one-frame track "
                  "carries nothing for the solve, a two-frame one cannot show its outliers)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--frame-stats", args->frame_stats,
                  "also write per-frame statistics (CSV: features carried in, continued, ended "
                  "by reason, detected, mean |final - prediction| px, verification model and "
                  "rotation correction)");
  cmd->add_option("--td-ms", args->td_ms,
                  "frame time = poll time + td on the lens clock, ms (default 0)");
  cmd->add_option("--second-pass", args->second_pass,
                  "a solve's output folder (camera.csv, points.csv) of the first pass's tracks: "
                  "re-find features where the solved camera predicts them and merge tracks "
                  "that are the same point seen again (instead of tracking from scratch)");
  cmd->add_option("--first-pass", args->first_pass,
                  "with --second-pass: the tracks.csv that was solved (default "
                  "SOLVE_DIR/tracks.csv, else SHOT/tracks.csv)");
  cmd->add_option("--refind-ncc", args->refind_ncc,
                  "with --second-pass: correlation with the reference template needed to "
                  "accept a re-found feature (default 0.85)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--refind-px", args->refind_px,
                  "with --second-pass: largest distance of a re-found feature from the solved "
                  "camera's prediction, px (default 2)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--merge-px", args->merge_px,
                  "with --second-pass: a track whose observations lie within this of a re-found "
                  "older track's (in at least half of its frames) is merged into it, px "
                  "(default 1)")
      ->check(CLI::PositiveNumber);
  pt::cli::AddThreadsOption(cmd, &args->threads, "for reading and devignetting the plate");
  cmd->add_flag("-q,--quiet", args->quiet, "no progress or summary output");
  cmd->callback([args]() {
    pt::tracker::TrackOptions opt;
    opt.gyro_prediction = !args->no_gyro;
    opt.verify = !args->no_verify;
    opt.devignette = !args->no_devignette;
    opt.noise_corrected_ncc = !args->no_noise_correction;
    if (args->to_edge) {
      opt.clip_templates = true;
      opt.border_px = 0;
    }
    opt.td_s = args->td_ms * 1e-3;
    opt.threads = args->threads;
    if (args->features > 0) opt.target_features = args->features;
    opt.min_track_length = args->min_length;
    if (!args->mask.empty()) {
      auto st = pt::tracker::ReadMaskFile(args->mask, &opt);
      if (!st.ok()) pt::cli::Fail("track", st.error(), 1);
    }
    std::string why;
    if (!opt.Check(&why)) pt::cli::Fail("track", why, 1);
    const std::string out =
        args->output.empty() ? pt::ShotPath(args->shot, "tracks.csv") : args->output;
    const auto start = std::chrono::steady_clock::now();
    pt::tracker::TrackProgressFn progress;
    if (!args->quiet) {
      progress = pt::cli::FrameProgress("track");
    }
    if (!args->second_pass.empty()) {
      namespace fs = std::filesystem;
      std::string first = args->first_pass;
      if (first.empty()) {
        first = (fs::path(args->second_pass) / "tracks.csv").string();
        if (!fs::exists(first)) first = pt::ShotPath(args->shot, "tracks.csv");
      }
      auto obs = pt::tracker::ReadTracksCsv(first);
      if (!obs.ok()) pt::cli::Fail("track", obs.error(), 1);
      auto solved = pt::tracker::ReadSolvedScene(args->second_pass);
      if (!solved.ok()) pt::cli::Fail("track", solved.error(), 1);
      pt::tracker::SecondPassOptions sp;
      sp.min_ncc = args->refind_ncc;
      sp.max_offset_px = args->refind_px;
      sp.merge_px = args->merge_px;
      if (!args->quiet) {
        std::cerr << "track: second pass over " << first << " with the solve in "
                  << args->second_pass << "\n";
        progress = pt::cli::StepProgress("track: second pass");
      }
      auto res = pt::tracker::SecondPass(args->shot, *obs, *solved, opt, sp, progress);
      if (!res.ok()) pt::cli::Fail("track", res.error(), 1);
      for (const auto& w : res->warnings) pt::cli::PrintLine("track: warning: " + w);
      auto st = pt::tracker::WriteTracksCsv(out, res->observations);
      if (!st.ok()) pt::cli::Fail("track", st.error(), 1);
      if (!args->quiet) {
        const double secs =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::cout << "track: second pass: " << pt::tracker::SecondPassSummary(res->stats) << "; "
                  << secs << " s -> " << out << "\n";
      }
      return;
    }
    auto res = pt::tracker::TrackShot(args->shot, opt, progress);
    if (!res.ok()) pt::cli::Fail("track", res.error(), 1);
    for (const auto& w : res->warnings) pt::cli::PrintLine("track: warning: " + w);
    auto st = pt::tracker::WriteTracksCsv(out, res->observations);
    if (!st.ok()) pt::cli::Fail("track", st.error(), 1);
    if (!args->frame_stats.empty()) {
      std::ofstream fs(args->frame_stats);
      fs << "frame,tracked,continued,ended_klt,ended_forward_backward,ended_appearance,"
            "ended_verification,ended_border,ended_gap,detected,gyro_prediction,"
            "mean_prediction_error_px,verified,translation_model,rotation_correction_mrad,"
            "verification_inliers,noise_sigma\n";
      for (const auto& f : res->frames) {
        fs << f.frame << ',' << f.tracked << ',' << f.continued << ',' << f.ended.klt_lost << ','
           << f.ended.forward_backward << ',' << f.ended.appearance << ','
           << f.ended.verification << ',' << f.ended.border << ',' << f.ended.gap << ','
           << f.detected << ',' << int(f.gyro_prediction) << ',' << f.mean_prediction_error_px
           << ',' << int(f.verified) << ',' << int(f.translation_model) << ','
           << 1e3 * f.rotation_correction_rad << ',' << f.verification_inliers << ','
           << f.noise_sigma << '\n';
      }
      if (!fs) pt::cli::Fail("track", args->frame_stats + ": write failed", 1);
    }
    if (!args->quiet) {
      const double secs =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const auto& s = res->stats;
      std::cout << "track: " << s.frames << " frames, " << s.tracks << " tracks, " << s.observations
                << " observations (" << s.mean_features_per_frame << " per frame), mean length "
                << s.mean_track_length << " frames, max " << s.max_track_length << "; ended: klt "
                << s.ended.klt_lost << ", forward-backward " << s.ended.forward_backward
                << ", appearance " << s.ended.appearance << ", verification "
                << s.ended.verification << ", border/mask " << s.ended.border << ", gap "
                << s.ended.gap << "; re-anchors " << s.reanchors << "; "
                << s.short_tracks_dropped << " tracks shorter than " << args->min_length
                << " frames left out; gyro prediction "
                << (s.gyro_prediction_used ? "on" : "off") << "; " << secs << " s -> " << out
                << "\n";
    }
  });
}

PT_REGISTER_COMMAND(75, Setup);

}  // namespace
