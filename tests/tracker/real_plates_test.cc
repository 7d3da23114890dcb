// Tracking on a real sensor: the 40 frames of EuRoC V1_01 cam0
// (../shared/reference/data/vi/euroc_V1_01_easy_start_kimera/cam0: 752 x 480
// 8-bit, 20 Hz, the platform at rest with its rotors running, so the whole
// image shakes by up to ~0.3 px and nothing else moves), tracked by
// TrackShot as a shot folder (a cooke_example shot of that size as the
// stand-in lens; the PNGs copied into images/) with gyro prediction,
// verification and devignetting off (the shot's IMU and lens are not the
// EuRoC rig's), against stock OpenCV KLT run here on the same frames:
//   cv::goodFeaturesToTrack(frame 0, maxCorners 1000, qualityLevel 0.01,
//     minDistance 8, mask none, blockSize 3, Shi-Tomasi)
//   cv::calcOpticalFlowPyrLK(frame k-1, frame k, winSize 21 x 21, maxLevel 3,
//     criteria COUNT | EPS 30 / 0.01), frame to frame; a corner lives while
//     its status is 1.
// Ours: TrackOptions defaults except the corner spacing of the KLT run
// (min_distance_px 8), the features wanted (1000, KLT's maxCorners), and,
// since KLT follows its corners up to the image edge, the reference template
// clipped to the image there (clip_templates) with border_px 0 (a feature
// ends 1 px from the edge).
// Figures: full-length (40-frame) tracks; residual jitter = RMS per axis of
// the full-length tracks' positions about x_{t,k} = A_k m_t + b_k (a
// per-frame affine motion (A_k, b_k) fitted to all of them, m_t the track's
// position in a common frame; alternated to convergence), also split into
// the tracks that start within 17 px of the edge and the others (the RMS of
// each group's residuals about the same fit), and on the corners both
// trackers start from (within 1.5 px in frame 0: ours are refined by
// cornerSubPix; and one-to-one within 1.5 px + the largest move of our
// feature point to its patch's minimum-variance point).
// Asserted: the appearance test ends at most 2% of the tracks, and 99% of
// the features found in the first frame reach the last (the plate does not
// change). Issue 13's targets, asserted as stated: residual jitter of all
// full-length tracks no worse than KLT's, and at least as many full-length
// tracks as KLT has strong corners; the jitter on the same corners is
// printed (not met). docs/tracker.md "Real plates".
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <string>
#include <vector>

#include "datasets_synth/render.h"
#include "datasets_synth/synth.h"
#include "imageio/image_io.h"
#include "tests/tracker/tracker_test_util.h"
#include "tracker/tracker.h"

namespace pt::tracker {
namespace {

namespace fs = std::filesystem;

const char* const kEurocCam0 =
    PT_SHARED_DIR "/reference/data/vi/euroc_V1_01_easy_start_kimera/cam0";

// The frames in data.csv's order (by timestamp).
std::vector<std::string> EurocFrames() {
  std::vector<std::string> files;
  std::ifstream in(std::string(kEurocCam0) + "/data.csv");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const size_t c = line.find(',');
    if (c == std::string::npos) continue;
    std::string name = line.substr(c + 1);
    while (!name.empty() && (name.back() == '\r' || name.back() == ' ')) name.pop_back();
    files.push_back(std::string(kEurocCam0) + "/data/" + name);
  }
  return files;
}

// A shot folder (frames 1001...) holding the EuRoC frames.
std::string MakeEurocShot(const std::vector<std::string>& files) {
  const std::string dir =
      (fs::path(PT_BINARY_DIR) / "test_scratch" / "tracker_euroc_v1_01").string();
  fs::remove_all(dir);
  synth::SynthOptions o;
  o.frames = int(files.size());
  o.width = 752;
  o.height = 480;
  o.fps = 20;
  o.pixel_pitch_mm = 0.07;  // f 32 mm / 0.07 mm ~ EuRoC's 458 px
  const Status st = synth::GenerateSynthShot(o, dir);
  EXPECT_TRUE(st.ok()) << st.error();
  fs::create_directories(fs::path(dir) / "images");
  for (size_t i = 0; i < files.size(); ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "frame_%06zu.png", 1001 + i);
    fs::copy_file(files[i], fs::path(dir) / "images" / name);
  }
  return dir;
}

// id -> positions in frames 0..n-1 (only the tracks seen in all n frames).
using FullTracks = std::map<long long, std::vector<Eigen::Vector2d>>;

FullTracks FullLength(const std::vector<TrackObservation>& obs, long long first_frame, int n) {
  std::map<long long, std::map<long long, Eigen::Vector2d>> by_id;
  for (const auto& o : obs) by_id[o.track][o.frame - first_frame] = Eigen::Vector2d(o.u, o.v);
  FullTracks full;
  for (const auto& [id, f] : by_id) {
    if (int(f.size()) != n || f.begin()->first != 0 || f.rbegin()->first != n - 1) continue;
    for (const auto& [k, uv] : f) full[id].push_back(uv);
  }
  return full;
}

// RMS per axis of the residuals about a per-frame affine motion of the
// tracks' common positions (header comment).
// per_track (optional): each track's mean square residual per axis at the
// final fit (the standard error below).
double AffineJitter(const std::vector<std::vector<Eigen::Vector2d>>& x,
                    std::vector<double>* per_track = nullptr) {
  const size_t T = x.size();
  if (T < 4) return 0;
  const size_t K = x[0].size();
  std::vector<Eigen::Vector2d> m(T, Eigen::Vector2d::Zero());
  for (size_t t = 0; t < T; ++t) {
    for (const auto& uv : x[t]) m[t] += uv;
    m[t] /= double(K);
  }
  double ss = 0, prev = -1;
  for (int round = 0; round < 50; ++round) {
    std::vector<Eigen::Matrix<double, 2, 3>> M(K);
    for (size_t k = 0; k < K; ++k) {
      Eigen::Matrix3d AtA = Eigen::Matrix3d::Zero();
      Eigen::Matrix<double, 3, 2> AtB = Eigen::Matrix<double, 3, 2>::Zero();
      for (size_t t = 0; t < T; ++t) {
        const Eigen::Vector3d a(m[t].x(), m[t].y(), 1);
        AtA += a * a.transpose();
        AtB += a * x[t][k].transpose();
      }
      M[k] = AtA.ldlt().solve(AtB).transpose();
    }
    ss = 0;
    if (per_track) per_track->assign(T, 0.0);
    for (size_t t = 0; t < T; ++t) {
      // m_t: least squares over the frames given the motions.
      Eigen::Matrix2d N = Eigen::Matrix2d::Zero();
      Eigen::Vector2d r = Eigen::Vector2d::Zero();
      for (size_t k = 0; k < K; ++k) {
        const Eigen::Matrix2d A = M[k].leftCols<2>();
        const double e2 = (x[t][k] - (A * m[t] + M[k].col(2))).squaredNorm();
        ss += e2;
        if (per_track) (*per_track)[t] += e2 / (2.0 * double(K));
        N += A.transpose() * A;
        r += A.transpose() * (x[t][k] - M[k].col(2));
      }
      m[t] = N.ldlt().solve(r);
    }
    if (prev >= 0 && prev - ss < 1e-12 * prev) break;
    prev = ss;
  }
  return std::sqrt(ss / (2.0 * double(T) * double(K)));
}

// Standard error of AffineJitter's RMS from the spread of the tracks' own
// mean squares (tracks as the independent units): se(ms) / (2 rms).
double JitterStandardError(const std::vector<double>& per_track, double rms) {
  const double n = double(per_track.size());
  if (n < 2 || !(rms > 0)) return 0;
  double mean = 0, var = 0;
  for (double v : per_track) mean += v / n;
  for (double v : per_track) var += (v - mean) * (v - mean) / (n - 1);
  return std::sqrt(var / n) / (2 * rms);
}

std::vector<std::vector<Eigen::Vector2d>> Values(const FullTracks& f) {
  std::vector<std::vector<Eigen::Vector2d>> v;
  for (const auto& [id, x] : f) v.push_back(x);
  return v;
}

struct KltRun {
  size_t corners = 0;
  FullTracks full;  // by corner index
};

KltRun StockKlt(const std::vector<std::string>& files) {
  std::vector<cv::Mat> im;
  for (const auto& f : files) im.push_back(cv::imread(f, cv::IMREAD_GRAYSCALE));
  KltRun run;
  std::vector<cv::Point2f> p;
  cv::goodFeaturesToTrack(im[0], p, 1000, 0.01, 8, cv::noArray(), 3, false);
  run.corners = p.size();
  std::vector<std::vector<Eigen::Vector2d>> pos(p.size());
  std::vector<uint8_t> alive(p.size(), 1);
  for (size_t i = 0; i < p.size(); ++i) pos[i].push_back(Eigen::Vector2d(p[i].x, p[i].y));
  const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
  for (size_t k = 1; k < im.size(); ++k) {
    std::vector<cv::Point2f> q;
    std::vector<uint8_t> st;
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(im[k - 1], im[k], p, q, st, err, cv::Size(21, 21), 3, crit);
    for (size_t i = 0; i < p.size(); ++i) {
      alive[i] = alive[i] && st[i];
      pos[i].push_back(Eigen::Vector2d(q[i].x, q[i].y));
    }
    p = q;
  }
  for (size_t i = 0; i < pos.size(); ++i) {
    if (alive[i]) run.full[long(i)] = pos[i];
  }
  return run;
}

TrackOptions EurocOptions() {
  TrackOptions o;
  o.gyro_prediction = false;  // the shot's IMU is the stand-in's
  o.verify = false;
  o.devignette = false;
  o.min_distance_px = 8;  // KLT's corner spacing
  o.target_features = 1000;
  // KLT follows its corners up to the image edge: the template clipped to the
  // image there, features ended only 1 px from the edge.
  o.clip_templates = true;
  o.border_px = 0;
  return o;
}

TEST(RealPlates, EurocStaticAgainstStockKlt) {
  const auto files = EurocFrames();
  ASSERT_EQ(files.size(), 40u) << kEurocCam0;
  const std::string dir = MakeEurocShot(files);
  const int n = int(files.size());

  auto ours = TrackShot(dir, EurocOptions());
  ASSERT_TRUE(ours.ok()) << ours.error();
  TrackOptions uncorrected_opt = EurocOptions();
  uncorrected_opt.noise_corrected_ncc = false;
  auto uncorrected = TrackShot(dir, uncorrected_opt);
  ASSERT_TRUE(uncorrected.ok()) << uncorrected.error();
  const KltRun klt = StockKlt(files);

  const FullTracks full = FullLength(ours->observations, 1001, n);
  const FullTracks full_unc = FullLength(uncorrected->observations, 1001, n);
  // The same corners: ours that start within 1.5 px of a KLT corner (both
  // full-length).
  std::vector<std::vector<Eigen::Vector2d>> common_ours, common_klt;
  for (const auto& [id, x] : full) {
    for (const auto& [i, y] : klt.full) {
      if ((x[0] - y[0]).norm() < 1.5) {
        common_ours.push_back(x);
        common_klt.push_back(y);
        break;
      }
    }
  }
  // Ours start at the minimum-variance point of their patch, up to
  // centre_max_shift_px per axis from the detected corner (tracker.h): the
  // same corners also matched one-to-one to the nearest KLT corner within
  // 1.5 px + that shift.
  const TrackOptions opt = EurocOptions();
  const double wide = 1.5 + std::sqrt(2.0) * opt.centre_max_shift_px;
  std::vector<std::vector<Eigen::Vector2d>> wide_ours, wide_klt;
  {
    struct Pair {
      double d;
      long long ours, klt;
    };
    std::vector<Pair> pairs;
    for (const auto& [id, x] : full) {
      for (const auto& [i, y] : klt.full) {
        const double d = (x[0] - y[0]).norm();
        if (d < wide) pairs.push_back({d, id, i});
      }
    }
    std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
      return a.d < b.d || (a.d == b.d && (a.ours < b.ours || (a.ours == b.ours && a.klt < b.klt)));
    });
    std::map<long long, bool> used_ours, used_klt;
    for (const Pair& p : pairs) {
      if (used_ours[p.ours] || used_klt[p.klt]) continue;
      used_ours[p.ours] = used_klt[p.klt] = true;
      wide_ours.push_back(full.at(p.ours));
      wide_klt.push_back(klt.full.at(p.klt));
    }
  }
  // Near the edge: tracks that start within kNearEdgePx of the image edge
  // (where the former 15 x 15 minimum template with border_px 8 could not
  // be: 8 + 7 + 2), their jitter the RMS of their residuals about the affine
  // motions fitted to all full-length tracks (AffineJitter's per-track mean
  // squares), for ours and for KLT's corners there.
  const double kNearEdgePx = 17;
  auto near_edge = [&](const Eigen::Vector2d& y) {
    return !(y.x() >= kNearEdgePx && y.y() >= kNearEdgePx && y.x() <= 752 - 1 - kNearEdgePx &&
             y.y() <= 480 - 1 - kNearEdgePx);
  };
  std::vector<double> ms_ours, ms_klt;
  const double j_ours = AffineJitter(Values(full), &ms_ours);
  const double j_klt = AffineJitter(Values(klt.full), &ms_klt);
  const double se_ours = JitterStandardError(ms_ours, j_ours);
  const double se_klt = JitterStandardError(ms_klt, j_klt);
  // RMS over the near-edge (edge true) or the other tracks.
  auto part = [&](const FullTracks& f, const std::vector<double>& ms, bool edge, size_t* count) {
    double sum = 0;
    size_t k = 0, c = 0;
    for (const auto& [id, x] : f) {
      if (near_edge(x[0]) == edge) {
        sum += ms[k];
        ++c;
      }
      ++k;
    }
    *count = c;
    return c ? std::sqrt(sum / double(c)) : 0.0;
  };
  size_t n_edge_ours = 0, n_edge_klt = 0, n_in_ours = 0, n_in_klt = 0;
  const double je_ours = part(full, ms_ours, true, &n_edge_ours);
  const double je_klt = part(klt.full, ms_klt, true, &n_edge_klt);
  const double ji_ours = part(full, ms_ours, false, &n_in_ours);
  const double ji_klt = part(klt.full, ms_klt, false, &n_in_klt);
  const double jw_ours = AffineJitter(wide_ours), jw_klt = AffineJitter(wide_klt);
  const double j_unc = AffineJitter(Values(full_unc));
  const double jc_ours = AffineJitter(common_ours), jc_klt = AffineJitter(common_klt);
  const auto& s = ours->stats;
  const auto& u = uncorrected->stats;
  std::printf("noise sigma (tracker grey levels): frame 0 %.3f, frame %d %.3f\n",
              ours->frames.front().noise_sigma, n - 1, ours->frames.back().noise_sigma);
  std::printf(
      "ours: %lld tracks, %d detected in frame 0, ended klt %d fb %d appearance %d border %d; "
      "%zu full-length, jitter %.4f px\n",
      s.tracks, ours->frames.front().detected, s.ended.klt_lost, s.ended.forward_backward,
      s.ended.appearance, s.ended.border, full.size(), j_ours);
  std::printf(
      "ours, measured ncc (noise_corrected_ncc off): %lld tracks, %d detected in frame 0, "
      "ended appearance %d; %zu full-length, jitter %.4f px\n",
      u.tracks, uncorrected->frames.front().detected, u.ended.appearance, full_unc.size(), j_unc);
  std::printf("stock KLT: %zu corners, %zu full-length, jitter %.4f px\n", klt.corners,
              klt.full.size(), j_klt);
  std::printf(
      "within %.0f px of the edge: ours %zu full-length, jitter %.4f px; KLT %zu, %.4f px; "
      "elsewhere: ours %zu, %.4f px; KLT %zu, %.4f px\n",
      kNearEdgePx, n_edge_ours, je_ours, n_edge_klt, je_klt, n_in_ours, ji_ours, n_in_klt, ji_klt);
  std::printf("jitter standard error (tracks as units): ours %.4f px, KLT %.4f px\n", se_ours,
              se_klt);
  std::printf("same corners (%zu, within 1.5 px): jitter ours %.4f px, KLT %.4f px\n",
              common_ours.size(), jc_ours, jc_klt);
  std::printf("same corners (%zu, one-to-one within %.2f px): jitter ours %.4f px, KLT %.4f px\n",
              wide_ours.size(), wide, jw_ours, jw_klt);
  ASSERT_EQ(ours->frames.size(), size_t(n));
  // Nothing in the image changes: a feature ends only at the border or by
  // the forward-backward check (measured ncc: 583 of 1222 ended by the
  // appearance test), and those found in the first frame live to the last.
  EXPECT_LE(s.ended.appearance, s.tracks / 50);
  EXPECT_GE(double(full.size()), 0.99 * ours->frames.front().detected);
  // Issue 13's targets against stock KLT (docs/tracker.md "Real plates"),
  // asserted as stated, no allowance: residual jitter of all full-length
  // tracks no worse than KLT's (the standard errors printed above: the
  // difference is within them, see the docs), and at least as many
  // full-length tracks as KLT has strong corners (near the edge with the
  // template clipped to the image). The jitter on the same corners is
  // printed (not met).
  EXPECT_LE(j_ours, j_klt);
  EXPECT_GE(full.size(), klt.corners);
  std::printf(
      "targets: full-length tracks %zu (KLT corners %zu: %s), jitter %.4f vs %.4f (%s), on the "
      "same corners %.4f vs %.4f (%s)\n",
      full.size(), klt.corners, full.size() >= klt.corners ? "met" : "NOT MET", j_ours, j_klt,
      j_ours <= j_klt ? "met" : "NOT MET", jc_ours, jc_klt, jc_ours <= jc_klt ? "met" : "NOT MET");
}

// The handheld shot of the accuracy test (96 frames, 640 x 360, the same
// scene, textures and lens) rendered noise-free and made to look like a
// real 8-bit camera's output: a slight defocus (Gaussian blur, sigma 0.6
// px), sensor noise of variance 0.36 + 0.0075 DN (8-bit grey levels: read
// noise 0.6 plus a Poisson-like term; 1.2 levels at EuRoC's mean grey of
// 145, its measured level), 8-bit quantisation and a JPEG round trip at
// quality 90 (cv::imencode / imdecode), written as 8-bit PNG next to the
// shot's lens and IMU files. Seeded: the same bytes every run (kept in the
// build tree between runs).
std::string MakeSensorNoiseShot(const test_util::Shot& clean) {
  const fs::path dir = fs::path(PT_BINARY_DIR) / "test_scratch" / "tracker_handheld96_sensor";
  char last[64];
  std::snprintf(last, sizeof last, "frame_%06u.png", clean.shot.frames.back().frame);
  if (fs::exists(dir / "images" / last)) return dir.string();
  fs::remove_all(dir);
  fs::create_directories(dir / "images");
  for (const auto& e : fs::directory_iterator(clean.dir)) {
    if (e.is_regular_file()) fs::copy_file(e.path(), dir / e.path().filename());
  }
  synth::RenderOptions r;  // as test_util::RenderShot, without the noise
  r.seed = 1;
  r.noise = false;
  synth::TextureSpec plain;
  plain.kind = synth::TextureKind::kFlat;
  r.textures[synth::kPlainTexture] = plain;
  synth::PlateRenderer renderer(clean.shot, clean.shot.scene, r);
  cv::RNG rng(13);
  std::vector<uint16_t> px;
  for (size_t i = 0; i < clean.shot.frames.size(); ++i) {
    renderer.RenderPixels(i, &px);
    cv::Mat g(renderer.height(), renderer.width(), CV_32F);
    for (int y = 0; y < g.rows; ++y) {
      for (int x = 0; x < g.cols; ++x) {
        g.at<float>(y, x) = float(255.0 / 65535.0 * px[size_t(y) * size_t(g.cols) + size_t(x)]);
      }
    }
    cv::GaussianBlur(g, g, cv::Size(0, 0), 0.6);
    cv::Mat n(g.size(), CV_32F), sd;
    rng.fill(n, cv::RNG::NORMAL, 0.0, 1.0);
    cv::sqrt(0.36 + 0.0075 * cv::max(g, 0.0), sd);
    const cv::Mat noisy = g + n.mul(sd);
    cv::Mat u8;
    noisy.convertTo(u8, CV_8U);  // rounds and saturates
    std::vector<uint8_t> jpg;
    cv::imencode(".jpg", u8, jpg, {cv::IMWRITE_JPEG_QUALITY, 90});
    const cv::Mat back = cv::imdecode(jpg, cv::IMREAD_GRAYSCALE);
    Image out = Image::Make(back.cols, back.rows, 1, PixelDepth::kU8);
    for (int y = 0; y < back.rows; ++y) {
      for (int x = 0; x < back.cols; ++x) out.u16[out.index(x, y, 0)] = back.at<uint8_t>(y, x);
    }
    char name[64];
    std::snprintf(name, sizeof name, "frame_%06u.png", clean.shot.frames[i].frame);
    const Status st = WriteImage((dir / "images" / name).string(), out);
    EXPECT_TRUE(st.ok()) << st.error();
  }
  return dir.string();
}

// Frame-to-frame survivals: observations that continue their track from
// the previous frame.
long long Survivals(const std::vector<TrackObservation>& obs) {
  std::map<long long, long long> last;
  long long n = 0;
  for (const auto& o : obs) {
    auto it = last.find(o.track);
    if (it != last.end() && it->second == o.frame - 1) ++n;
    last[o.track] = o.frame;
  }
  return n;
}

TEST(RealPlates, RenderWithSensorNoiseAgainstTruth) {
  static test_util::Shot* clean = test_util::RenderShot("tracker_handheld96", "handheld", 96);
  const std::string dir = MakeSensorNoiseShot(*clean);
  struct Run {
    const char* name;
    std::string dir;
    bool corrected;
  };
  std::map<std::string, std::pair<long long, test_util::Scored>> out;
  for (const Run& r : {Run{"clean render", clean->dir, true}, Run{"sensor noise", dir, true},
                       Run{"sensor noise, measured ncc", dir, false}}) {
    TrackOptions o = test_util::TestOptions();
    o.noise_corrected_ncc = r.corrected;
    auto res = TrackShot(r.dir, o);
    ASSERT_TRUE(res.ok()) << res.error();
    const auto& st = res->stats;
    const test_util::Scored sc = test_util::ScoreAgainstRayCast(*clean, res->observations);
    std::printf(
        "%s: noise sigma %.2f; %lld tracks, mean length %.1f, %lld survivals; ended klt %d fb "
        "%d appearance %d verification %d border %d; ray-cast median %.4f p95 %.4f px\n",
        r.name, res->frames.front().noise_sigma, st.tracks, st.mean_track_length,
        Survivals(res->observations), st.ended.klt_lost, st.ended.forward_backward,
        st.ended.appearance, st.ended.verification, st.ended.border,
        test_util::Percentile(sc.err, 0.5), test_util::Percentile(sc.err, 0.95));
    out[r.name] = {Survivals(res->observations), sc};
  }
  const auto& noisy = out["sensor noise"];
  ASSERT_GT(noisy.second.err.size(), 5000u);
  // The accuracy test's targets hold on the degraded plate, and it is
  // tracked as far as the clean one (frame-to-frame survivals within 5%).
  EXPECT_LE(test_util::Percentile(noisy.second.err, 0.5), 0.1);
  EXPECT_LE(test_util::Percentile(noisy.second.err, 0.95), 0.5);
  EXPECT_GE(double(noisy.first), 0.95 * double(out["clean render"].first));
}

}  // namespace
}  // namespace pt::tracker
