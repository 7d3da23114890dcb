// A small CSV reader that keeps line numbers, for the shot folder's CSV files
// (frames.csv, tracks.csv, truth/*.csv; ../shared/spec/FORMATS.md).
//
// Errors name the file, the 1-based line and the column by its header name:
//   "frames.csv: line 7, column tstop: 'abc' is not a number"
#pragma once

#include <string>
#include <unordered_map>
#include <vector>

#include "core/result.h"

namespace pt {

class CsvTable {
 public:
  // Reads `path`; the first line is the header. `required` columns must be
  // present (in any position; further columns are kept and may be ignored).
  // Blank lines are skipped; a row with fewer fields than the header is an error.
  static Result<CsvTable> Read(const std::string& path,
                               const std::vector<std::string>& required = {});

  const std::string& path() const { return path_; }
  const std::vector<std::string>& header() const { return header_; }
  size_t rows() const { return rows_.size(); }
  bool has_column(const std::string& name) const { return index_.count(name) != 0; }
  // 1-based line number of row i in the file (the header is line 1).
  int line(size_t row) const { return lines_[row]; }
  const std::string& field(size_t row, const std::string& column) const;

  // Typed access; an error names file, line and column. `allow_inf` accepts
  // "inf" / "infinity" (frames.csv focus_mm), otherwise values must be finite.
  Result<double> GetDouble(size_t row, const std::string& column, bool allow_inf = false) const;
  Result<long long> GetInt(size_t row, const std::string& column) const;

 private:
  std::string path_;
  std::vector<std::string> header_;
  std::unordered_map<std::string, size_t> index_;
  std::vector<std::vector<std::string>> rows_;
  std::vector<int> lines_;
};

// Splits one CSV line on commas (no quoting: the shot files never quote).
std::vector<std::string> SplitCsvLine(const std::string& line);

// Formats a double with `digits` significant digits, shortest form ("%.*g").
std::string FormatDouble(double v, int digits = 12);

}  // namespace pt
