// Decoding a shot's inertial stream: kdi.bin + lens_k61.bin -> timed,
// calibrated accelerometer, gyro and magnetometer samples in the body frame B
// (seed sections 4 and 5, ../shared/spec/ERRATA.md, FORMATS.md). Every
// decision that settles an ambiguity is in docs/imu_decoding.md.
//
// Time base: the lens's 150 kHz clock, unwrapped, as int64 nanoseconds with
// zero at the FIRST poll (t_ns = ticks * 1e9 / 150000, exact integer ticks
// until the final rounding to ns). Samples delivered by the first poll are
// earlier than it, so negative.
//
// 5.1 Poll times: poll k's unwrapped tick count is the previous one plus
//     d + 65536 n, d = (ticks_k - ticks_{k-1}) mod 65536, n chosen so that
//     the step is nearest to the elapsed time the frame numbers predict
//     ((frame_k - frame_{k-1}) * ticks per frame; ticks per frame measured
//     from the polls so far when they agree with the fps within 1%, else
//     150000 / fps). Correct across dropped polls and gaps of many wraps
//     (the lens clock drifts against the frame clock by tens of ppm only).
// 5.2 Burst times: t_burst = t_poll - age, age = ((poll_ticks - burst_ticks)
//     mod 65536) ticks. The newest burst of each sensor in a poll must have
//     0 <= age <= max_newest_age_s (default 8 / (238 * 0.95) s = 35.4 ms);
//     older bursts of that sensor in the same poll must be strictly older
//     and have age <= (j + 1) * max_newest_age_s (j-th newest, j = 0 newest).
//     A burst failing this is an age-check failure: reported with its byte
//     offset and NOT used (its 8 samples are counted as rejected). Across
//     polls the bursts of one sensor must be strictly increasing in time, at
//     least half a burst period apart: a duplicate (same time and data) or an
//     overlap is reported and the later copy is not used.
// 5.3 Sample times: sample i (0..7) of burst k of one sensor at
//     t_{k-1} + (i + 1) (t_k - t_{k-1}) / 8 (accelerometer and gyro each on
//     their own bursts). The first burst, and any burst after a gap
//     (t_k - t_{k-1} > gap_factor x the sensor's median burst interval:
//     bursts are missing), use a local interval (the next interval if it is
//     not a gap, else the previous, else the median) instead; gaps are
//     reported. Magnetometer samples are at poll times.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/result.h"
#include "imu/imu_types.h"
#include "imu/k61.h"
#include "imu/kdi.h"

namespace pt {

struct DecodeOptions {
  // Largest valid age of the newest burst of a sensor in a poll, seconds:
  // one burst (8 samples) at 238 Hz run 5% slow. ERRATA: 33.6 ms nominal,
  // 34.6 ms at a 3% slower rate.
  double max_newest_age_s = 8.0 / (238.0 * 0.95);
  // A burst interval longer than gap_factor x the median interval of its
  // sensor means bursts are missing there.
  double gap_factor = 1.5;
  // Nominal accelerometer / gyro rate, Hz (fallback period estimate).
  double nominal_rate_hz = 238.0;
};

// One Kdi poll, in file order.
struct PollInfo {
  uint32_t frame = 0;
  uint8_t seq = 0;
  int64_t t_ns = 0;   // unwrapped poll time, ns, zero at the first poll
  int64_t ticks = 0;  // unwrapped poll time, 150 kHz ticks, zero at the first poll
  size_t offset = 0;  // byte offset of its record in kdi.bin
};

// A run of missing polls: the sequence number jumped between two records.
struct DroppedPolls {
  uint32_t after_frame = 0, before_frame = 0;  // frames of the records around the gap
  uint8_t seq_before = 0, seq_after = 0;
  int64_t count = 0;  // polls missing (a damaged frame counter can make it billions)
  size_t offset = 0;  // byte offset of the record after the gap
};

// A burst that failed the age check or the ordering checks (not used).
struct RejectedBurst {
  int sensor = 0;      // 0 accel, 1 gyro
  uint32_t frame = 0;  // frame of the record that carried it
  size_t offset = 0;   // byte offset of the burst in kdi.bin
  double age_s = 0;    // its age relative to its poll, seconds
  std::string reason;  // "age 0.0412 s > 0.0354 s (newest burst)", "duplicate of ..."
};

// Missing bursts in one sensor's stream: an interval > gap_factor x median.
struct BurstGap {
  int sensor = 0;
  int64_t t_start_ns = 0, t_end_ns = 0;  // end times of the bursts around the gap
  double missing_bursts = 0;             // interval / median interval - 1
  size_t offset = 0;                     // byte offset of the burst after the gap
};

struct SensorStats {
  size_t bursts = 0;           // bursts used
  size_t samples = 0;          // samples output
  size_t rejected_bursts = 0;  // age-check failures, duplicates, overlaps
  size_t clipped_samples = 0;  // a raw axis at the int16 full scale (saturated)
  double rate_mean_hz = 0;     // 8 / burst interval, over non-gap intervals
  double rate_min_hz = 0, rate_max_hz = 0;
  int64_t first_t_ns = 0, last_t_ns = 0;  // first and last sample time
};

struct DecodeReport {
  std::string path;  // kdi.bin
  size_t polls = 0;
  uint32_t first_frame = 0, last_frame = 0;
  int64_t dropped_polls = 0;  // sum of DroppedPolls::count
  std::vector<DroppedPolls> dropped;
  int frame_gaps = 0;       // frame steps > 1 without a matching sequence gap
  SensorStats accel, gyro;  // per sensor
  size_t mag_samples = 0;
  double poll_rate_hz = 0;     // measured polls per second of lens clock
  double ticks_per_frame = 0;  // measured, 150 kHz ticks per video frame
  double clock_drift_ppm = 0;  // lens clock vs 1 / fps
  int age_check_failures = 0;  // bursts failing the age check
  int duplicate_bursts = 0, overlapping_bursts = 0;
  std::vector<RejectedBurst> rejected;  // every rejected burst, with position
  std::vector<BurstGap> burst_gaps;
  bool truncated_tail = false;  // a truncated last record was skipped
  size_t truncated_offset = 0, truncated_bytes = 0;
  int skipped_records = 0;            // records skipped (only the truncated tail today)
  std::vector<std::string> warnings;  // one line each, for a user
};

struct DecodedImu {
  std::vector<ImuSample> accel, gyro, mag;  // each ordered by time
  // Times (ns) of the samples with a raw axis at the int16 full scale
  // (-32768 or 32767): the sensor saturated, the value is a bound, not a
  // measurement (issue 15; the solve leaves windows holding one out).
  std::vector<int64_t> accel_clipped_ns, gyro_clipped_ns;
  std::vector<PollInfo> polls;              // in file order (frames increase)
  DecodeReport report;
};

// Times and calibrates a parsed log. Errors (Result failure): no records,
// fps <= 0, two polls with the same unwrapped time. Damage that leaves the
// rest usable is reported in DecodeReport, never silently dropped.
Result<DecodedImu> DecodeImu(const KdiLog& log, const K61Calibration& k61, double fps,
                             const DecodeOptions& options = {});

// Reads SHOT/shot.json (fps), SHOT/kdi.bin and SHOT/lens_k61.bin and decodes.
Result<DecodedImu> DecodeShotImu(const std::string& shot_dir, const DecodeOptions& options = {});

// The poll time of `frame` (ns, zero at the first poll), or nullopt if no
// poll was recorded for it (dropped, or outside the shot).
std::optional<int64_t> PollTimeNs(const DecodedImu& imu, uint32_t frame);
// Like PollTimeNs, but a frame without a poll inside the recorded range is
// interpolated linearly in frame number between its neighbouring polls.
std::optional<int64_t> FrameTimeNs(const DecodedImu& imu, uint32_t frame);

// Unwrapped tick count -> ns, rounded to nearest (ticks * 1e9 / 150000).
inline int64_t KdiTicksToNs(int64_t ticks) {
  // 1e9 / 150000 = 20000 / 3: exact in integers, rounded half away from zero.
  const int64_t num = ticks * 20000;
  return num >= 0 ? (num + 1) / 3 : -((-num + 1) / 3);
}

// A multi-line summary of the report for a user (the CLI prints it).
std::string FormatDecodeReport(const DecodedImu& imu);

}  // namespace pt
