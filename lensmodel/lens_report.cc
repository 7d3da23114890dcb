#include "lensmodel/lens_report.h"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace pt {

namespace {

std::string Fmt(const char* fmt, double a) {
  char buf[128];
  std::snprintf(buf, sizeof buf, fmt, a);
  return buf;
}

std::string Fmt2(const char* fmt, double a, double b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

std::string Fmt3(const char* fmt, double a, double b, double c) {
  char buf[200];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  return buf;
}

double Deg(double rad) { return rad * 180.0 / M_PI; }

}  // namespace

Result<std::string> FormatLensReport(const ShotLens& shot, std::optional<long long> frame,
                                     const std::string& shot_dir) {
  const long long f = frame ? *frame : shot.frames().front().frame;
  auto cam_r = shot.CameraAtFrame(f);
  if (!cam_r) return Result<std::string>::Fail(cam_r.error());
  auto row_r = shot.LensRowForFrame(f);
  if (!row_r) return Result<std::string>::Fail(row_r.error());
  const CookeCamera& cam = *cam_r;
  const FrameLensRow& row = *row_r;
  const LensParams& p = cam.params();
  const ShotManifest& m = shot.manifest();
  const LensData& lens = shot.lens_data();
  const double pitch = cam.pixel_pitch_mm();
  std::ostringstream o;

  o << "shot " << (shot_dir.empty() ? std::string("(memory)") : shot_dir) << ": " << m.width
    << " x " << m.height << " px, pixel pitch " << m.pixel_pitch_mm << " mm, lens '" << m.lens_name
    << "' (" << m.lens_type << ", serial " << m.lens_serial << ")\n";
  o << "lens data: S_min " << Fmt("%.4f", lens.S_min_mm) << " mm, a_nom "
    << Fmt("%.4f", lens.a_nom_mm) << " mm (image circle radius " << Fmt("%.4f", 0.5 * lens.a_nom_mm)
    << " mm = " << Fmt("%.2f", 0.5 * lens.a_nom_mm / pitch) << " px = 1 D unit)\n";
  o << "frames.csv: " << shot.frames().size() << " frames, " << shot.frames().front().frame << "-"
    << shot.frames().back().frame << "\n";
  for (const auto& w : shot.warnings()) o << "warning: " << w << "\n";
  o << "\nframe " << f << " (frames.csv line " << shot.frames()[size_t(shot.FrameIndex(f))].line
    << (shot.options().fixed_focus ? ", fixed focus: using the first row" : "") << ")\n";
  o << "  focus            "
    << (std::isinf(row.focus_mm) ? std::string("inf") : Fmt("%.3f", row.focus_mm))
    << " mm, d_n = S_min / S = " << Fmt("%.10f", p.d_n) << "\n";
  o << "  T-stop           " << Fmt("%.2f", row.tstop)
    << " (iris a = 1/T = " << Fmt("%.4f", 1.0 / row.tstop) << ")\n";
  o << "  entrance pupil   " << Fmt("%.4f", row.entrance_pupil_mm)
    << " mm in front of the focal plane\n";
  o << "                       mm                     px\n";
  o << "  f                " << Fmt("%-22.6f", p.f_mm) << Fmt("%.4f", cam.f_px()) << "\n";
  const Eigen::Vector2d c = cam.lens_centre_px();
  o << "  lens centre      " << Fmt2("(%+.6f, %+.6f)", p.cx_mm, p.cy_mm) << "  "
    << Fmt2("(%.4f, %.4f)", c.x(), c.y()) << "  [offset from the image centre "
    << Fmt2("(%+.4f, %+.4f) px]", p.cx_mm / pitch, p.cy_mm / pitch) << "\n";
  o << "  distortion correction (seed 15, D units, distorted -> undistorted):\n";
  o << "    K1 " << Fmt("%+.9e", p.K1) << "   K2 " << Fmt("%+.9e", p.K2) << "   K3 "
    << Fmt("%+.9e", p.K3) << "\n";
  o << "    P1 " << Fmt("%+.9e", p.P1) << "   P2 " << Fmt("%+.9e", p.P2)
    << "   (OpenCV distCoeffs [K1, K2, P2, P1, K3], distorting direction)\n";
  o << "  pupil shift z = S1 r^2 + S2 r^4 (seed 16): S1 " << Fmt("%+.6f", p.S1_mm) << " mm, S2 "
    << Fmt("%+.6f", p.S2_mm) << " mm"
    << (cam.options().pupil_shift ? "" : " (disabled: --no-pupil-shift)") << "\n";
  const Eigen::Vector2d corner = cam.PixelToD({-0.5, -0.5});
  o << "    at the image corner (r = " << Fmt("%.4f", corner.norm())
    << "): " << Fmt("%+.4f", cam.PupilShiftAtDMm(corner)) << " mm along C z\n";
  o << "  field of view    H " << Fmt("%.3f", Deg(cam.HorizontalFovRad())) << " deg, V "
    << Fmt("%.3f", Deg(cam.VerticalFovRad())) << " deg, D "
    << Fmt("%.3f", Deg(cam.DiagonalFovRad())) << " deg (rays of the image edges)\n";
  o << "  valid region     |d| <= " << Fmt("%.4f", cam.valid_radius_d()) << " D units ("
    << Fmt("%.1f", cam.valid_radius_d() * 0.5 * lens.a_nom_mm / pitch)
    << " px from the lens centre)\n";
  const Eigen::Isometry3d T = cam.T_B_C();
  Eigen::Quaterniond q(T.linear());
  if (q.w() < 0) q.coeffs() *= -1.0;  // the w >= 0 representative
  o << "  T_B_C (p_B = R p_C + t; C: x right, y down, z forward):\n";
  for (int r = 0; r < 3; ++r) {
    o << "    R "
      << Fmt3("[%+.9f %+.9f %+.9f]", T.linear()(r, 0), T.linear()(r, 1), T.linear()(r, 2)) << "\n";
  }
  o << "    q (w, x, y, z) " << Fmt2("(%+.9f, %+.9f, ", q.w(), q.x())
    << Fmt2("%+.9f, %+.9f)", q.y(), q.z()) << "\n";
  o << "    t "
    << Fmt3("(%+.7f, %+.7f, %+.7f) m", T.translation().x(), T.translation().y(),
            T.translation().z())
    << "\n";
  const Eigen::Vector3d t_fp = cam.T_FP_C().translation();
  o << "  C origin in FP (cx, -cy, -entrance pupil): "
    << Fmt3("(%+.7f, %+.7f, %+.7f) m", t_fp.x(), t_fp.y(), t_fp.z()) << "\n";
  return o.str();
}

}  // namespace pt
