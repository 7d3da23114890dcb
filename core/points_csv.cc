// ReadPointsCsv (points_csv.h).
#include "core/points_csv.h"

#include <set>

#include "core/csv.h"

namespace pt {

Result<std::vector<PointRow>> ReadPointsCsv(const std::string& path) {
  using R = Result<std::vector<PointRow>>;
  auto t = CsvTable::Read(path, {"point", "x", "y", "z"});
  if (!t.ok()) return R::Fail(t.error());
  std::vector<PointRow> rows;
  rows.reserve(t->rows());
  std::set<long long> seen;
  for (size_t i = 0; i < t->rows(); ++i) {
    auto id = t->GetInt(i, "point");
    if (!id.ok()) return R::Fail(id.error());
    double p[3];
    const char* cols[3] = {"x", "y", "z"};
    for (int c = 0; c < 3; ++c) {
      auto x = t->GetDouble(i, cols[c]);
      if (!x.ok()) return R::Fail(x.error());
      p[c] = *x;
    }
    if (!seen.insert(*id).second) {
      return R::Fail(path + ": line " + std::to_string(t->line(i)) + ": point " +
                     std::to_string(*id) + " appears twice");
    }
    rows.push_back({*id, Eigen::Vector3d(p[0], p[1], p[2])});
  }
  return rows;
}

}  // namespace pt
