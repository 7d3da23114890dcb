// Scene geometry of the synthetic-shot generator: textured analytic
// surfaces (planar rectangles; a box is five or six of them), ray-surface
// intersection (nearest hit) for the renderer and for occlusion, and the 3D
// feature points, sampled ON the surfaces so that image features (rendered)
// and truth points (tracks.csv, truth/points.csv) agree. A few free-standing
// points (surface = -1, e.g. far points of a nodal pan) are allowed; they
// are not drawn by the renderer.
//
// A rectangle (all lengths in metres, W frame, z up):
//   X(u, v) = origin_W + u axis_u_W + v axis_v_W,  u in [0, size_u], v in [0, size_v]
//   axis_u_W, axis_v_W: orthonormal; front normal n = axis_u_W x axis_v_W.
// (u, v) is the surface's 2D texture parametrisation in metres: the renderer
// evaluates texture `texture_id` at (u, v) (texture.h, the renderer's own).
// texture_id 0 (kPlainTexture) is a plain surface with no detail (the blank
// wall of low_texture): render it flat; other ids are procedural textures.
// The surface is opaque from both sides (occlusion), but points on it are
// visible only from its FRONT side (camera on the side n points to).
//
// Ray intersection: a ray o + t d (d need not be unit, t in (t_min, t_max))
// hits rectangle s at t = n.(origin - o) / n.d when n.d != 0 and the hit's
// (u, v) lies inside. Nearest hit = the smallest such t over all surfaces.
//
// Feature points. ScenePoint (id, p_W, surface, u, v): p_W = X(u, v) of its
// surface exactly. The renderer draws a trackable mark (texture.h decides
// which) centred at each point's (u, v), of radius about the point's
// `mark_radius_m` on the surface (chosen per point for its typical depth), so that the mark's image
// centre is the point's projection. Point ids are unique and never reused; a track id equals its
// point id.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "datasets_synth/random.h"

namespace pt::synth {

constexpr int kPlainTexture = 0;  // a surface without detail

struct SceneSurface {
  int id = 0;          // index in Scene::surfaces()
  int texture_id = 0;  // which procedural texture (and its seed), texture.h
  std::string name;    // "ground", "wall_back", "box3_top", ...
  Eigen::Vector3d origin_W = Eigen::Vector3d::Zero();   // corner (u, v) = (0, 0), m
  Eigen::Vector3d axis_u_W = Eigen::Vector3d::UnitX();  // unit
  Eigen::Vector3d axis_v_W = Eigen::Vector3d::UnitY();  // unit, orthogonal to axis_u_W
  double size_u_m = 1.0, size_v_m = 1.0;
  int group = -1;  // box index for box faces, -1 for a lone rectangle

  Eigen::Vector3d Normal() const { return axis_u_W.cross(axis_v_W); }  // front side
  Eigen::Vector3d PointAt(double u, double v) const {
    return origin_W + u * axis_u_W + v * axis_v_W;
  }
};

struct SceneHit {
  double t = 0;         // ray parameter of the hit
  int surface = -1;     // SceneSurface::id
  double u = 0, v = 0;  // texture coordinates, m
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  bool front = true;  // the ray arrives from the front side (n.d < 0)
};

struct ScenePoint {
  int id = 0;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  int surface = -1;             // -1: free-standing (not drawn)
  double u = 0, v = 0;          // on its surface, m
  double mark_radius_m = 0.01;  // size of the mark the renderer draws, m
};

class Scene {
 public:
  // A rectangle; returns its id. Axes are normalised; axes that are zero or
  // not orthogonal (|u.v| > 1e-9 after normalising), or sizes <= 0, are a
  // broken precondition (throws std::invalid_argument).
  int AddRectangle(const std::string& name, int texture_id, const Eigen::Vector3d& origin_W,
                   const Eigen::Vector3d& axis_u_W, const Eigen::Vector3d& axis_v_W,
                   double size_u_m, double size_v_m);
  // An axis-aligned-in-yaw box: centre (x, y) on the ground plane z = z0,
  // size sx, sy, sz (m), rotated by yaw (rad, about W z). Five faces (no
  // bottom), normals outwards; face k gets texture_id + k. Returns the box
  // index (SceneSurface::group).
  int AddBox(const std::string& name, int texture_id, const Eigen::Vector3d& base_centre_W,
             double sx, double sy, double sz, double yaw_rad);

  const std::vector<SceneSurface>& surfaces() const { return surfaces_; }
  const std::vector<ScenePoint>& points() const { return points_; }
  // Mark radius given to points added from now on, m.
  double mark_radius_m() const { return mark_radius_m_; }
  void set_mark_radius_m(double r) { mark_radius_m_ = r; }

  // Nearest hit of o + t d with t in (t_min, t_max). False if none.
  bool Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max,
                 SceneHit* hit) const;
  // True if a surface other than `ignore_surface` blocks the segment from
  // `from_W` to `to_W` (strictly between, with a relative margin of 1e-9 at
  // both ends).
  bool Blocked(const Eigen::Vector3d& from_W, const Eigen::Vector3d& to_W,
               int ignore_surface = -1) const;
  // True if point `p` is visible from `eye_W`: on the front side of its
  // surface (free points: always) and not blocked.
  bool Visible(const ScenePoint& p, const Eigen::Vector3d& eye_W) const;

  // Points: a new point gets id = points().size() (ids 0, 1, 2, ...).
  int AddPointOnSurface(int surface, double u, double v);
  int AddFreePoint(const Eigen::Vector3d& p_W);
  // n points uniform in area over the surfaces listed (all if empty),
  // keeping `margin_m` from each surface's edges.
  void SamplePointsOnSurfaces(int n, Rng& rng, const std::vector<int>& surfaces = {},
                              double margin_m = 0.02);

 private:
  std::vector<SceneSurface> surfaces_;
  std::vector<ScenePoint> points_;
  int n_boxes_ = 0;
  double mark_radius_m_ = 0.01;
};

}  // namespace pt::synth
