// A written synthetic shot: conformance (check_shot.py, an independent
// checker of FORMATS.md), reproducibility, and the readers of other modules
// (lensmodel, imu) seeing what the generator meant. T_B_C is checked against
// the independent sample shot's truth.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/binary_io.h"
#include "core/csv.h"
#include "datasets_synth/synth.h"
#include "imu/decode.h"
#include "lensmodel/camera.h"
#include "lensmodel/lens_data.h"

namespace pt::synth {
namespace {

namespace fs = std::filesystem;

std::string TempShotDir(const std::string& name) {
  const fs::path p = fs::path(PT_BINARY_DIR) / "synth_test_tmp" / name;
  fs::remove_all(p);
  return p.string();
}

std::string RunCommand(const std::string& cmd) {
  std::string out;
  FILE* f = popen((cmd + " 2>&1").c_str(), "r");
  if (!f) return "popen failed";
  char buf[512];
  while (fgets(buf, sizeof(buf), f)) out += buf;
  pclose(f);
  return out;
}

std::string Generate(const std::string& name, SynthOptions o) {
  const std::string dir = TempShotDir(name);
  const Status st = GenerateSynthShot(o, dir);
  EXPECT_TRUE(st.ok()) << st.error();
  return dir;
}

std::vector<std::string> ShotFiles(const std::string& dir) {
  std::vector<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files.push_back(fs::relative(e.path(), dir).string());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(SynthShot, PassesTheIndependentChecker) {
  SynthOptions o;
  o.seed = 3;
  const std::string dir = Generate("check", o);
  const std::string out =
      RunCommand("python3 " + std::string(PT_SHARED_DIR) + "/tools/check_shot.py " + dir);
  EXPECT_NE(out.find(" 0 problem(s)"), std::string::npos) << out;
  EXPECT_NE(out.find("kdi 300 polls"), std::string::npos) << out;
  for (const char* f : {"shot.json", "lens_k61.bin", "lens_distortion.bin", "lens_shading.bin",
                        "kdi.bin", "frames.csv", "truth/body.csv", "truth/camera.csv",
                        "truth/points.csv", "truth/imu_truth.csv", "truth/params.json"}) {
    EXPECT_TRUE(fs::exists(fs::path(dir) / f)) << f;
  }
  EXPECT_EQ(fs::file_size(fs::path(dir) / "lens_k61.bin"), 180u);
  EXPECT_EQ(fs::file_size(fs::path(dir) / "lens_distortion.bin"), 168u);
  EXPECT_EQ(fs::file_size(fs::path(dir) / "lens_shading.bin"), 48u);
}

TEST(SynthShot, DroppedPollsStillConformExceptTheSequenceGap) {
  SynthOptions o;
  o.seed = 3;
  o.frames = 48;
  o.drop_polls = {10, 11, 30};
  const std::string dir = Generate("drop", o);
  const std::string out =
      RunCommand("python3 " + std::string(PT_SHARED_DIR) + "/tools/check_shot.py " + dir);
  // The checker reports each sequence gap as dropped polls, and nothing else.
  EXPECT_NE(out.find(" 2 problem(s)"), std::string::npos) << out;
  EXPECT_NE(out.find("dropped polls"), std::string::npos) << out;
  auto imu = DecodeShotImu(dir);
  ASSERT_TRUE(imu.ok()) << imu.error();
  EXPECT_EQ(imu->report.dropped_polls, 3);
  EXPECT_EQ(imu->polls.size(), 45u);

  // The lens may instead keep the bursts for the next poll: nothing is lost,
  // the decoder accepts the older bursts, and every true sample is decoded.
  o.dropped_bursts_carry_over = true;
  const std::string dir2 = Generate("drop_carry", o);
  auto shot = BuildSynthShot(o);
  ASSERT_TRUE(shot.ok());
  size_t lost = 0;
  for (const SimBurst& b : shot->imu.bursts) lost += b.poll < 0 ? 1 : 0;
  EXPECT_EQ(lost, 0u);
  auto imu2 = DecodeShotImu(dir2);
  ASSERT_TRUE(imu2.ok()) << imu2.error();
  EXPECT_EQ(imu2->report.dropped_polls, 3);
  EXPECT_TRUE(imu2->report.rejected.empty());
  EXPECT_EQ(imu2->accel.size(), shot->imu.samples[0].size());
  EXPECT_EQ(imu2->gyro.size(), shot->imu.samples[1].size());
}

TEST(SynthShot, SameSeedSameBytesDifferentSeedDifferent) {
  SynthOptions o;
  o.seed = 77;
  o.frames = 60;
  const std::string a = Generate("seed_a", o), b = Generate("seed_b", o);
  o.seed = 78;
  const std::string c = Generate("seed_c", o);
  const std::vector<std::string> files = ShotFiles(a);
  ASSERT_EQ(files, ShotFiles(b));
  ASSERT_GE(files.size(), 11u);
  for (const std::string& f : files) {
    EXPECT_EQ(*ReadFileBytes(a + "/" + f), *ReadFileBytes(b + "/" + f)) << f;
  }
  for (const char* f : {"kdi.bin", "lens_k61.bin", "truth/imu_truth.csv", "truth/params.json"}) {
    EXPECT_NE(*ReadFileBytes(a + "/" + f), *ReadFileBytes(c + "/" + std::string(f))) << f;
  }
}

TEST(SynthShot, LensmodelReadersSeeTheTruthLens) {
  SynthOptions o;
  o.frames = 24;
  const std::string dir = Generate("lens", o);
  auto shot = BuildSynthShot(o);
  ASSERT_TRUE(shot.ok());
  auto lens = ReadLensData(dir + "/lens_distortion.bin");
  ASSERT_TRUE(lens.ok()) << lens.error();
  auto rows = ReadFramesCsv(dir + "/frames.csv");
  ASSERT_TRUE(rows.ok()) << rows.error();
  ASSERT_EQ(rows->size(), shot->frames.size());
  for (size_t k = 0; k < rows->size(); ++k) {
    const FrameTruth& f = shot->frames[k];
    const FrameLensRow& r = (*rows)[k];
    EXPECT_EQ(r.frame, f.frame);
    EXPECT_EQ(r.focus_mm, f.focus_mm);
    EXPECT_EQ(r.tstop, f.tstop);
    EXPECT_NEAR(r.entrance_pupil_mm, f.entrance_pupil_mm, 1e-9);
    const LensParams p = EvaluateLensParams(*lens, r.focus_mm);
    EXPECT_NEAR(p.cx_mm, f.cx_mm, 1e-12);
    EXPECT_NEAR(p.cy_mm, f.cy_mm, 1e-12);
    // lensmodel's T_B_C (its own code) equals the generator's.
    const Eigen::Isometry3d T = CameraPoseInBody(p.cx_mm, p.cy_mm, r.entrance_pupil_mm);
    const SE3d mine = SynthT_B_C(f.cx_mm, f.cy_mm, f.entrance_pupil_mm);
    EXPECT_LT((T.translation() - mine.translation()).norm(), 1e-12);
    EXPECT_LT((T.rotation() - mine.so3().matrix()).norm(), 1e-12);
  }
  // A realistic 32 mm: f about 32 mm at 3 m focus, pupil ~117 mm.
  EXPECT_NEAR(EvaluateLensParams(*lens, 3000.0).f_mm, 32.0, 0.5);
}

// Reads truth/<name>.csv as rows of doubles, by column name.
struct Table {
  CsvTable t;
  double at(size_t row, const std::string& col) const { return *t.GetDouble(row, col); }
};
Table ReadTable(const std::string& path) {
  auto t = CsvTable::Read(path);
  if (!t.ok()) throw std::runtime_error(t.error());
  return Table{std::move(t).value()};
}
SE3d PoseRow(const Table& tab, size_t r) {
  const Eigen::Quaterniond q(tab.at(r, "qw"), tab.at(r, "qx"), tab.at(r, "qy"), tab.at(r, "qz"));
  return SE3d(q, Eigen::Vector3d(tab.at(r, "tx"), tab.at(r, "ty"), tab.at(r, "tz")));
}

TEST(SynthT_B_C, ReproducesTheIndependentSampleShotCamera) {
  // The sample shot's writer is not pupiltrack: its camera.csv = body.csv *
  // T_B_C(cx, cy, pupil) is the oracle for our T_B_C (ERRATA).
  const std::string s = std::string(PT_SHARED_DIR) + "/reference/sample_shots/";
  for (const char* shot : {"cooke_example", "handheld_48"}) {
    const Table body = ReadTable(s + shot + "/truth/body.csv");
    const Table cam = ReadTable(s + shot + "/truth/camera.csv");
    const Table lens = ReadTable(s + shot + "/truth/frames_lens.csv");
    ASSERT_EQ(body.t.rows(), cam.t.rows());
    for (size_t r = 0; r < body.t.rows(); r += 7) {
      const SE3d T_W_C = PoseRow(body, r) * SynthT_B_C(lens.at(r, "cx"), lens.at(r, "cy"),
                                                       lens.at(r, "entrance_pupil_mm"));
      const SE3d expected = PoseRow(cam, r);
      // camera.csv prints 10 decimals (m) and 12 (quaternion).
      EXPECT_LT((T_W_C.translation() - expected.translation()).norm(), 1e-9) << shot << r;
      EXPECT_LT((T_W_C.so3().inverse() * expected.so3()).log().norm(), 1e-10) << shot << r;
    }
  }
}

TEST(SynthShot, TruthFilesAgreeWithTheBuiltShot) {
  SynthOptions o;
  o.frames = 36;
  o.seed = 9;
  const std::string dir = Generate("truth", o);
  auto shot = BuildSynthShot(o);
  ASSERT_TRUE(shot.ok());
  const Table body = ReadTable(dir + "/truth/body.csv");
  const Table cam = ReadTable(dir + "/truth/camera.csv");
  ASSERT_EQ(body.t.rows(), 36u);
  const double T = shot->schedule.interval_s;
  for (size_t r = 0; r < body.t.rows(); ++r) {
    // Exposure time = poll time + td on the lens clock; poll 0 at zero.
    EXPECT_NEAR(body.at(r, "time_s"), r * T + o.td_s, 1e-9);
    const SE3d T_W_B = PoseRow(body, r), T_W_C = PoseRow(cam, r);
    const FrameTruth& f = shot->frames[r];
    const SE3d T_B_C = T_W_B.inverse() * T_W_C;
    const SE3d want = SynthT_B_C(f.cx_mm, f.cy_mm, f.entrance_pupil_mm);
    EXPECT_LT((T_B_C.translation() - want.translation()).norm(), 1e-9);
    EXPECT_LT((T_B_C.so3().inverse() * want.so3()).log().norm(), 1e-10);
  }
  // imu_truth.csv: one row per generated sample and per poll.
  const Table imu = ReadTable(dir + "/truth/imu_truth.csv");
  EXPECT_EQ(imu.t.rows(),
            shot->imu.samples[0].size() + shot->imu.samples[1].size() + shot->imu.polls.size());
}

}  // namespace
}  // namespace pt::synth
