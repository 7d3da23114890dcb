#include "solver/frame_windows.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "core/frames.h"
#include "lie/se3.h"

namespace pt {

namespace {

// `s` with its first and last sample repeated kImuEndHoldIntervals median
// intervals before and after (frame_windows.h, PreintegrateFrameWindows); `s`
// itself when it has fewer than two samples.
std::vector<ImuSample> WithHeldEnds(const std::vector<ImuSample>& s) {
  if (s.size() < 2) return s;
  const int64_t hold = kImuEndHoldIntervals * MedianSampleIntervalNs(s);
  std::vector<ImuSample> out;
  out.reserve(s.size() + 2);
  ImuSample first = s.front(), last = s.back();
  first.t_ns -= hold;
  last.t_ns += hold;
  out.push_back(first);
  out.insert(out.end(), s.begin(), s.end());
  out.push_back(last);
  return out;
}

bool HeldCovers(const std::vector<ImuSample>& s, int64_t t0_ns, int64_t t1_ns) {
  if (s.size() < 2) return !s.empty() && s.front().t_ns <= t0_ns && s.back().t_ns >= t1_ns;
  const int64_t hold = kImuEndHoldIntervals * MedianSampleIntervalNs(s);
  return s.front().t_ns - hold <= t0_ns && s.back().t_ns + hold >= t1_ns;
}

}  // namespace

bool ImuCoversWithHeldEnds(const DecodedImu& imu, int64_t t0_ns, int64_t t1_ns) {
  return t1_ns >= t0_ns && !imu.accel.empty() && !imu.gyro.empty() &&
         HeldCovers(imu.accel, t0_ns, t1_ns) && HeldCovers(imu.gyro, t0_ns, t1_ns);
}

FrameWindows PreintegrateFrameWindows(const SolverInput& input, const ImuNoiseParams& noise,
                                      double td_s, const std::vector<std::array<double, 6>>& bias) {
  FrameWindows w;
  const size_t n = input.frames.size();
  w.pim.resize(n > 0 ? n - 1 : 0);
  w.valid.assign(w.pim.size(), false);
  if (!input.has_imu) return w;
  const std::vector<ImuSample> accel = WithHeldEnds(input.imu.accel);
  const std::vector<ImuSample> gyro = WithHeldEnds(input.imu.gyro);
  const int64_t td_ns = int64_t(std::llround(td_s * 1e9));
  // A window over a gap in either stream (bursts lost with a dropped poll)
  // is not covered: integrated across the gap with the samples either side
  // held it is wrong by far more than its covariance says (issue 15: 3
  // dropped polls made the solve 6x worse and left a frame unsolved). Gap:
  // an interval over kMaxGapIntervals median intervals.
  constexpr int64_t kMaxGapIntervals = 4;
  const int64_t max_gap_a = kMaxGapIntervals * MedianSampleIntervalNs(input.imu.accel);
  const int64_t max_gap_g = kMaxGapIntervals * MedianSampleIntervalNs(input.imu.gyro);
  for (size_t k = 0; k + 1 < n; ++k) {
    const int64_t t0 = input.frames[k].poll_ns + td_ns;
    const int64_t t1 = input.frames[k + 1].poll_ns + td_ns;
    if (t1 <= t0 || !CoversWindow(accel, gyro, t0, t1)) continue;
    if (LargestSampleGapNs(input.imu.accel, t0, t1) > max_gap_a ||
        LargestSampleGapNs(input.imu.gyro, t0, t1) > max_gap_g) {
      continue;
    }
    // A saturated sample (int16 full scale) in or next to the window: its
    // value is a bound, not the motion; not covered either (issue 15).
    auto clipped_in = [&](const std::vector<int64_t>& c) {
      const auto it = std::lower_bound(c.begin(), c.end(), t0 - max_gap_a);
      return it != c.end() && *it <= t1 + max_gap_a;
    };
    if (clipped_in(input.imu.accel_clipped_ns) || clipped_in(input.imu.gyro_clipped_ns)) continue;
    ImuBias b;
    if (!bias.empty()) {
      b.accel = Eigen::Vector3d(bias[k][0], bias[k][1], bias[k][2]);
      b.gyro = Eigen::Vector3d(bias[k][3], bias[k][4], bias[k][5]);
    }
    w.pim[k] = PreintegrateTwoClock(accel, gyro, t0, t1, b, noise, true);
    w.valid[k] = true;
  }
  return w;
}

std::vector<SolveWindow> SolveWindows(const SolveState& s, const FrameWindows& win,
                                      bool with_rejected) {
  std::vector<SolveWindow> out;
  const int nf = int(s.frame_valid.size());
  int prev = -1;
  for (int k = 0; k < nf; ++k) {
    if (!s.frame_valid[k]) continue;
    if (prev >= 0) {
      bool covered = true;
      SolveWindow w{prev, k, {}};
      for (int m = prev; m < k; ++m) {
        if (!win.valid[m] ||
            (!with_rejected && m < int(s.window_rejected.size()) && s.window_rejected[m])) {
          covered = false;
          break;
        }
        w.pim = (m == prev) ? win.pim[m] : ComposePreintegrated(w.pim, win.pim[m]);
      }
      if (covered) out.push_back(std::move(w));
    }
    prev = k;
  }
  return out;
}

std::vector<std::array<double, 6>> WindowBiases(const SolveState& s) {
  std::vector<std::array<double, 6>> b = s.bias;
  for (size_t k = 1; k < b.size() && k < s.frame_valid.size(); ++k) {
    if (!s.frame_valid[k]) b[k] = b[k - 1];
  }
  return b;
}

bool WindowResidual(const SolveState& s, const SolveWindow& w, Eigen::Matrix<double, 9, 1>* r) {
  const SE3d Ti = SE3d::FromData(s.T_W_B[w.prev].data());
  const SE3d Tj = SE3d::FromData(s.T_W_B[w.k].data());
  const auto& b = s.bias[w.prev];
  return PreintegrationResidual<double>(
      w.pim, GravityW(), Ti.so3(), Ti.translation(), Eigen::Vector3d(s.v_W[w.prev].data()),
      Tj.so3(), Tj.translation(), Eigen::Vector3d(s.v_W[w.k].data()),
      Eigen::Vector3d(b[0], b[1], b[2]), Eigen::Vector3d(b[3], b[4], b[5]), 0.0, r);
}

bool WindowChi2(const SolveState& s, const SolveWindow& w, double* chi2) {
  Eigen::Matrix<double, 9, 1> r;
  if (!WindowResidual(s, w, &r)) return false;
  const Eigen::LDLT<Eigen::Matrix<double, 9, 9>> l(w.pim.cov);
  if (l.info() != Eigen::Success) return false;
  *chi2 = r.dot(l.solve(r));
  return std::isfinite(*chi2);
}

}  // namespace pt
