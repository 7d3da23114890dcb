// The euroc_replay scenario on the REAL recording (EuRoC V1_02_medium, 40 s
// excerpt, ../shared/reference/data/vi/euroc_V1_02_medium_40s_kimera; README
// there): the written shot passes the independent checker; decoding its
// kdi.bin with our own decoder gives back the recorded samples (linearly
// interpolated onto the lens clocks) within the K61 int16 rounding; the truth
// is the ground truth at the GT times; the decoded IMU preintegrated over 1 s
// windows with the GT biases reproduces the GT as well as the recording itself
// does; each cut has its frame count and its rest (or none). The recording is
// parsed here with a reader of the test's own (not replay.h's).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/csv.h"
#include "datasets_synth/replay.h"
#include "datasets_synth/synth.h"
#include "imu/decode.h"
#include "imu/preintegration.h"
#include "lensmodel/camera.h"
#include "lensmodel/shot_lens.h"

namespace pt::synth {
namespace {

namespace fs = std::filesystem;
using Eigen::Vector3d;

const std::string kDir =
    std::string(PT_SHARED_DIR) + "/reference/data/vi/euroc_V1_02_medium_40s_kimera/";

std::string RunCommand(const std::string& cmd, int* code) {
  std::string out;
  FILE* f = popen((cmd + " 2>&1").c_str(), "r");
  if (!f) return "popen failed";
  char buf[512];
  while (fgets(buf, sizeof(buf), f)) out += buf;
  const int st = pclose(f);
  *code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return out;
}

// The test's own reader: int64 time stamp, then doubles.
struct Row {
  int64_t t;
  std::vector<double> v;
};
std::vector<Row> ReadRows(const std::string& path) {
  std::ifstream in(path);
  std::vector<Row> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string f;
    Row r;
    std::getline(ss, f, ',');
    r.t = std::stoll(f);
    while (std::getline(ss, f, ',')) r.v.push_back(std::stod(f));
    rows.push_back(r);
  }
  return rows;
}
const std::vector<Row>& Imu() {
  static const std::vector<Row> r = ReadRows(kDir + "imu0/data.csv");
  return r;
}
const std::vector<Row>& Gt() {
  static const std::vector<Row> r = ReadRows(kDir + "gt0/data.csv");
  return r;
}

double Median(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  return x.empty() ? NAN : x[x.size() / 2];
}

// Recording time (ns) at lens time 0, from params.json.
int64_t TZero(const std::string& dir) {
  std::ifstream f(dir + "/truth/params.json");
  const nlohmann::json p = nlohmann::json::parse(f);
  return p["scenario_details"]["recording_time_at_lens_zero_ns"].get<int64_t>();
}

SynthOptions ReplayOptionsFor(const std::string& cut, uint64_t seed = 1) {
  SynthOptions o;
  o.scenario = "euroc_replay";
  o.seed = seed;
  o.replay.cut = cut;
  return o;
}

std::string ShotDir(const std::string& name) {
  return (fs::path(PT_BINARY_DIR) / "synth_test_tmp" / ("replay_" + name)).string();
}

// Builds, writes and checks a shot; returns it.
SynthShot WriteAndCheck(const SynthOptions& o, const std::string& name) {
  auto shot = BuildSynthShot(o);
  EXPECT_TRUE(shot.ok()) << shot.error();
  if (!shot.ok()) return {};
  const std::string dir = ShotDir(name);
  fs::remove_all(dir);
  const Status st = WriteSynthShot(dir, *shot);
  EXPECT_TRUE(st.ok()) << st.error();
  int code = -1;
  const std::string out =
      RunCommand("python3 " + std::string(PT_SHARED_DIR) + "/tools/check_shot.py " + dir, &code);
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find(" 0 problem(s)"), std::string::npos) << out;
  return std::move(shot).value();
}

// ---------------------------------------------------------------------------

TEST(ReplayCsv, MalformedInputNamesFileLineAndField) {
  const fs::path dir = fs::path(PT_BINARY_DIR) / "synth_test_tmp" / "replay_bad_csv";
  fs::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) {
    const std::string p = (dir / name).string();
    std::ofstream(p) << text;
    return p;
  };
  const std::string head = "#timestamp [ns],w_x,w_y,w_z,a_x,a_y,a_z\n";
  const std::string good1 = "1000,0.1,0.2,0.3,9.8,0,0\n", good2 = "6000,0.1,0.2,0.3,9.8,0,0\n";
  {
    const std::string p = write("nan.csv", head + good1 + "6000,0.1,abc,0.3,9.8,0,0\n");
    auto r = ReadEurocImuCsv(p);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().find(p + ": line 3, field 3 (w_y): 'abc' is not a number"),
              std::string::npos)
        << r.error();
  }
  {
    const std::string p = write("short.csv", head + good1 + good2 + "11000,0.1,0.2\n");
    auto r = ReadEurocImuCsv(p);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().find(p + ": line 4: 3 fields, expected 7"), std::string::npos)
        << r.error();
  }
  {
    const std::string p = write("order.csv", head + good2 + good1);
    auto r = ReadEurocImuCsv(p);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().find(p + ": line 3, field 1 (t_ns)"), std::string::npos) << r.error();
    EXPECT_NE(r.error().find("does not increase"), std::string::npos) << r.error();
  }
  {
    const std::string p = write("inf.csv", head + good1 + "6000,0.1,0.2,0.3,inf,0,0\n");
    auto r = ReadEurocImuCsv(p);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().find(p + ": line 3, field 5 (a_x): 'inf' is not finite"),
              std::string::npos)
        << r.error();
  }
  {
    const std::string p =
        write("quat.csv",
              "#gt\n1000,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0\n6000,0,0,0,0.5,0,0,0,0,0,0,0,0,0,0,0,0\n");
    auto r = ReadEurocGroundTruthCsv(p);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().find(p + ": line 3: quaternion norm"), std::string::npos) << r.error();
  }
  // Through the generator: the error reaches BuildSynthShot's result.
  SynthOptions o = ReplayOptionsFor("full");
  o.replay.imu_csv = write("nan2.csv", head + good1 + "6000,x,0.2,0.3,9.8,0,0\n");
  auto shot = BuildSynthShot(o);
  ASSERT_FALSE(shot.ok());
  EXPECT_NE(shot.error().find(o.replay.imu_csv + ": line 3, field 2 (w_x)"), std::string::npos)
      << shot.error();
  o.replay.imu_csv = (dir / "missing.csv").string();
  shot = BuildSynthShot(o);
  ASSERT_FALSE(shot.ok());
  EXPECT_NE(shot.error().find("missing.csv: cannot open"), std::string::npos) << shot.error();
  // A cut longer than the recording.
  o = ReplayOptionsFor("full");
  o.replay.duration_s = 60;
  shot = BuildSynthShot(o);
  ASSERT_FALSE(shot.ok());
  EXPECT_NE(shot.error().find("do not fit"), std::string::npos) << shot.error();
}

// The interpolated ground truth: exact at the rows; its derivatives are those
// of its pose (numerical differences inside intervals); the rate continuous
// across knots.
TEST(ReplayTrajectory, ExactAtRowsAndSelfConsistent) {
  auto gt = ReadEurocGroundTruthCsv(kDir + "gt0/data.csv");
  ASSERT_TRUE(gt.ok()) << gt.error();
  auto g = std::make_shared<const EurocGroundTruth>(std::move(gt).value());
  const int64_t t_zero = g->t_ns[100];
  const GroundTruthTrajectory traj(g, t_zero);
  double worst_p = 0, worst_r = 0, worst_v = 0;
  for (size_t i = 0; i < g->t_ns.size(); i += 7) {
    const BodyState s = traj.At(traj.RowTime(i));
    worst_p = std::max(worst_p, (s.p_W_B - g->p_W[i]).norm());
    worst_v = std::max(worst_v, (s.v_W - g->v_W[i]).norm());
    worst_r = std::max(worst_r, (g->R_W_B[i].inverse() * s.R_W_B).log().norm());
  }
  EXPECT_LT(worst_p, 1e-9);
  EXPECT_LT(worst_v, 1e-9);
  EXPECT_LT(worst_r, 1e-9);
  // Derivatives inside intervals (central differences, h = 1e-5 s).
  const double h = 1e-5;
  double e_v = 0, e_a = 0, e_w = 0, e_al = 0, e_jump = 0;
  for (size_t i = 150; i < 1500; i += 37) {
    const double t = traj.RowTime(i) + 0.4 * (traj.RowTime(i + 1) - traj.RowTime(i));
    const BodyState s = traj.At(t), sp = traj.At(t + h), sm = traj.At(t - h);
    e_v = std::max(e_v, ((sp.p_W_B - sm.p_W_B) / (2 * h) - s.v_W).norm() / (1 + s.v_W.norm()));
    e_a = std::max(e_a, ((sp.v_W - sm.v_W) / (2 * h) - s.a_W).norm() / (1 + s.a_W.norm()));
    const Vector3d w_num = (sm.R_W_B.inverse() * sp.R_W_B).log() / (2 * h);
    e_w = std::max(e_w, (w_num - s.omega_B).norm() / (1 + s.omega_B.norm()));
    e_al = std::max(e_al,
                    ((sp.omega_B - sm.omega_B) / (2 * h) - s.alpha_B).norm() / (1 + s.alpha_B.norm()));
    // The rate at a knot from both sides.
    const double tk = traj.RowTime(i + 1);
    e_jump = std::max(e_jump, (traj.At(tk - 1e-9).omega_B - traj.At(tk + 1e-9).omega_B).norm());
  }
  std::printf("GT interpolation: rel. derivative errors v %.1e a %.1e w %.1e alpha %.1e; "
              "rate jump at knots %.1e rad/s\n",
              e_v, e_a, e_w, e_al, e_jump);
  EXPECT_LT(e_v, 1e-6);
  EXPECT_LT(e_a, 1e-5);
  EXPECT_LT(e_w, 1e-6);
  EXPECT_LT(e_al, 1e-4);
  EXPECT_LT(e_jump, 1e-5);
  EXPECT_THROW(traj.At(traj.first_s() - 0.01), std::out_of_range);
}

// Frames on the GT rows (40 fps, no drift, td 0): truth/camera.csv is
// T_W_B(GT row) T_B_C(frames.csv row) with lensmodel's CameraPoseInBody.
TEST(EurocReplay, CameraTruthIsTheGroundTruthAtItsRows) {
  SynthOptions o = ReplayOptionsFor("mid_flight");
  o.fps = 40;
  o.clock_drift_ppm = 0;
  o.td_s = 0;
  o.frames = 120;
  const SynthShot shot = WriteAndCheck(o, "on_rows");
  const std::string dir = ShotDir("on_rows");
  const int64_t t_zero = TZero(dir);
  auto lens = ShotLens::Load(dir);
  ASSERT_TRUE(lens.ok()) << lens.error();
  auto cam = CsvTable::Read(dir + "/truth/camera.csv",
                            {"frame", "time_s", "tx", "ty", "tz", "qw", "qx", "qy", "qz"});
  ASSERT_TRUE(cam.ok());
  ASSERT_EQ(cam->rows(), 120u);
  int matched = 0;
  double worst_p = 0, worst_r = 0;
  for (size_t k = 0; k < cam->rows(); ++k) {
    const double t = *cam->GetDouble(k, "time_s");
    const int64_t t_rec = t_zero + int64_t(std::llround(t * 1e9));
    auto it = std::lower_bound(Gt().begin(), Gt().end(), t_rec - 1000,
                               [](const Row& r, int64_t x) { return r.t < x; });
    ASSERT_NE(it, Gt().end());
    ASSERT_LE(std::abs(it->t - t_rec), 1000) << "frame " << k << " is not on a GT row";
    ++matched;
    const Eigen::Quaterniond q(it->v[3], it->v[4], it->v[5], it->v[6]);
    Eigen::Isometry3d T_W_B = Eigen::Isometry3d::Identity();
    T_W_B.linear() = q.normalized().toRotationMatrix();
    T_W_B.translation() = Vector3d(it->v[0], it->v[1], it->v[2]);
    const FrameLensRow& row = lens->frames()[k];
    auto params = lens->ParamsAtFrame(row.frame);
    ASSERT_TRUE(params.ok());
    const Eigen::Isometry3d T_W_C =
        T_W_B * CameraPoseInBody(params->cx_mm, params->cy_mm, row.entrance_pupil_mm);
    const Vector3d p(*cam->GetDouble(k, "tx"), *cam->GetDouble(k, "ty"), *cam->GetDouble(k, "tz"));
    const Eigen::Quaterniond qc(*cam->GetDouble(k, "qw"), *cam->GetDouble(k, "qx"),
                                *cam->GetDouble(k, "qy"), *cam->GetDouble(k, "qz"));
    worst_p = std::max(worst_p, (p - T_W_C.translation()).norm());
    worst_r = std::max(worst_r, Eigen::AngleAxisd(qc.toRotationMatrix().transpose() *
                                                  T_W_C.linear())
                                    .angle());
  }
  std::printf("camera.csv on %d GT rows: max %.2e m, %.2e rad\n", matched, worst_p, worst_r);
  EXPECT_EQ(matched, 120);
  EXPECT_LT(worst_p, 1e-8);
  EXPECT_LT(worst_r, 1e-8);
}

// Preintegration of 1 s windows from GT row i to row i + 40 (g = (0, 0,
// -9.81), EuRoC's), the GT biases of row i: rotation, position errors.
struct PreintFigures {
  std::vector<double> rot_deg, pos_cm;
};
PreintFigures PreintegrateAgainstGt(const std::vector<ImuSample>& accel,
                                    const std::vector<ImuSample>& gyro, int64_t t_zero_rec,
                                    const std::vector<size_t>& rows) {
  PreintFigures f;
  const Vector3d g(0, 0, -9.81);
  for (size_t i : rows) {
    const Row &ri = Gt()[i], &rj = Gt()[i + 40];
    const int64_t t0 = ri.t - t_zero_rec, t1 = rj.t - t_zero_rec;
    if (!CoversWindow(accel, gyro, t0, t1)) continue;
    ImuBias b;
    b.gyro = Vector3d(ri.v[10], ri.v[11], ri.v[12]);
    b.accel = Vector3d(ri.v[13], ri.v[14], ri.v[15]);
    const PreintegratedImu pim = PreintegrateTwoClock(accel, gyro, t0, t1, b, ImuNoiseParams(), false);
    auto state = [](const Row& r) {
      NavState<double> x;
      x.p_W_B = Vector3d(r.v[0], r.v[1], r.v[2]);
      x.R_W_B = SO3d(Eigen::Quaterniond(r.v[3], r.v[4], r.v[5], r.v[6]).normalized());
      x.v_W = Vector3d(r.v[7], r.v[8], r.v[9]);
      return x;
    };
    const NavState<double> xj = PredictState<double>(pim, g, state(ri), b.accel, b.gyro, 0.0);
    const NavState<double> tj = state(rj);
    f.rot_deg.push_back((tj.R_W_B.inverse() * xj.R_W_B).log().norm() * 180 / M_PI);
    f.pos_cm.push_back((xj.p_W_B - tj.p_W_B).norm() * 100);
  }
  return f;
}

// The whole flight: checker, frame count, tracks, the IMU round trip through
// our decoder, preintegration against the GT, rest at the start.
TEST(EurocReplay, FullFlight) {
  const SynthShot shot = WriteAndCheck(ReplayOptionsFor("full"), "full");
  ASSERT_FALSE(shot.frames.empty());
  const std::string dir = ShotDir("full");
  const int64_t t_zero = TZero(dir);
  const int n = int(shot.frames.size());
  // Frame count: the last frame (plus td, half a frame of shutter, 10 ms)
  // inside the recording, one more frame not.
  const int64_t end = std::min(Imu().back().t, Gt().back().t);
  const double tail = shot.options.td_s + 0.5 / shot.options.fps + 0.01;
  const double T = shot.schedule.interval_s;
  EXPECT_LE(t_zero + ((n - 1) * T + tail) * 1e9, double(end));
  EXPECT_GT(t_zero + (n * T + tail) * 1e9, double(end));
  EXPECT_EQ(t_zero, std::max(Imu().front().t, Gt().front().t) + 150'000'000);
  std::printf("full flight: %d frames (%.2f s)\n", n, n * T);
  EXPECT_GT(n, 900);
  // Tracks per frame (the brief: ~300 visible).
  double mean = 0;
  int lo = 1 << 30;
  for (int v : shot.tracks.visible_per_frame) {
    mean += v;
    lo = std::min(lo, v);
  }
  mean /= n;
  std::printf("tracks per frame: mean %.1f, min %d, %d tracks, %zu observations\n", mean, lo,
              shot.tracks.n_tracks, shot.tracks.observations.size());
  EXPECT_GT(mean, 250);
  EXPECT_LT(mean, 400);
  EXPECT_GT(lo, 80);
  EXPECT_EQ(shot.imu.stats[0].n_clipped + shot.imu.stats[1].n_clipped, 0);

  // Every generated sample is the recording linearly interpolated at its
  // time (the test's own interpolation of the csv).
  double worst_interp = 0;
  for (int s = 0; s < 2; ++s) {
    for (const SimSample& x : shot.imu.samples[size_t(s)]) {
      const int64_t dt_ns = int64_t(std::floor(x.t * 1e9));
      const int64_t t_rec = t_zero + dt_ns;
      auto it = std::upper_bound(Imu().begin(), Imu().end(), t_rec,
                                 [](int64_t v, const Row& r) { return v < r.t; });
      ASSERT_TRUE(it != Imu().begin() && it != Imu().end());
      const Row &b = *it, &a = *(it - 1);
      const double u = (double(t_rec - a.t) + (x.t * 1e9 - double(dt_ns))) / double(b.t - a.t);
      const int c = s == 0 ? 3 : 0;  // accel columns 3-5, gyro 0-2
      const Vector3d want((1 - u) * a.v[c] + u * b.v[c], (1 - u) * a.v[c + 1] + u * b.v[c + 1],
                          (1 - u) * a.v[c + 2] + u * b.v[c + 2]);
      worst_interp = std::max(worst_interp, (x.meas - want).cwiseAbs().maxCoeff());
    }
  }
  std::printf("resampling against the csv: max %.2e\n", worst_interp);
  EXPECT_LT(worst_interp, 1e-9);

  // Our decoder gives back the samples within the K61 rounding: half an LSB
  // per raw axis through the calibration's rows (2% for the gyro's squared
  // terms and float32).
  auto dec = DecodeShotImu(dir);
  ASSERT_TRUE(dec.ok()) << dec.error();
  EXPECT_EQ(dec->polls.size(), size_t(n));
  EXPECT_EQ(dec->report.age_check_failures, 0);
  EXPECT_EQ(dec->report.dropped_polls, 0);
  const std::vector<ImuSample>* decoded[2] = {&dec->accel, &dec->gyro};
  for (int s = 0; s < 2; ++s) {
    std::vector<const SimSample*> delivered;
    for (const SimSample& x : shot.imu.samples[size_t(s)])
      if (x.poll >= 0) delivered.push_back(&x);
    ASSERT_EQ(decoded[s]->size(), delivered.size()) << "sensor " << s;
    Vector3d bound;
    for (int i = 0; i < 3; ++i) {
      bound[i] = 0.5 * 1.02 *
                 (s == 0 ? shot.k61.acc.row(i).head<3>().cwiseAbs().sum()
                         : shot.k61.gyro.row(i).head<3>().cwiseAbs().sum());
    }
    double worst_ratio = 0, worst_dt_ticks = 0;
    for (size_t k = 0; k < delivered.size(); ++k) {
      const Vector3d d = ((*decoded[s])[k].value - delivered[k]->meas).cwiseAbs();
      worst_ratio = std::max(worst_ratio, d.cwiseQuotient(bound).maxCoeff());
      if (k >= 8) {
        worst_dt_ticks = std::max(
            worst_dt_ticks, std::abs(double((*decoded[s])[k].t_ns) * 1e-9 - delivered[k]->t) * 150000);
      }
    }
    std::printf("%s round trip: %zu samples, max error %.3f of the rounding bound (%.2e, %.2e, "
                "%.2e), times within %.2f ticks\n",
                s == 0 ? "accel" : "gyro", delivered.size(), worst_ratio, bound[0], bound[1],
                bound[2], worst_dt_ticks);
    EXPECT_LE(worst_ratio, 1.0);
    EXPECT_LT(worst_dt_ticks, 1.5);
  }

  // Preintegration of the decoded stream over 1 s windows from each GT row
  // (every 40th, from the first inside the shot) against the same from the
  // recording itself (200 Hz, one clock).
  std::vector<ImuSample> raw_a, raw_g;
  for (const Row& r : Imu()) {
    raw_g.push_back({r.t - t_zero, Vector3d(r.v[0], r.v[1], r.v[2])});
    raw_a.push_back({r.t - t_zero, Vector3d(r.v[3], r.v[4], r.v[5])});
  }
  std::vector<size_t> rows;
  for (size_t i = 0; i + 40 < Gt().size(); ++i) {
    if (Gt()[i].t < t_zero + 100'000'000) continue;
    if (rows.empty() || i - rows.back() == 40) rows.push_back(i);
  }
  const PreintFigures fd = PreintegrateAgainstGt(dec->accel, dec->gyro, t_zero, rows);
  const PreintFigures fr = PreintegrateAgainstGt(raw_a, raw_g, t_zero, rows);
  const double rd = Median(fd.rot_deg), pd = Median(fd.pos_cm);
  const double rr = Median(fr.rot_deg), pr = Median(fr.pos_cm);
  std::printf("preintegration, 1 s windows with GT biases: decoded shot %zu windows median %.3f "
              "deg %.2f cm (max %.3f deg %.2f cm); recording %zu windows %.3f deg %.2f cm\n",
              fd.rot_deg.size(), rd, pd, *std::max_element(fd.rot_deg.begin(), fd.rot_deg.end()),
              *std::max_element(fd.pos_cm.begin(), fd.pos_cm.end()), fr.rot_deg.size(), rr, pr);
  EXPECT_GE(fd.rot_deg.size(), 36u);
  EXPECT_EQ(fd.rot_deg.size(), fr.rot_deg.size());
  // Published (data README): median 0.07 deg / 2.7 cm per 1 s window. A
  // correct replay lands on it: bounds = the published value plus half a unit
  // of its last digit, plus 10%; and within 10% of the recording's own figures
  // on the same windows (a time shift of one GT interval, a frame or a sign
  // error gives degrees and metres).
  EXPECT_LT(rd, 1.1 * 0.075);
  EXPECT_LT(pd, 1.1 * 2.75);
  EXPECT_LT(std::abs(rd - rr), 0.1 * rr);
  EXPECT_LT(std::abs(pd - pr), 0.1 * pr);

  // The start is at rest (rotors running): GT speed < 0.05 m/s for the
  // first 3 s of the shot, moving by 3.6 s.
  double first_moving = -1;
  for (const FrameTruth& f : shot.frames) {
    if (f.body.v_W.norm() >= 0.05) {
      first_moving = f.time_s;
      break;
    }
  }
  std::printf("at rest until %.3f s\n", first_moving);
  EXPECT_GT(first_moving, 3.0);
  EXPECT_LT(first_moving, 3.6);
}

// The shorter cuts: frame counts, rest or none, determinism and seeds.
TEST(EurocReplay, CutsAndSeeds) {
  const SynthShot st = WriteAndCheck(ReplayOptionsFor("static_start"), "static_start");
  EXPECT_EQ(st.frames.size(), 192u);
  double first_moving = -1;
  for (const FrameTruth& f : st.frames) {
    if (f.body.v_W.norm() >= 0.05) {
      first_moving = f.time_s;
      break;
    }
  }
  EXPECT_GT(first_moving, 3.0);
  EXPECT_LT(first_moving, 3.6);
  // The decoded IMU shows the rest: the gyro minus the GT bias averages to
  // < 0.01 rad/s over the first 3 s, and to more once flying.
  auto dec = DecodeShotImu(ShotDir("static_start"));
  ASSERT_TRUE(dec.ok()) << dec.error();
  auto mean_rate = [&](double t0, double t1) {
    Vector3d s = Vector3d::Zero();
    int n = 0;
    for (const ImuSample& x : dec->gyro) {
      const double t = x.t_ns * 1e-9;
      if (t < t0 || t > t1) continue;
      s += x.value - st.measured_imu->Bias(kGyroSensor, t);
      ++n;
    }
    return (s / std::max(1, n)).norm();
  };
  std::printf("static_start: %zu frames, moving from %.3f s; mean gyro - bias: rest %.4f rad/s, "
              "flight %.4f rad/s\n",
              st.frames.size(), first_moving, mean_rate(0, 3), mean_rate(4, 7.5));
  EXPECT_LT(mean_rate(0, 3), 0.01);

  const SynthShot mid = WriteAndCheck(ReplayOptionsFor("mid_flight"), "mid_flight");
  EXPECT_EQ(mid.frames.size(), 300u);
  double slowest = 1e9;
  for (const FrameTruth& f : mid.frames) slowest = std::min(slowest, f.body.v_W.norm());
  std::printf("mid_flight: %zu frames, slowest %.3f m/s\n", mid.frames.size(), slowest);
  EXPECT_GT(slowest, 0.2);
  // The mid-flight cut is the same recording 10 s later: its first frame is
  // the static_start cut's truth 10 s on (same interpolation, same clock).
  const BodyState later = st.trajectory->At(mid.frames[0].time_s + 10.0);
  EXPECT_LT((later.p_W_B - mid.frames[0].body.p_W_B).norm(), 1e-9);

  // Same seed: the same bytes; another seed: other clocks (kdi.bin), the
  // same motion.
  auto a = BuildSynthShot(ReplayOptionsFor("static_start", 1));
  auto b = BuildSynthShot(ReplayOptionsFor("static_start", 2));
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(EncodeKdiBin(a->imu), EncodeKdiBin(st.imu));
  EXPECT_NE(EncodeKdiBin(b->imu), EncodeKdiBin(st.imu));
  EXPECT_EQ(a->tracks.observations.size(), st.tracks.observations.size());
  EXPECT_LT((b->frames[100].body.p_W_B - st.frames[100].body.p_W_B).norm(), 1e-12);
}

}  // namespace
}  // namespace pt::synth
