// pupiltrack imu SHOT [-o imu.csv]: decode a shot's inertial stream.
#include <iostream>
#include <string>

#include "cli/command.h"
#include "imu/decode.h"
#include "imu/imu_csv.h"

namespace {

struct ImuArgs {
  std::string shot;
  std::string output;
  double max_age_ms = 0;  // 0: the default of DecodeOptions
  bool quiet = false;
};

void Setup(CLI::App& app) {
  auto args = std::make_shared<ImuArgs>();
  CLI::App* cmd = pt::cli::AddCommand(
      app, "imu", "Decode a shot's inertial stream: timed, calibrated samples",
      "Decode a shot's inertial stream (kdi.bin + lens_k61.bin): unwrap the 150 kHz\n"
      "poll and burst timestamps, time every accelerometer and gyro sample (seed 5.3),\n"
      "calibrate to m/s^2, rad/s and T in the body frame B (seed 4), and print what a\n"
      "user needs to trust the result: polls, frame range, samples and measured rates\n"
      "per sensor, dropped polls, rejected bursts (age check, duplicates, overlaps) with\n"
      "their byte offsets, gaps in the burst streams, a skipped truncated last record.\n"
      "Time zero is the first poll. With -o, writes imu.csv (sensor,t_s,x,y,z;\n"
      "FORMATS.md 'Decoded inertial data'). Exit code 1 on a decoding error (the message\n"
      "names the file and the byte offset), 0 otherwise (damage that leaves the stream\n"
      "usable is reported as warnings). Decisions: docs/imu_decoding.md.");
  cmd->add_option("SHOT", args->shot, "shot folder (shot.json, kdi.bin, lens_k61.bin)")->required();
  cmd->add_option("-o,--output", args->output, "write the decoded samples to this imu.csv");
  cmd->add_option("--max-age-ms", args->max_age_ms,
                  "largest valid age of the newest burst of a poll, ms (default 8/(238*0.95) "
                  "s = 35.4 ms)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("-q,--quiet", args->quiet, "print nothing but errors");
  cmd->callback([args]() {
    pt::DecodeOptions options;
    if (args->max_age_ms > 0) options.max_newest_age_s = args->max_age_ms * 1e-3;
    auto decoded = pt::DecodeShotImu(args->shot, options);
    if (!decoded.ok()) pt::cli::Fail("imu", decoded.error(), 1);
    if (!args->quiet) std::cout << pt::FormatDecodeReport(decoded.value());
    if (!args->output.empty()) {
      const auto& d = decoded.value();
      auto st = pt::WriteImuCsv(args->output, d.accel, d.gyro, d.mag);
      if (!st.ok()) pt::cli::Fail("imu", st.error(), 1);
      if (!args->quiet) {
        std::cout << "wrote " << args->output << " ("
                  << d.accel.size() + d.gyro.size() + d.mag.size() << " rows)\n";
      }
    }
  });
}

}  // namespace

PT_REGISTER_COMMAND(20, Setup);
