// Shared helpers of the solver tests.
#pragma once

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

namespace pt {

// True if a solve output has a non-finite or unreadable value: report.json
// (or any .json) must parse as JSON, where NaN / Infinity cannot appear, and
// is walked for non-finite numbers; a CSV's every comma- or line-separated
// field that reads as a number by strtod ("nan", "inf", "-Inf" do) must be
// finite. (Was a search for the substrings "nan" / "inf", which words such
// as "information" in report.json's notes tripped.)
inline bool FileHasNonFinite(const std::string& path) {
  std::ifstream f(path);
  if (!f) return true;
  const std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (path.size() >= 5 && path.compare(path.size() - 5, 5, ".json") == 0) {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(s);
    } catch (const std::exception&) {
      return true;
    }
    bool bad = false;
    std::function<void(const nlohmann::json&)> walk = [&](const nlohmann::json& v) {
      if (v.is_number_float() && !std::isfinite(v.get<double>())) bad = true;
      if (v.is_structured()) {
        for (const auto& e : v) walk(e);
      }
    };
    walk(j);
    return bad;
  }
  size_t a = 0;
  while (a <= s.size()) {
    size_t b = s.find_first_of(",\n", a);
    if (b == std::string::npos) b = s.size();
    std::string field = s.substr(a, b - a);
    while (!field.empty() && std::isspace(static_cast<unsigned char>(field.back()))) field.pop_back();
    if (!field.empty()) {
      char* end = nullptr;
      const double x = std::strtod(field.c_str(), &end);
      if (end != field.c_str() && *end == '\0' && !std::isfinite(x)) return true;
    }
    a = b + 1;
  }
  return false;
}

}  // namespace pt
