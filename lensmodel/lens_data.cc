#include "lensmodel/lens_data.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "core/binary_io.h"
#include "core/csv.h"

namespace pt {

namespace {

constexpr int kLensDataCount = 2 + 4 * kLensNumParams;  // 42

// Minimum of the cubic c0 + c1 t + c2 t^2 + c3 t^3 over t in [0, 1], and where.
void CubicMinOnUnit(const std::array<double, 4>& c, double* min_value, double* at) {
  std::vector<double> candidates = {0.0, 1.0};
  // Derivative c1 + 2 c2 t + 3 c3 t^2 = 0.
  const double a = 3.0 * c[3], b = 2.0 * c[2], cc = c[1];
  if (a != 0.0) {
    const double disc = b * b - 4.0 * a * cc;
    if (disc >= 0.0) {
      const double s = std::sqrt(disc);
      candidates.push_back((-b + s) / (2.0 * a));
      candidates.push_back((-b - s) / (2.0 * a));
    }
  } else if (b != 0.0) {
    candidates.push_back(-cc / b);
  }
  *min_value = std::numeric_limits<double>::infinity();
  for (double t : candidates) {
    if (!(t >= 0.0 && t <= 1.0)) continue;
    const double v = EvalLensCubic(c, t);
    if (v < *min_value) {
      *min_value = v;
      *at = t;
    }
  }
}

// Largest |c0 + c1 t + c2 t^2 + c3 t^3| over t in [0, 1], and where.
void CubicMaxAbsOnUnit(const std::array<double, 4>& c, double* max_abs, double* at) {
  double lo = 0, lo_at = 0, hi = 0, hi_at = 0;
  CubicMinOnUnit(c, &lo, &lo_at);
  const std::array<double, 4> neg = {-c[0], -c[1], -c[2], -c[3]};
  CubicMinOnUnit(neg, &hi, &hi_at);  // -max
  if (-hi >= -lo) {
    *max_abs = std::abs(hi);
    *at = hi_at;
  } else {
    *max_abs = std::abs(lo);
    *at = lo_at;
  }
}

}  // namespace

double LensParamPlausibleMax(int index, double a_nom_mm) {
  switch (index) {
    case kLensF: return kLensFocalLengthMaxMm;
    case kLensCx:
    case kLensCy: return 0.5 * a_nom_mm;
    case kLensK1:
    case kLensK2:
    case kLensK3: return kLensRadialMax;
    case kLensP1:
    case kLensP2: return kLensDecenteringMax;
    case kLensS1:
    case kLensS2: return kLensPupilShiftMaxMm;
    default: throw std::out_of_range("LensParamPlausibleMax");
  }
}

Status CheckLensParamsPlausible(const LensData& lens, const LensParams& p,
                                const std::string& where) {
  const double v[kLensNumParams] = {p.f_mm, p.cx_mm, p.cy_mm, p.K1,    p.K2,
                                    p.K3,   p.P1,    p.P2,    p.S1_mm, p.S2_mm};
  for (int i = 0; i < kLensNumParams; ++i) {
    const double bound = LensParamPlausibleMax(i, lens.a_nom_mm);
    if (!(std::abs(v[i]) <= bound) || (i == kLensF && !(v[i] > 0.0))) {
      std::ostringstream m;
      m << where << ": the lens data give " << LensParamName(i) << " = " << v[i] << " at d_n = "
        << p.d_n << ", outside the plausible ";
      if (i == kLensF) {
        m << "(0, " << bound << "]";
      } else {
        m << "[-" << bound << ", " << bound << "]";
      }
      m << " (docs/lensmodel.md)";
      return Status::Fail(m.str());
    }
  }
  return Status::Ok();
}

const char* LensParamName(int index) {
  static const char* kNames[kLensNumParams] = {"f",  "cx", "cy", "K1", "K2",
                                               "K3", "P1", "P2", "S1", "S2"};
  if (index < 0 || index >= kLensNumParams) throw std::out_of_range("LensParamName");
  return kNames[index];
}

double NormalizedFocus(const LensData& lens, double focus_mm) {
  if (!(focus_mm > 0.0)) {
    throw std::invalid_argument("NormalizedFocus: focus must be > 0 mm (or inf), got " +
                                std::to_string(focus_mm));
  }
  if (std::isinf(focus_mm)) return 0.0;
  return lens.S_min_mm / focus_mm;
}

LensParams EvaluateLensParamsAtDn(const LensData& lens, double d_n) {
  LensParams p;
  p.d_n = d_n;
  auto ev = [&](int i) { return EvalLensCubic(lens.poly[i], d_n); };
  p.f_mm = ev(kLensF);
  p.cx_mm = ev(kLensCx);
  p.cy_mm = ev(kLensCy);
  p.K1 = ev(kLensK1);
  p.K2 = ev(kLensK2);
  p.K3 = ev(kLensK3);
  p.P1 = ev(kLensP1);
  p.P2 = ev(kLensP2);
  p.S1_mm = ev(kLensS1);
  p.S2_mm = ev(kLensS2);
  return p;
}

LensParams EvaluateLensParams(const LensData& lens, double focus_mm) {
  return EvaluateLensParamsAtDn(lens, NormalizedFocus(lens, focus_mm));
}

Result<LensData> LensDataFromValues(const std::vector<float>& values, const std::string& name) {
  using R = Result<LensData>;
  if (values.size() != size_t(kLensDataCount)) {
    return R::Fail(name + ": " + std::to_string(values.size()) + " values, expected " +
                   std::to_string(kLensDataCount));
  }
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      std::ostringstream m;
      m << name << ": value " << i + 1 << " (byte " << 4 * i << ") is not finite (" << values[i]
        << ")";
      return R::Fail(m.str());
    }
  }
  LensData lens;
  lens.S_min_mm = values[0];
  lens.a_nom_mm = values[1];
  for (int p = 0; p < kLensNumParams; ++p) {
    for (int k = 0; k < 4; ++k) lens.poly[p][k] = values[2 + 4 * p + k];
  }
  if (!(lens.S_min_mm > 0.0)) {
    std::ostringstream m;
    m << name << ": value 1 (S_min) is " << lens.S_min_mm << ", must be > 0 mm";
    return R::Fail(m.str());
  }
  if (!(lens.a_nom_mm > 0.0)) {
    std::ostringstream m;
    m << name << ": value 2 (a_nom) is " << lens.a_nom_mm << ", must be > 0 mm";
    return R::Fail(m.str());
  }
  if (!(lens.S_min_mm <= kLensSMinMaxMm)) {
    std::ostringstream m;
    m << name << ": value 1 (S_min) is " << lens.S_min_mm << " mm, outside the plausible (0, "
      << kLensSMinMaxMm << "] mm (docs/lensmodel.md)";
    return R::Fail(m.str());
  }
  if (!(lens.a_nom_mm <= kLensImageCircleMaxMm)) {
    std::ostringstream m;
    m << name << ": value 2 (a_nom) is " << lens.a_nom_mm << " mm, outside the plausible (0, "
      << kLensImageCircleMaxMm << "] mm (docs/lensmodel.md)";
    return R::Fail(m.str());
  }
  double f_min = 0, at = 0;
  CubicMinOnUnit(lens.poly[kLensF], &f_min, &at);
  if (!(f_min > 0.0)) {
    std::ostringstream m;
    m << name << ": f (values 3-6) is " << f_min << " mm at d_n = " << at << " (focus "
      << (at > 0 ? lens.S_min_mm / at : std::numeric_limits<double>::infinity())
      << " mm), must be > 0 for every focus from S_min to infinity";
    return R::Fail(m.str());
  }
  // Every parameter within its plausible range for every focus from S_min to
  // infinity (d_n in [0, 1]; exact: end points and stationary points).
  for (int p = 0; p < kLensNumParams; ++p) {
    double max_abs = 0, where = 0;
    CubicMaxAbsOnUnit(lens.poly[p], &max_abs, &where);
    const double bound = LensParamPlausibleMax(p, lens.a_nom_mm);
    if (!(max_abs <= bound)) {
      std::ostringstream m;
      m << name << ": " << LensParamName(p) << " (values " << 3 + 4 * p << "-" << 6 + 4 * p
        << ") reaches " << EvalLensCubic(lens.poly[p], where) << " at d_n = " << where
        << ", outside the plausible [-" << bound << ", " << bound << "]"
        << (p == kLensF ? " mm" : p == kLensCx || p == kLensCy ? " mm (a_nom / 2)"
                                : p >= kLensS1                 ? " mm"
                                                               : "")
        << " (docs/lensmodel.md)";
      return R::Fail(m.str());
    }
  }
  return lens;
}

Result<LensData> ReadLensData(const std::string& path) {
  auto values = ReadFloat32File(path, {kLensDataCount});
  if (!values) return Result<LensData>::Fail(values.error());
  return LensDataFromValues(*values, path);
}

std::vector<float> LensDataToValues(const LensData& lens) {
  std::vector<float> v;
  v.reserve(kLensDataCount);
  v.push_back(float(lens.S_min_mm));
  v.push_back(float(lens.a_nom_mm));
  for (const auto& c : lens.poly) {
    for (double x : c) v.push_back(float(x));
  }
  return v;
}

Result<std::vector<FrameLensRow>> ReadFramesCsv(const std::string& path) {
  using R = Result<std::vector<FrameLensRow>>;
  auto table = CsvTable::Read(path, {"frame", "focus_mm", "tstop", "entrance_pupil_mm"});
  if (!table) return R::Fail(table.error());
  const CsvTable& t = *table;
  std::vector<FrameLensRow> rows;
  rows.reserve(t.rows());
  for (size_t i = 0; i < t.rows(); ++i) {
    auto where = [&](const std::string& col) {
      return path + ": line " + std::to_string(t.line(i)) + ", column " + col + ": ";
    };
    FrameLensRow row;
    row.line = t.line(i);
    auto frame = t.GetInt(i, "frame");
    if (!frame) return R::Fail(frame.error());
    if (*frame < 0 || *frame > kFramesFrameMax) {
      return R::Fail(where("frame") + t.field(i, "frame") + " is outside [0, " +
                     std::to_string(kFramesFrameMax) + "] (kdi.bin frame numbers are u32)");
    }
    row.frame = *frame;
    auto focus = t.GetDouble(i, "focus_mm", /*allow_inf=*/true);
    if (!focus) return R::Fail(focus.error());
    if (!(*focus > 0.0)) {
      return R::Fail(where("focus_mm") + t.field(i, "focus_mm") + " must be > 0 mm (or inf)");
    }
    if (*focus < kFramesFocusMinMm) {
      return R::Fail(where("focus_mm") + t.field(i, "focus_mm") + " mm is closer than the plausible " +
                     FormatDouble(kFramesFocusMinMm) + " mm (docs/lensmodel.md)");
    }
    row.focus_mm = *focus;
    auto tstop = t.GetDouble(i, "tstop");
    if (!tstop) return R::Fail(tstop.error());
    if (!(*tstop > 0.0)) {
      return R::Fail(where("tstop") + t.field(i, "tstop") + " must be > 0");
    }
    if (*tstop < kFramesTstopMin || *tstop > kFramesTstopMax) {
      return R::Fail(where("tstop") + t.field(i, "tstop") + " is outside the plausible [" +
                     FormatDouble(kFramesTstopMin) + ", " + FormatDouble(kFramesTstopMax) +
                     "] (docs/lensmodel.md)");
    }
    row.tstop = *tstop;
    auto ep = t.GetDouble(i, "entrance_pupil_mm");
    if (!ep) return R::Fail(ep.error());
    if (std::abs(*ep) > kFramesEntrancePupilMaxMm) {
      return R::Fail(where("entrance_pupil_mm") + t.field(i, "entrance_pupil_mm") +
                     " mm is outside the plausible [-" + FormatDouble(kFramesEntrancePupilMaxMm) +
                     ", " + FormatDouble(kFramesEntrancePupilMaxMm) + "] mm (docs/lensmodel.md)");
    }
    row.entrance_pupil_mm = *ep;
    if (!rows.empty() && row.frame <= rows.back().frame) {
      return R::Fail(where("frame") + "frame " + std::to_string(row.frame) +
                     " does not increase (previous row, line " + std::to_string(rows.back().line) +
                     ", has frame " + std::to_string(rows.back().frame) + ")");
    }
    rows.push_back(row);
  }
  if (rows.empty()) return R::Fail(path + ": no frame rows after the header");
  return rows;
}

}  // namespace pt
