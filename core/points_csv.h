// points.csv, the one reader of the format (../shared/spec/FORMATS.md "A
// solve's output folder"; truth/points.csv has the same columns):
//
//   point,x,y,z
//   17,0.52,3.1,1.25
//
// point: the landmark's id (= its track id in tracks.csv); x, y, z: p_W,
// metres. Further columns are ignored. Errors name the file and line (and
// column): a field that is not an integer / finite number, a point given
// twice. The writer is solver/outputs.h WritePointsCsv.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/result.h"

namespace pt {

struct PointRow {
  long long point = 0;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  // metres
};

// Reads `path` (rows in file order).
Result<std::vector<PointRow>> ReadPointsCsv(const std::string& path);

}  // namespace pt
