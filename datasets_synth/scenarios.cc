#include "datasets_synth/scenarios.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <utility>

#include "core/frames.h"
#include "datasets_synth/replay.h"

namespace pt::synth {

CookeExampleTimeline MakeCookeExampleTimeline(double duration_s) {
  const double rest = 2.0, rot = 1.5;
  const double s = duration_s / (4 * rest + 3 * rot);
  CookeExampleTimeline tl;
  double t = 0;
  for (int i = 0; i < 4; ++i) {
    tl.rests.push_back({t * s, (t + rest) * s});
    t += rest;
    if (i < 3) {
      tl.rotations.push_back({t * s, (t + rot) * s});
      t += rot;
    }
  }
  return tl;
}

namespace {

// ---------------------------------------------------------------------------
// Shared pieces of the camera-motion scenarios.

// A level camera looking along W +y: C x = W x, C y (down) = W -z, C z = W y.
Eigen::Matrix3d R_W_C_level() {
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d::UnitX();
  R.col(1) = -Eigen::Vector3d::UnitZ();
  R.col(2) = Eigen::Vector3d::UnitY();
  return R;
}

// R_B_C (focus-independent part of T_B_C).
Eigen::Matrix3d R_B_C() { return R_FP_B().transpose() * R_FP_C(); }

// A camera move as a tripod head describes it: pan (about W up, positive to
// the left), then tilt (about the panned camera's x, positive up), then roll
// (about its optical axis), all body-fixed in this order from a level camera
// looking along W +y; position = the path of the pivot point (a body-fixed
// point, normally the entrance pupil at the first frame's focus).
struct CameraMove {
  ScalarProfile pan, tilt, roll;       // rad
  std::array<ScalarProfile, 3> pivot;  // m, in W
};

std::unique_ptr<ParametricTrajectory> MakeCameraTrajectory(const CameraMove& m,
                                                           const Eigen::Vector3d& pivot_B) {
  const Eigen::Matrix3d RBC = R_B_C();
  const Eigen::Matrix3d R_W_B0 = R_W_C_level() * RBC.transpose();
  std::vector<AxisRotation> chain(3);
  chain[0].axis_B = RBC * Eigen::Vector3d(0, -1, 0);  // C up
  chain[0].angle = m.pan;
  chain[1].axis_B = RBC * Eigen::Vector3d(1, 0, 0);  // C x
  chain[1].angle = m.tilt;
  chain[2].axis_B = RBC * Eigen::Vector3d(0, 0, 1);  // C z
  chain[2].angle = m.roll;
  auto traj = std::make_unique<ParametricTrajectory>(SO3d(R_W_B0), std::move(chain), m.pivot);
  traj->SetPivot(pivot_B);
  return traj;
}

// The entrance pupil in B at one focus (the C origin).
Eigen::Vector3d PupilInBody(const SynthLens& lens, double focus_mm) {
  return SynthT_B_C(lens.Param(kCx, focus_mm), lens.Param(kCy, focus_mm),
                    lens.EntrancePupilMm(focus_mm))
      .translation();
}

// Frame times as fractions of the shot (k / n), for per-frame lens settings.
template <class Fn>
std::vector<double> PerFrame(const ScenarioContext& c, Fn fn) {
  std::vector<double> v(size_t(c.n_frames));
  const double T = c.n_frames / c.fps;
  for (int k = 0; k < c.n_frames; ++k) v[size_t(k)] = fn(k / c.fps, T);
  return v;
}

// Minimum-jerk blend from a to b over [t0, t1].
double Blend(double t, double t0, double t1, double a, double b) {
  return a + (b - a) * MinimumJerkStep((t - t0) / (t1 - t0))[0];
}

// A room of walls facing inwards (no ceiling) over a ground rectangle.
// Returns the ids: ground, back (y1), front (y0), left (x0), right (x1).
std::array<int, 5> AddRoom(Scene& scene, double x0, double x1, double y0, double y1, double h,
                           int texture0, bool plain_right = false) {
  using V = Eigen::Vector3d;
  std::array<int, 5> id{};
  id[0] = scene.AddRectangle("ground", texture0, V(x0, y0, 0), V::UnitX(), V::UnitY(), x1 - x0,
                             y1 - y0);
  id[1] = scene.AddRectangle("wall_back", texture0 + 1, V(x0, y1, 0), V::UnitX(), V::UnitZ(),
                             x1 - x0, h);
  id[2] = scene.AddRectangle("wall_front", texture0 + 2, V(x1, y0, 0), -V::UnitX(), V::UnitZ(),
                             x1 - x0, h);
  id[3] = scene.AddRectangle("wall_left", texture0 + 3, V(x0, y0, 0), V::UnitY(), V::UnitZ(),
                             y1 - y0, h);
  id[4] = scene.AddRectangle("wall_right", plain_right ? kPlainTexture : texture0 + 4, V(x1, y1, 0),
                             -V::UnitY(), V::UnitZ(), y1 - y0, h);
  return id;
}

// Points on one surface at `density` per m^2 (at least one), each with a mark
// of about `mark_px` pixels radius seen from `eye_W` through a lens of
// principal distance f_mm and pixel pitch pitch_mm.
void SamplePoints(Scene& scene, int surface, double density, Rng& rng, const Eigen::Vector3d& eye_W,
                  double f_mm, double pitch_mm, double mark_px = 4.0) {
  const SceneSurface& s = scene.surfaces()[size_t(surface)];
  const int n = std::max(1, int(std::lround(density * s.size_u_m * s.size_v_m)));
  const double dist = (s.PointAt(s.size_u_m / 2, s.size_v_m / 2) - eye_W).norm();
  scene.set_mark_radius_m(mark_px * pitch_mm / f_mm * dist);
  scene.SamplePointsOnSurfaces(n, rng, {surface},
                               std::min(0.05, 0.1 * std::min(s.size_u_m, s.size_v_m)));
}

// Points at `density` per m^2 on every surface from index `first` on (the
// faces of a box just added), marks sized as in SamplePoints.
void SamplePointsFrom(Scene& scene, size_t first, double density, Rng& rng,
                      const Eigen::Vector3d& eye_W, double f_mm, double pitch_mm = 0.0165) {
  for (size_t i = first; i < scene.surfaces().size(); ++i)
    SamplePoints(scene, int(i), density, rng, eye_W, f_mm, pitch_mm);
}

// Points on the first `n_surfaces` surfaces of a room (AddRoom order:
// ground, back, front, left, right): the ground at ground_density, walls at
// wall_density per m^2.
void SampleRoomPoints(Scene& scene, const std::array<int, 5>& room, double ground_density,
                      double wall_density, Rng& rng, const Eigen::Vector3d& eye_W, double f_mm,
                      size_t n_surfaces = 5) {
  for (size_t k = 0; k < n_surfaces; ++k) {
    SamplePoints(scene, room[k], k == 0 ? ground_density : wall_density, rng, eye_W, f_mm, 0.0165);
  }
}

// One value for every frame (a lens setting held over the shot).
std::vector<double> Constant(const ScenarioContext& c, double value) {
  return std::vector<double>(size_t(c.n_frames), value);
}

// Adds n random sinusoids to `profile`: amplitude amp[i] x U(0.6, 1.4),
// frequency hz[i] x U(0.9, 1.1), phase U(0, 6.3), drawn in the order phase,
// frequency, amplitude (the order the generator has always used; fixed here
// so that the shots do not depend on the compiler's argument order).
void AddJitter(ScalarProfile& profile, const double* amp, const double* hz, int n, Rng& rng) {
  for (int i = 0; i < n; ++i) {
    const double phase = Uniform(rng, 0, 6.3);
    const double f = hz[i] * Uniform(rng, 0.9, 1.1);
    const double a = amp[i] * Uniform(rng, 0.6, 1.4);
    profile.AddSinusoid(a, f, phase);
  }
}

// The scenario's details JSON with the per-surface point counts added.
std::string DetailsWithCounts(nlohmann::json j, const Scene& scene);

// ---------------------------------------------------------------------------

ScenarioSetup BuildCookeExample(const ScenarioContext& c, Rng& /*rng*/) {
  const CookeExampleTimeline tl = MakeCookeExampleTimeline(c.n_frames / c.fps);
  // Start: FP x = W z (up), FP y = W -x, FP z = W -y (the lens looks along +y).
  Eigen::Matrix3d R_W_FP0;
  R_W_FP0 << 0, -1, 0,  //
      0, 0, -1,         //
      1, 0, 0;
  // Body-fixed FP axes of the three rotations (seed 6), each -90 deg.
  const Eigen::Vector3d axes_FP[3] = {Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(),
                                      Eigen::Vector3d::UnitY()};
  // R_W_B = R_W_FP R_FP_B and R_W_FP = R_W_FP0 prod Exp(u_FP th): conjugating,
  // R_W_B = (R_W_FP0 R_FP_B) prod Exp((R_FP_B^T u_FP) th).
  const Eigen::Matrix3d R_FP_B_m = R_FP_B();
  std::vector<AxisRotation> chain;
  for (int i = 0; i < 3; ++i) {
    AxisRotation link;
    link.axis_B = R_FP_B_m.transpose() * axes_FP[i];
    link.angle.AddStep(tl.rotations[size_t(i)][0], tl.rotations[size_t(i)][1], -M_PI / 2);
    chain.push_back(link);
  }
  const Eigen::Vector3d p_W_B(0.0, 0.0, 1.2);
  ScenarioSetup out;
  out.trajectory = std::make_unique<ParametricTrajectory>(
      SO3d(Eigen::Matrix3d(R_W_FP0 * R_FP_B_m)), std::move(chain),
      std::array<ScalarProfile, 3>{ScalarProfile(p_W_B.x()), ScalarProfile(p_W_B.y()),
                                   ScalarProfile(p_W_B.z())});
  out.focus_mm = Constant(c, 3000.0);
  out.tstop = Constant(c, 2.8);
  out.description =
      "seed section 6: FP x up; -90 deg about FP z; -90 about FP x; -90 about FP y; rests";
  nlohmann::json j;
  const int fp_up[4][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 0}};
  for (size_t i = 0; i < tl.rests.size(); ++i) {
    j["rests"].push_back({{"t0", tl.rests[i][0]},
                          {"t1", tl.rests[i][1]},
                          {"fp_up", {fp_up[i][0], fp_up[i][1], fp_up[i][2]}}});
  }
  const char* axis_names[3] = {"FP z", "FP x", "FP y"};
  for (size_t i = 0; i < tl.rotations.size(); ++i) {
    j["rotations"].push_back({{"t0", tl.rotations[i][0]},
                              {"t1", tl.rotations[i][1]},
                              {"axis", axis_names[i]},
                              {"angle_deg", -90.0},
                              {"profile", "minimum-jerk quintic"}});
  }
  j["R_W_FP_start"] = {{0, -1, 0}, {0, 0, -1}, {1, 0, 0}};
  j["p_W_B_m"] = {p_W_B.x(), p_W_B.y(), p_W_B.z()};
  j["focus_mm"] = 3000.0;
  j["tstop"] = 2.8;
  out.details_json = j.dump();
  return out;
}

constexpr double kDeg = M_PI / 180.0;

nlohmann::json SurfaceCounts(const Scene& scene) {
  nlohmann::json j = nlohmann::json::object();
  for (const ScenePoint& p : scene.points()) {
    const std::string name = p.surface < 0 ? "free" : scene.surfaces()[size_t(p.surface)].name;
    j[name] = j.value(name, 0) + 1;
  }
  return j;
}

std::string DetailsWithCounts(nlohmann::json j, const Scene& scene) {
  j["points_per_surface"] = SurfaceCounts(scene);
  return j.dump();
}

// handheld: a walk into a room with hand shake (position and rotation
// sinusoids, 1-6 Hz), a fast whip pan to the left and back, a slight roll,
// and a focus pull 3.5 m -> 1.6 m. Props (boxes) at 1.5-5 m, walls at 3-7 m.
ScenarioSetup BuildHandheld(const ScenarioContext& c, Rng& rng) {
  const double T = c.n_frames / c.fps;
  ScenarioSetup out;
  const double f_mm = c.lens.Param(kF, 3500.0);
  const Eigen::Vector3d eye0(0, 0, 1.55);
  const auto room = AddRoom(out.scene, -4, 4, -3, 7, 3.2, 10);
  SampleRoomPoints(out.scene, room, 9.0, 7.0, rng, eye0, f_mm);
  const Eigen::Vector3d boxes[4] = {{-1.2, 2.2, 0}, {0.9, 3.0, 0}, {-0.2, 4.6, 0}, {2.2, 1.6, 0}};
  const double sizes[4][3] = {{0.8, 0.6, 0.9}, {0.6, 0.6, 1.3}, {1.2, 0.5, 0.7}, {0.5, 0.7, 0.6}};
  for (int b = 0; b < 4; ++b) {
    const size_t first = out.scene.surfaces().size();
    out.scene.AddBox("box" + std::to_string(b), 100 + 10 * b, boxes[b], sizes[b][0], sizes[b][1],
                     sizes[b][2], Uniform(rng, -0.5, 0.5));
    SamplePointsFrom(out.scene, first, 40.0, rng, eye0, f_mm);
  }
  // Motion. Walk: 0.35 m/s forward, body sway; shake on top.
  CameraMove m;
  m.pivot[0] = ScalarProfile(eye0.x()).AddSinusoid(0.03, 0.9, Uniform(rng, 0, 6.3));
  m.pivot[1] = ScalarProfile(eye0.y()).AddStep(0, std::max(T, 0.5), 0.35 * T);
  m.pivot[2] = ScalarProfile(eye0.z()).AddSinusoid(0.02, 1.8, Uniform(rng, 0, 6.3));
  const double shake_hz[3] = {1.3, 2.9, 5.3};
  const double shake_m[3] = {0.006, 0.003, 0.0015};
  for (int a = 0; a < 3; ++a) AddJitter(m.pivot[size_t(a)], shake_m, shake_hz, 3, rng);
  ScalarProfile* rot[3] = {&m.pan, &m.tilt, &m.roll};
  const double rot_hz[3] = {1.1, 2.3, 4.7};
  const double rot_rad[3] = {0.8 * kDeg, 0.4 * kDeg, 0.2 * kDeg};
  for (int a = 0; a < 3; ++a) AddJitter(*rot[a], rot_rad, rot_hz, 3, rng);
  // Whip pan: +55 deg in 0.35 s at 30% of the shot, back -40 deg at 65%.
  const double w0 = 0.30 * T, w1 = 0.65 * T;
  m.pan.AddConstant(-5 * kDeg).AddStep(w0, w0 + std::min(0.35, 0.25 * T), 55 * kDeg);
  m.pan.AddStep(w1, w1 + std::min(0.5, 0.25 * T), -40 * kDeg);
  m.tilt.AddConstant(-7 * kDeg);
  m.roll.AddConstant(1.5 * kDeg);
  out.trajectory = MakeCameraTrajectory(m, PupilInBody(c.lens, 3500.0));
  out.focus_mm =
      PerFrame(c, [](double t, double T) { return Blend(t, 0.3 * T, 0.8 * T, 3500, 1600); });
  out.tstop = Constant(c, 2.8);
  out.description =
      "handheld walk into a room: shake 1-6 Hz, whip pan +55 deg and back -40 deg, "
      "focus pull 3.5 m -> 1.6 m";
  nlohmann::json j;
  j["whip_pans"] = {{{"t0", w0}, {"angle_deg", 55}}, {{"t0", w1}, {"angle_deg", -40}}};
  j["walk_m_per_s"] = 0.35;
  j["shake_hz"] = shake_hz;
  j["focus_pull_mm"] = {3500, 1600};
  out.details_json = DetailsWithCounts(std::move(j), out.scene);
  return out;
}

// Boxes (props) with points on every face.
void AddProps(Scene& scene, Rng& rng, int n, double x0, double x1, double y0, double y1,
              double smin, double smax, double density, const Eigen::Vector3d& eye, double f_mm,
              int texture0) {
  for (int b = 0; b < n; ++b) {
    // Draws in a fixed order (y, x, then yaw, height, depth, width: the
    // order the generator has always used), not the compiler's argument order.
    const double by = Uniform(rng, y0, y1), bx = Uniform(rng, x0, x1);
    const double yaw = Uniform(rng, -0.8, 0.8), sz = Uniform(rng, smin, 1.6 * smax);
    const double sy = Uniform(rng, smin, smax), sx = Uniform(rng, smin, smax);
    const size_t first = scene.surfaces().size();
    scene.AddBox("box" + std::to_string(b), texture0 + 10 * b, Eigen::Vector3d(bx, by, 0), sx, sy,
                 sz, yaw);
    SamplePointsFrom(scene, first, density, rng, eye, f_mm);
  }
}

// dolly: a lateral dolly of 3 m at 1.4 m height past props at 2-7 m in
// front of a wall at 10 m, with a slow compensating pan (parallax).
ScenarioSetup BuildDolly(const ScenarioContext& c, Rng& rng) {
  const double T = c.n_frames / c.fps;
  ScenarioSetup out;
  const double focus = 4000.0, f_mm = c.lens.Param(kF, focus);
  const Eigen::Vector3d eye0(0, 0, 1.4);
  const auto room = AddRoom(out.scene, -7, 7, -2, 10, 3.5, 10);
  SampleRoomPoints(out.scene, room, 5.0, 4.0, rng, eye0, f_mm);
  AddProps(out.scene, rng, 7, -3.5, 3.5, 2.0, 7.0, 0.4, 1.0, 25.0, eye0, f_mm, 100);
  CameraMove m;
  m.pivot[0] = ScalarProfile(-1.5).AddStep(0, T, 3.0);
  m.pivot[1] = ScalarProfile(eye0.y()).AddSinusoid(0.05, 0.5 / T, 0.0);
  m.pivot[2] = ScalarProfile(eye0.z()).AddSinusoid(0.002, 3.1, Uniform(rng, 0, 6.3));
  m.pan = ScalarProfile(-12 * kDeg).AddStep(0, T, 24 * kDeg);
  m.tilt = ScalarProfile(-9 * kDeg).AddSinusoid(0.3 * kDeg, 2.3, Uniform(rng, 0, 6.3));
  m.roll = ScalarProfile(0.0).AddSinusoid(0.15 * kDeg, 1.7, Uniform(rng, 0, 6.3));
  out.trajectory = MakeCameraTrajectory(m, PupilInBody(c.lens, focus));
  out.focus_mm = Constant(c, focus);
  out.tstop = Constant(c, 4.0);
  out.description =
      "lateral dolly 3 m at 1.4 m height, compensating pan -12 -> +12 deg; props 2-7 m";
  nlohmann::json j;
  j["dolly_m"] = 3.0;
  j["pan_deg"] = {-12, 12};
  j["focus_mm"] = focus;
  out.details_json = DetailsWithCounts(std::move(j), out.scene);
  return out;
}

// focus_pull: the 18 mm wide lens close to small objects (0.3-3 m) on a
// floor, a focus pull 2.5 m -> 0.35 m -> 1.2 m (breathing and the pupil
// moving with focus), a slow push-in with a small arc; T-stop opens 4 -> 2.
ScenarioSetup BuildFocusPull(const ScenarioContext& c, Rng& rng) {
  const double T = c.n_frames / c.fps;
  ScenarioSetup out;
  out.lens = WideSynthLens18mm();
  const SynthLens lens = out.lens->RoundedToFloat32();
  const double f_mm = lens.Param(kF, 1000.0);
  const Eigen::Vector3d eye0(0, 0, 0.2);  // low, near the objects
  const auto room = AddRoom(out.scene, -2.5, 2.5, -1, 3.2, 2.0, 10);
  SampleRoomPoints(out.scene, room, 60.0, 25.0, rng, eye0, f_mm);
  // Small objects from 0.3 m to 3 m: near ones small and dense in points.
  const double ys[7] = {0.32, 0.45, 0.6, 0.9, 1.4, 2.0, 2.7};
  for (int b = 0; b < 7; ++b) {
    const double y = ys[b], sz = 0.05 + 0.08 * y;
    const Eigen::Vector3d base(Uniform(rng, -0.35, 0.35) * y, y, 0.0);
    const size_t first = out.scene.surfaces().size();
    out.scene.AddBox("obj" + std::to_string(b), 100 + 10 * b, base, sz, sz, 1.5 * sz,
                     Uniform(rng, -0.7, 0.7));
    SamplePointsFrom(out.scene, first, 600.0 / (y * y), rng, eye0, f_mm);
  }
  CameraMove m;
  m.pivot[0] = ScalarProfile(-0.12).AddStep(0, T, 0.24);
  m.pivot[1] = ScalarProfile(-0.15).AddStep(0, T, 0.12);
  m.pivot[2] = ScalarProfile(eye0.z()).AddSinusoid(0.01, 0.5 / T, 0.0);
  m.pan = ScalarProfile(8 * kDeg).AddStep(0, T, -14 * kDeg);
  m.tilt = ScalarProfile(-8 * kDeg).AddSinusoid(1.0 * kDeg, 1.0 / T, 0.3);
  m.roll = ScalarProfile(-0.5 * kDeg);
  out.trajectory = MakeCameraTrajectory(m, PupilInBody(lens, 1000.0));
  out.focus_mm = PerFrame(c, [](double t, double T) {
    return t < 0.55 * T ? Blend(t, 0.1 * T, 0.5 * T, 2500, 350)
                        : Blend(t, 0.6 * T, 0.9 * T, 350, 1200);
  });
  out.tstop = PerFrame(c, [](double t, double T) { return Blend(t, 0.2 * T, 0.7 * T, 4.0, 2.0); });
  out.description =
      "18 mm wide lens near small objects 0.3-3 m: focus pull 2.5 m -> 0.35 m -> 1.2 m, "
      "T4 -> T2, slow push-in";
  nlohmann::json j;
  j["lens"] = lens.name;
  j["focus_pull_mm"] = {2500, 350, 1200};
  j["tstop"] = {4.0, 2.0};
  j["object_depths_m"] = ys;
  out.details_json = DetailsWithCounts(std::move(j), out.scene);
  return out;
}

// nodal_pan: a tripod head rotating about the entrance pupil (SetPivot at
// the pupil of the shot's focus): pan -35 -> +40 deg, tilt 0 -> +6 deg, no
// translation of the pupil: almost no parallax (only the off-axis pupil
// shift). Far scene: walls at 9-16 m and free points 60-200 m away.
ScenarioSetup BuildNodalPan(const ScenarioContext& c, Rng& rng) {
  const double T = c.n_frames / c.fps;
  ScenarioSetup out;
  const double focus = 10000.0, f_mm = c.lens.Param(kF, focus);
  const Eigen::Vector3d eye0(0, 0, 1.6);
  const auto room = AddRoom(out.scene, -16, 16, -6, 14, 6.0, 10);
  SampleRoomPoints(out.scene, room, 0.8, 1.2, rng, eye0, f_mm);
  AddProps(out.scene, rng, 6, -10, 10, 6, 12, 1.0, 2.5, 4.0, eye0, f_mm, 100);
  out.scene.set_mark_radius_m(1.0);
  for (int i = 0; i < 150; ++i) {
    const double az = Uniform(rng, -60, 60) * kDeg, el = Uniform(rng, 3, 20) * kDeg;
    const double r = Uniform(rng, 60, 200);
    out.scene.AddFreePoint(eye0 + r * Eigen::Vector3d(-std::sin(az) * std::cos(el),
                                                      std::cos(az) * std::cos(el), std::sin(el)));
  }
  CameraMove m;
  for (int a = 0; a < 3; ++a) m.pivot[size_t(a)] = ScalarProfile(eye0[a]);
  m.pan = ScalarProfile(35 * kDeg).AddStep(0.05 * T, 0.95 * T, -75 * kDeg);
  m.tilt = ScalarProfile(0.0).AddStep(0.2 * T, 0.8 * T, 6 * kDeg);
  m.roll = ScalarProfile(0.0);
  out.trajectory = MakeCameraTrajectory(m, PupilInBody(c.lens, focus));
  out.focus_mm = Constant(c, focus);
  out.tstop = Constant(c, 5.6);
  out.description =
      "nodal pan about the entrance pupil: pan +35 -> -40 deg, tilt 0 -> 6 deg; walls "
      "9-16 m, free points 60-200 m";
  nlohmann::json j;
  j["pivot"] = "entrance pupil at the shot's focus (ParametricTrajectory::SetPivot)";
  j["pan_deg"] = {35, -40};
  j["tilt_deg"] = {0, 6};
  j["focus_mm"] = focus;
  out.details_json = DetailsWithCounts(std::move(j), out.scene);
  return out;
}

// low_texture: in a textured room the camera turns right towards a plain
// wall 2 m away (texture 0, only 10 points on it) for the middle third of the
// shot: the visible tracks fall to a handful, then recover.
ScenarioSetup BuildLowTexture(const ScenarioContext& c, Rng& rng) {
  const double T = c.n_frames / c.fps;
  ScenarioSetup out;
  const double focus = 2500.0, f_mm = c.lens.Param(kF, focus);
  const Eigen::Vector3d eye0(2.0, 0, 1.5);
  const auto room = AddRoom(out.scene, -4, 4, -3, 7, 3.0, 10, /*plain_right=*/true);
  SampleRoomPoints(out.scene, room, 7.0, 7.0, rng, eye0, f_mm, /*n_surfaces=*/4);
  AddProps(out.scene, rng, 4, -2.5, 1.5, 1.5, 5.5, 0.4, 0.9, 30.0, eye0, f_mm, 100);
  // A handful of marks on the plain wall: 5 around where the camera holds,
  // 5 spread along the part the turn sweeps over (so no frame is empty).
  out.scene.set_mark_radius_m(4 * 0.0165 / f_mm * 2.0);
  for (int i = 0; i < 10; ++i) {
    // wall_right: u runs from y = 7 towards y = -3, v up.
    const double y = i < 5 ? Uniform(rng, -0.5, 0.7) : Uniform(rng, 0.8, 5.5);
    out.scene.AddPointOnSurface(room[4], 7.0 - y, Uniform(rng, 1.1, 1.8));
  }
  CameraMove m;
  m.pivot[0] = ScalarProfile(eye0.x());
  m.pivot[1] = ScalarProfile(eye0.y()).AddStep(0, T, 0.4);
  m.pivot[2] = ScalarProfile(eye0.z()).AddSinusoid(0.003, 2.1, Uniform(rng, 0, 6.3));
  // Turn right (negative pan) by 90 deg, hold, turn back.
  m.pan = ScalarProfile(10 * kDeg)
              .AddStep(0.15 * T, 0.33 * T, -100 * kDeg)
              .AddStep(0.67 * T, 0.85 * T, 100 * kDeg);
  m.tilt = ScalarProfile(-4 * kDeg).AddSinusoid(0.2 * kDeg, 1.3, Uniform(rng, 0, 6.3));
  m.roll = ScalarProfile(0.0).AddSinusoid(0.1 * kDeg, 1.9, Uniform(rng, 0, 6.3));
  out.trajectory = MakeCameraTrajectory(m, PupilInBody(c.lens, focus));
  out.focus_mm =
      PerFrame(c, [&](double t, double T) { return Blend(t, 0.15 * T, 0.33 * T, focus, 2000.0); });
  out.tstop = Constant(c, 2.8);
  out.description =
      "pan right onto a plain wall 2 m away (10 points) for the middle third, and back";
  nlohmann::json j;
  j["plain_wall"] = "wall_right (x = 4 m), texture 0, 10 points";
  j["hold_on_plain_wall_s"] = {0.33 * T, 0.67 * T};
  out.details_json = DetailsWithCounts(std::move(j), out.scene);
  return out;
}

// The crane scenarios' frames per leg of crane_repeat (one crane_long move at
// its 500-frame size).
constexpr int kCraneLegFrames = 500;

// crane_long: an outdoor crane move over 2000 frames (83 s at 24 fps):
// the camera rises from 1.2 m to 7 m on an arc of 90 deg of radius 15 m
// around a set of buildings, panning to keep them in view and tilting down;
// about 200 tracks per frame. The performance case. The same move is
// stretched over any number of frames, so its accelerations fall with the
// square of the length (issue 17: at 2000 frames 1/16 of the 500-frame
// take's).
//
// crane_repeat (repeat = true): the same scene and arc at crane dynamics
// instead: the 500-frame move (kCraneLegFrames, 20.8 s at 24 fps) up, then
// back down along the same path, and again, whatever the frame count (2000
// frames = four legs). Each leg starts and stops at rest (the arc angle, the
// height and the tilt are minimum-jerk steps), so the accelerations stay
// those of a 500-frame move however long the take.
ScenarioSetup BuildCrane(const ScenarioContext& c, Rng& rng, bool repeat) {
  const double T = c.n_frames / c.fps;
  // One leg: the whole shot for crane_long, kCraneLegFrames for crane_repeat.
  const double TL = repeat ? kCraneLegFrames / c.fps : T;
  const int legs = repeat ? std::max(1, int(std::ceil(T / TL - 1e-9))) : 1;
  ScenarioSetup out;
  const double focus = 15000.0, f_mm = c.lens.Param(kF, focus);
  const double R = 15.0;  // arc radius, m
  const Eigen::Vector3d centre(0, R, 0), eye0(0, 0, 4.0);
  // The arc angle phi around the centre: a ramp of a quarter turn over the
  // shot (crane_long), or a quarter turn up and back per leg pair.
  ScalarProfile phi(0.0);
  if (!repeat) phi.AddRamp(0.5 * M_PI / T);
  for (int k = 0; repeat && k < legs; ++k) {
    phi.AddStep(k * TL, (k + 1) * TL, (k % 2 == 0 ? 0.5 : -0.5) * M_PI);
  }
  // The path of the pupil (the arc below), sampled: point densities fall
  // with the square of the distance d to its nearest sample, so that a
  // surface contributes about the same number of points per image area
  // wherever it is (points per steradian ~ density d^2): the tracks per
  // frame stay near ~200 over the whole move instead of tripling when the
  // camera rises over the far buildings. The odd legs of crane_repeat
  // retrace the even ones (minimum-jerk steps are symmetric: 1 - s(tau) =
  // s(1 - tau)), so one leg's path is the whole path.
  CameraMove m;
  m.pivot[0] = ScalarProfile(0.0).AddSinOf(R, phi, 0.0);
  m.pivot[1] = ScalarProfile(R).AddSinOf(R, phi, -M_PI / 2);
  // A bob of the arm: three slow sines over crane_long; in crane_repeat two
  // raised cosines per leg (0 -> 0.3 m -> 0 and again), so that every leg
  // starts and ends at rest.
  m.pivot[2] = ScalarProfile(1.2);
  if (repeat) {
    m.pivot[2].AddConstant(0.15).AddSinusoid(-0.15, 2.0 / TL, M_PI / 2);
  } else {
    m.pivot[2].AddSinusoid(0.3, 3.0 / TL, 0.0);
  }
  for (int k = 0; k < legs; ++k) {
    if (k % 2 == 0) {
      m.pivot[2].AddStep(k * TL, (k + 0.8) * TL, 5.8);
    } else {
      m.pivot[2].AddStep((k + 0.2) * TL, (k + 1) * TL, -5.8);
    }
  }
  std::vector<Eigen::Vector3d> path;
  for (int i = 0; i <= 64; ++i) {
    const double t = std::min(T, TL) * i / 64.0;
    path.emplace_back(m.pivot[0].Eval(t).v, m.pivot[1].Eval(t).v, m.pivot[2].Eval(t).v);
  }
  auto path_distance = [&](const Eigen::Vector3d& p) {
    double d2 = 1e300;
    for (const Eigen::Vector3d& q : path) d2 = std::min(d2, (p - q).squaredNorm());
    return std::sqrt(d2);
  };
  // Density (points / m^2) at distance d: rho_near within d_near, rho_near
  // (d_near / d)^2 beyond, i.e. ~120 points per steradian beyond 3 m. Chosen
  // for ~200 tracks per frame: mean 181-216 over seeds 1-4 (2000 frames).
  const double kRhoNear = 15.0, kDNear = 3.0;
  auto density_at = [&](double d) { return kRhoNear * std::min(1.0, std::pow(kDNear / d, 2)); };
  const double kMarkPx = 4.0, pitch = 0.0165;
  const int ground =
      out.scene.AddRectangle("ground", 10, Eigen::Vector3d(-45, -30, 0), Eigen::Vector3d::UnitX(),
                             Eigen::Vector3d::UnitY(), 90, 90);
  {
    // Rejection sampling: candidates uniform at kRhoNear, kept with
    // probability density_at(d) / kRhoNear; each mark sized for its own d.
    // Own generator, so that the buildings do not move with the density.
    Rng ground_rng = ChildRng(rng);
    const SceneSurface s = out.scene.surfaces()[size_t(ground)];
    const int n = int(std::lround(kRhoNear * s.size_u_m * s.size_v_m));
    for (int i = 0; i < n; ++i) {
      const double u = Uniform(ground_rng, 0.05, s.size_u_m - 0.05);
      const double v = Uniform(ground_rng, 0.05, s.size_v_m - 0.05);
      const double d = path_distance(s.PointAt(u, v));
      if (Uniform01(ground_rng) * kRhoNear >= density_at(d)) continue;
      out.scene.set_mark_radius_m(kMarkPx * pitch / f_mm * d);
      out.scene.AddPointOnSurface(ground, u, v);
    }
  }
  // Buildings inside the arc (r < 8 m from its centre) and beyond it
  // (r > 22 m): the crane's ring stays clear.
  for (int b = 0; b < 14; ++b) {
    const double a = Uniform(rng, 0, 2 * M_PI);
    const double r = b < 6 ? Uniform(rng, 0, 6.5) : Uniform(rng, 23, 34);
    const Eigen::Vector3d base = centre + Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0);
    const double s0 = Uniform(rng, 2, b < 6 ? 3.5 : 7), s1 = Uniform(rng, 2, b < 6 ? 3.5 : 7);
    const double h = Uniform(rng, 3, 14);
    const size_t first = out.scene.surfaces().size();
    out.scene.AddBox("building" + std::to_string(b), 100 + 10 * b, base, s0, s1, h,
                     Uniform(rng, -0.8, 0.8));
    for (size_t i = first; i < out.scene.surfaces().size(); ++i) {
      const SceneSurface& s = out.scene.surfaces()[i];
      const Eigen::Vector3d mid = s.PointAt(s.size_u_m / 2, s.size_v_m / 2);
      const double d = path_distance(mid);
      SamplePoints(out.scene, int(i), density_at(d), rng, mid + Eigen::Vector3d(d, 0, 0), f_mm,
                   pitch, kMarkPx);
    }
  }
  // The arc: the pivot at angle phi - 90 deg around the centre (the sines of
  // phi above); the pan follows phi with a slow sway; the height rises 1.2 ->
  // 7 m (minimum jerk) with a bob; the tilt steps down on the way up (and,
  // in crane_repeat, back on the way down, mirrored in time as the height).
  m.pan = phi;
  if (repeat) {
    m.pan.AddConstant(2.5 * kDeg).AddSinusoid(-2.5 * kDeg, 2.0 / TL, M_PI / 2);
  } else {
    m.pan.AddSinusoid(5 * kDeg, 2.0 / TL, 0.0);
  }
  m.tilt = ScalarProfile(2 * kDeg);
  for (int k = 0; k < legs; ++k) {
    if (k % 2 == 0) {
      m.tilt.AddStep((k + 0.05) * TL, (k + 0.85) * TL, -20 * kDeg);
    } else {
      m.tilt.AddStep((k + 0.15) * TL, (k + 0.95) * TL, 20 * kDeg);
    }
  }
  m.roll = ScalarProfile(0.0).AddSinusoid(0.4 * kDeg, 0.7, Uniform(rng, 0, 6.3));
  out.trajectory = MakeCameraTrajectory(m, PupilInBody(c.lens, focus));
  out.focus_mm = Constant(c, focus);
  out.tstop = Constant(c, 8.0);
  out.description =
      "outdoor crane: rise 1.2 -> 7 m along a 90 deg arc (r 15 m) around buildings, "
      "pan 90 deg, tilt +2 -> -18 deg";
  if (repeat) {
    out.description += "; up and back every " + std::to_string(kCraneLegFrames) +
                       " frames, from rest to rest (" + std::to_string(legs) + " legs)";
  }
  nlohmann::json j;
  j["rise_m"] = {1.2, 7.0};
  j["pan_deg"] = 90;
  if (repeat) {
    j["leg_frames"] = kCraneLegFrames;
    j["legs"] = legs;
  }
  out.details_json = DetailsWithCounts(std::move(j), out.scene);
  return out;
}

ScenarioSetup BuildCraneLong(const ScenarioContext& c, Rng& rng) {
  return BuildCrane(c, rng, /*repeat=*/false);
}

ScenarioSetup BuildCraneRepeat(const ScenarioContext& c, Rng& rng) {
  return BuildCrane(c, rng, /*repeat=*/true);
}

}  // namespace

const std::vector<ScenarioInfo>& Scenarios() {
  static const std::vector<ScenarioInfo> kScenarios = {
      {"cooke_example",
       "seed section 6: FP x up, then -90 deg about FP z, x, y with 2 s rests; static "
       "position; 12.5 s (300 frames at 24 fps)",
       12.5, &BuildCookeExample},
      {"handheld",
       "handheld walk into a room: shake, whip pan and back, focus pull 3.5 -> 1.6 m; 2 s "
       "(48 frames)",
       2.0, &BuildHandheld},
      {"dolly", "lateral dolly 3 m past props at 2-7 m with a compensating pan; 4 s (96 frames)",
       4.0, &BuildDolly},
      {"focus_pull",
       "18 mm wide lens near objects 0.3-3 m, focus pull 2.5 -> 0.35 -> 1.2 m, T4 -> T2; 4 s", 4.0,
       &BuildFocusPull},
      {"nodal_pan", "pan/tilt about the entrance pupil, far walls and points; 4 s", 4.0,
       &BuildNodalPan},
      {"low_texture", "pan onto a plain wall (a handful of tracks) and back; 6 s (144 frames)", 6.0,
       &BuildLowTexture},
      {"crane_long",
       "outdoor crane rise and 90 deg arc, ~200 tracks per frame; 2000 frames (performance)",
       2000.0 / 24.0, &BuildCraneLong},
      {"crane_repeat",
       "crane_long's scene and arc at crane dynamics: its 500-frame move up and back, "
       "repeated, rest to rest each leg; 2000 frames (4 legs)",
       2000.0 / 24.0, &BuildCraneRepeat},
      {"euroc_replay",
       "REAL recording (EuRoC V1_02 by default): its IMU samples on the lens clocks, its "
       "ground truth as the motion, a room scene; --replay-cut full|static_start|mid_flight",
       0.0, &BuildEurocReplay, /*replay=*/true},
  };
  return kScenarios;
}

const ScenarioInfo* FindScenario(const std::string& name) {
  for (const ScenarioInfo& s : Scenarios())
    if (s.name == name) return &s;
  return nullptr;
}

}  // namespace pt::synth
