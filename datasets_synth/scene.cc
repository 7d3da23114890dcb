#include "datasets_synth/scene.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace pt::synth {

int Scene::AddRectangle(const std::string& name, int texture_id, const Eigen::Vector3d& origin_W,
                        const Eigen::Vector3d& axis_u_W, const Eigen::Vector3d& axis_v_W,
                        double size_u_m, double size_v_m) {
  if (!(axis_u_W.norm() > 0) || !(axis_v_W.norm() > 0)) {
    throw std::invalid_argument("Scene::AddRectangle(" + name + "): zero axis");
  }
  const Eigen::Vector3d u = axis_u_W.normalized(), v = axis_v_W.normalized();
  if (std::abs(u.dot(v)) > 1e-9) {
    throw std::invalid_argument("Scene::AddRectangle(" + name + "): axes not orthogonal");
  }
  if (!(size_u_m > 0) || !(size_v_m > 0)) {
    throw std::invalid_argument("Scene::AddRectangle(" + name + "): size must be > 0");
  }
  SceneSurface s;
  s.id = int(surfaces_.size());
  s.texture_id = texture_id;
  s.name = name;
  s.origin_W = origin_W;
  s.axis_u_W = u;
  s.axis_v_W = v;
  s.size_u_m = size_u_m;
  s.size_v_m = size_v_m;
  surfaces_.push_back(s);
  return s.id;
}

int Scene::AddBox(const std::string& name, int texture_id, const Eigen::Vector3d& base_centre_W,
                  double sx, double sy, double sz, double yaw_rad) {
  if (!(sx > 0 && sy > 0 && sz > 0)) throw std::invalid_argument("Scene::AddBox: size <= 0");
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  const Eigen::Vector3d ex(c, s, 0), ey(-s, c, 0), ez(0, 0, 1);
  const Eigen::Vector3d o = base_centre_W - 0.5 * sx * ex - 0.5 * sy * ey;  // corner (-,-,0)
  const int group = n_boxes_++;
  const size_t first = surfaces_.size();
  // Each face: origin, u, v with u x v outwards.
  AddRectangle(name + "_top", texture_id + 0, o + sz * ez, ex, ey, sx, sy);  // +z
  AddRectangle(name + "_front", texture_id + 1, o, ex, ez, sx, sz);          // -y: ex x ez = -ey
  AddRectangle(name + "_back", texture_id + 2, o + sy * ey + sx * ex, -ex, ez, sx, sz);  // +y
  AddRectangle(name + "_left", texture_id + 3, o + sy * ey, -ey, ez, sy, sz);            // -x
  AddRectangle(name + "_right", texture_id + 4, o + sx * ex, ey, ez, sy, sz);            // +x
  for (size_t i = first; i < surfaces_.size(); ++i) surfaces_[i].group = group;
  return group;
}

bool Scene::Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                      double t_max, SceneHit* hit) const {
  double best = t_max;
  int best_id = -1;
  double bu = 0, bv = 0;
  bool front = true;
  for (const SceneSurface& s : surfaces_) {
    const Eigen::Vector3d n = s.Normal();
    const double nd = n.dot(d);
    if (nd == 0.0) continue;
    const double t = n.dot(s.origin_W - o) / nd;
    if (!(t > t_min && t < best)) continue;
    const Eigen::Vector3d q = o + t * d - s.origin_W;
    const double u = q.dot(s.axis_u_W), v = q.dot(s.axis_v_W);
    if (u < 0 || u > s.size_u_m || v < 0 || v > s.size_v_m) continue;
    best = t;
    best_id = s.id;
    bu = u;
    bv = v;
    front = nd < 0;
  }
  if (best_id < 0) return false;
  if (hit) {
    hit->t = best;
    hit->surface = best_id;
    hit->u = bu;
    hit->v = bv;
    hit->p_W = surfaces_[size_t(best_id)].PointAt(bu, bv);
    hit->front = front;
  }
  return true;
}

bool Scene::Blocked(const Eigen::Vector3d& from_W, const Eigen::Vector3d& to_W,
                    int ignore_surface) const {
  const Eigen::Vector3d d = to_W - from_W;
  constexpr double kMargin = 1e-9;
  for (const SceneSurface& s : surfaces_) {
    if (s.id == ignore_surface) continue;
    const Eigen::Vector3d n = s.Normal();
    const double nd = n.dot(d);
    if (nd == 0.0) continue;
    const double t = n.dot(s.origin_W - from_W) / nd;
    if (!(t > kMargin && t < 1.0 - kMargin)) continue;
    const Eigen::Vector3d q = from_W + t * d - s.origin_W;
    const double u = q.dot(s.axis_u_W), v = q.dot(s.axis_v_W);
    if (u < 0 || u > s.size_u_m || v < 0 || v > s.size_v_m) continue;
    return true;
  }
  return false;
}

bool Scene::Visible(const ScenePoint& p, const Eigen::Vector3d& eye_W) const {
  if (p.surface >= 0) {
    const SceneSurface& s = surfaces_[size_t(p.surface)];
    if (!(s.Normal().dot(eye_W - p.p_W) > 0)) return false;
  }
  return !Blocked(eye_W, p.p_W, p.surface);
}

int Scene::AddPointOnSurface(int surface, double u, double v) {
  if (surface < 0 || surface >= int(surfaces_.size())) {
    throw std::invalid_argument("Scene::AddPointOnSurface: no surface " + std::to_string(surface));
  }
  ScenePoint p;
  p.id = int(points_.size());
  p.surface = surface;
  p.u = u;
  p.v = v;
  p.p_W = surfaces_[size_t(surface)].PointAt(u, v);
  p.mark_radius_m = mark_radius_m_;
  points_.push_back(p);
  return p.id;
}

int Scene::AddFreePoint(const Eigen::Vector3d& p_W) {
  ScenePoint p;
  p.id = int(points_.size());
  p.p_W = p_W;
  p.mark_radius_m = mark_radius_m_;
  points_.push_back(p);
  return p.id;
}

void Scene::SamplePointsOnSurfaces(int n, Rng& rng, const std::vector<int>& surfaces,
                                   double margin_m) {
  std::vector<int> ids = surfaces;
  if (ids.empty())
    for (const SceneSurface& s : surfaces_) ids.push_back(s.id);
  std::vector<double> cum;
  double total = 0;
  for (int id : ids) {
    const SceneSurface& s = surfaces_.at(size_t(id));
    const double a =
        std::max(0.0, s.size_u_m - 2 * margin_m) * std::max(0.0, s.size_v_m - 2 * margin_m);
    total += a;
    cum.push_back(total);
  }
  if (!(total > 0)) throw std::invalid_argument("Scene::SamplePointsOnSurfaces: no area");
  for (int i = 0; i < n; ++i) {
    const double x = Uniform01(rng) * total;
    size_t k = 0;
    while (k + 1 < cum.size() && cum[k] <= x) ++k;
    const SceneSurface& s = surfaces_[size_t(ids[k])];
    const double u = Uniform(rng, margin_m, s.size_u_m - margin_m);
    const double v = Uniform(rng, margin_m, s.size_v_m - margin_m);
    AddPointOnSurface(s.id, u, v);
  }
}

}  // namespace pt::synth
