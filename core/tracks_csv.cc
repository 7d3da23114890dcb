// ReadTracksCsv (tracks_csv.h).
#include "core/tracks_csv.h"

#include <algorithm>
#include <map>
#include <utility>

#include "core/csv.h"

namespace pt {

Result<std::vector<TrackRow>> ReadTracksCsv(const std::string& path,
                                            const TracksCsvOptions& options) {
  using R = Result<std::vector<TrackRow>>;
  auto table = CsvTable::Read(path, {"frame", "track", "u", "v"});
  if (!table.ok()) return R::Fail(table.error());
  std::vector<TrackRow> rows;
  rows.reserve(table->rows());
  const double W = options.image_width, H = options.image_height;
  std::map<std::pair<long long, long long>, int> seen;  // (frame, track) -> line
  for (size_t r = 0; r < table->rows(); ++r) {
    auto fr = table->GetInt(r, "frame");
    if (!fr.ok()) return R::Fail(fr.error());
    auto tr = table->GetInt(r, "track");
    if (!tr.ok()) return R::Fail(tr.error());
    auto u = table->GetDouble(r, "u");
    if (!u.ok()) return R::Fail(u.error());
    auto v = table->GetDouble(r, "v");
    if (!v.ok()) return R::Fail(v.error());
    const int line = table->line(r);
    const auto dup = seen.emplace(std::make_pair(*fr, *tr), line);
    if (!dup.second) {
      return R::Fail(path + ": line " + std::to_string(line) + ": frame " + std::to_string(*fr) +
                     ", track " + std::to_string(*tr) + " already given at line " +
                     std::to_string(dup.first->second));
    }
    if (W > 0 && H > 0) {
      const double du = std::max(-0.5 - *u, *u - (W - 0.5));
      const double dv = std::max(-0.5 - *v, *v - (H - 0.5));
      if (du > W || dv > H) {
        return R::Fail(path + ": line " + std::to_string(line) + ": (u, v) = (" +
                       std::to_string(*u) + ", " + std::to_string(*v) + ") px is far outside the " +
                       std::to_string(int(W)) + "x" + std::to_string(int(H)) +
                       " image (wrong units or a damaged file?)");
      }
    }
    rows.push_back({*fr, *tr, Eigen::Vector2d(*u, *v), line});
  }
  return rows;
}

}  // namespace pt
