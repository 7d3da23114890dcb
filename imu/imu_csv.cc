#include "imu/imu_csv.h"

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "core/csv.h"

namespace pt {

namespace {

// Exact decimal seconds of an int64 ns count: "-0.132636706".
void AppendTime(std::string& out, int64_t t_ns) {
  char buf[48];
  const uint64_t mag = t_ns < 0 ? uint64_t(-(t_ns + 1)) + 1 : uint64_t(t_ns);
  std::snprintf(buf, sizeof buf, "%s%" PRIu64 ".%09" PRIu64, t_ns < 0 ? "-" : "", mag / 1000000000u,
                mag % 1000000000u);
  out += buf;
}

void AppendRows(std::string& out, const char* name, const std::vector<ImuSample>& samples) {
  char buf[160];
  for (const ImuSample& s : samples) {
    out += name;
    out += ',';
    AppendTime(out, s.t_ns);
    std::snprintf(buf, sizeof buf, ",%.10g,%.10g,%.10g\n", s.value.x(), s.value.y(), s.value.z());
    out += buf;
  }
}

}  // namespace

std::string FormatImuCsv(const std::vector<ImuSample>& accel, const std::vector<ImuSample>& gyro,
                         const std::vector<ImuSample>& mag) {
  std::string out;
  out.reserve(64 * (accel.size() + gyro.size() + mag.size()) + 32);
  out += "sensor,t_s,x,y,z\n";
  AppendRows(out, "accel", accel);
  AppendRows(out, "gyro", gyro);
  AppendRows(out, "mag", mag);
  return out;
}

Status WriteImuCsv(const std::string& path, const std::vector<ImuSample>& accel,
                   const std::vector<ImuSample>& gyro, const std::vector<ImuSample>& mag) {
  std::ofstream f(path, std::ios::binary);
  if (!f) return Status::Fail(path + ": cannot open for writing");
  const std::string text = FormatImuCsv(accel, gyro, mag);
  f.write(text.data(), std::streamsize(text.size()));
  f.close();
  if (!f) return Status::Fail(path + ": write failed");
  return Status::Ok();
}

Result<ImuCsvData> ReadImuCsv(const std::string& path) {
  using R = Result<ImuCsvData>;
  auto table = CsvTable::Read(path, {"sensor", "t_s", "x", "y", "z"});
  if (!table.ok()) return R::Fail(table.error());
  const CsvTable& t = table.value();
  ImuCsvData data;
  for (size_t r = 0; r < t.rows(); ++r) {
    const std::string& name = t.field(r, "sensor");
    std::vector<ImuSample>* dst = name == "accel"  ? &data.accel
                                  : name == "gyro" ? &data.gyro
                                  : name == "mag"  ? &data.mag
                                                   : nullptr;
    if (!dst) {
      return R::Fail(path + ": line " + std::to_string(t.line(r)) + ", column sensor: '" + name +
                     "' is not accel, gyro or mag");
    }
    auto ts = t.GetDouble(r, "t_s");
    if (!ts.ok()) return R::Fail(ts.error());
    ImuSample s;
    s.t_ns = std::llround(ts.value() * 1e9);
    const char* cols[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) {
      auto v = t.GetDouble(r, cols[a]);
      if (!v.ok()) return R::Fail(v.error());
      s.value[a] = v.value();
    }
    if (!dst->empty() && s.t_ns < dst->back().t_ns) {
      return R::Fail(path + ": line " + std::to_string(t.line(r)) + ", column t_s: " + name +
                     " sample earlier than the previous " + name + " row");
    }
    dst->push_back(s);
  }
  return data;
}

}  // namespace pt
