#include "core/csv.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace pt {

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur.push_back(c);
    }
  }
  out.push_back(cur);
  for (auto& s : out) {  // trim spaces
    size_t a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t");
    s = (a == std::string::npos) ? std::string() : s.substr(a, b - a + 1);
  }
  return out;
}

std::string FormatDouble(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

Result<CsvTable> CsvTable::Read(const std::string& path,
                                const std::vector<std::string>& required) {
  std::ifstream in(path);
  if (!in) return Result<CsvTable>::Fail(path + ": cannot open (" + std::strerror(errno) + ")");
  CsvTable t;
  t.path_ = path;
  std::string line;
  int ln = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++ln;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    auto fields = SplitCsvLine(line);
    if (!have_header) {
      t.header_ = fields;
      for (size_t i = 0; i < fields.size(); ++i) t.index_[fields[i]] = i;
      have_header = true;
      for (const auto& r : required) {
        if (!t.index_.count(r)) {
          return Result<CsvTable>::Fail(path + ": line " + std::to_string(ln) +
                                        ": header lacks required column '" + r + "'");
        }
      }
      continue;
    }
    if (fields.size() < t.header_.size()) {
      return Result<CsvTable>::Fail(path + ": line " + std::to_string(ln) + ": " +
                                    std::to_string(fields.size()) + " fields, header has " +
                                    std::to_string(t.header_.size()));
    }
    t.rows_.push_back(std::move(fields));
    t.lines_.push_back(ln);
  }
  if (!have_header) return Result<CsvTable>::Fail(path + ": empty file (no header line)");
  return t;
}

const std::string& CsvTable::field(size_t row, const std::string& column) const {
  auto it = index_.find(column);
  if (it == index_.end()) throw std::logic_error(path_ + ": no column '" + column + "'");
  return rows_.at(row).at(it->second);
}

Result<double> CsvTable::GetDouble(size_t row, const std::string& column, bool allow_inf) const {
  const std::string& s = field(row, column);
  auto where = [&] {
    return path_ + ": line " + std::to_string(lines_[row]) + ", column " + column + ": ";
  };
  if (s.empty()) return Result<double>::Fail(where() + "empty field");
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0') {
    return Result<double>::Fail(where() + "'" + s + "' is not a number");
  }
  if (std::isnan(v) || (std::isinf(v) && !(allow_inf && v > 0))) {
    return Result<double>::Fail(where() + "'" + s + "' is not finite");
  }
  return v;
}

Result<long long> CsvTable::GetInt(size_t row, const std::string& column) const {
  const std::string& s = field(row, column);
  auto where = [&] {
    return path_ + ": line " + std::to_string(lines_[row]) + ", column " + column + ": ";
  };
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || end == s.c_str() || *end != '\0' || errno == ERANGE) {
    return Result<long long>::Fail(where() + "'" + s + "' is not an integer");
  }
  return v;
}

}  // namespace pt
