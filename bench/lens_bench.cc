// Lens model speed: projection of a 3D point through the non-central Cooke
// camera and the inverse distortion correction (targets: < 1 us each).
// Camera: the S7/i 32mm sample lens of cooke_example at frame 1001.
// Run: ./build/bench/bench_lens
#include <benchmark/benchmark.h>
#include <ceres/jet.h>

#include <random>
#include <stdexcept>
#include <vector>

#include "lensmodel/shot_lens.h"

namespace {

const pt::CookeCamera& Camera() {
  static const pt::CookeCamera cam = [] {
    auto shot =
        pt::ShotLens::Load(std::string(PT_SHARED_DIR) + "/reference/sample_shots/cooke_example");
    if (!shot.ok()) throw std::runtime_error(shot.error());
    return shot->CameraAtIndex(0);
  }();
  return cam;
}

// 4096 points over the whole image at depths 0.3-100 m (from rays of random pixels).
const std::vector<Eigen::Vector3d>& Points() {
  static const std::vector<Eigen::Vector3d> pts = [] {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0, 1919), v(0, 1079), z(std::log(0.3), std::log(100));
    std::vector<Eigen::Vector3d> out;
    for (int i = 0; i < 4096; ++i) {
      const pt::CameraRay ray = Camera().RayFromPixel({u(rng), v(rng)});
      const double depth = std::exp(z(rng));
      out.push_back(ray.origin_C +
                    (depth - ray.origin_C.z()) / ray.direction_C.z() * ray.direction_C);
    }
    return out;
  }();
  return pts;
}

// 4096 undistorted D points over the whole image.
const std::vector<Eigen::Vector2d>& UndistortedD() {
  static const std::vector<Eigen::Vector2d> pts = [] {
    std::mt19937 rng(8);
    std::uniform_real_distribution<double> u(0, 1919), v(0, 1079);
    std::vector<Eigen::Vector2d> out;
    for (int i = 0; i < 4096; ++i)
      out.push_back(Camera().Correct(Camera().PixelToD({u(rng), v(rng)})));
    return out;
  }();
  return pts;
}

void BM_Project(benchmark::State& state) {
  const auto& cam = Camera();
  const auto& pts = Points();
  size_t i = 0;
  Eigen::Vector2d uv;
  for (auto _ : state) {
    const bool ok = cam.Project(pts[i++ & 4095], &uv);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(uv);
  }
}
BENCHMARK(BM_Project);

void BM_ProjectWithJacobian(benchmark::State& state) {
  const auto& cam = Camera();
  const auto& pts = Points();
  size_t i = 0;
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> J;
  for (auto _ : state) {
    const bool ok = cam.Project(pts[i++ & 4095], &uv, &J);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(J);
  }
}
BENCHMARK(BM_ProjectWithJacobian);

// As inside a ceres::AutoDiffCostFunction with a 6-dof pose + 3-dof point (9 Jet parts).
void BM_ProjectJet9(benchmark::State& state) {
  using Jet = ceres::Jet<double, 9>;
  const auto& cam = Camera();
  const auto& pts = Points();
  size_t i = 0;
  Jet uv[2];
  for (auto _ : state) {
    const Eigen::Vector3d& p = pts[i++ & 4095];
    const Jet pj[3] = {Jet(p.x(), 6), Jet(p.y(), 7), Jet(p.z(), 8)};
    const bool ok = cam.Project(pj, uv);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(uv);
  }
}
BENCHMARK(BM_ProjectJet9);

void BM_InverseCorrection(benchmark::State& state) {
  const auto& cam = Camera();
  const auto& pts = UndistortedD();
  size_t i = 0;
  Eigen::Vector2d d;
  for (auto _ : state) {
    const bool ok = cam.Distort(pts[i++ & 4095], &d);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(d);
  }
}
BENCHMARK(BM_InverseCorrection);

void BM_Correction(benchmark::State& state) {
  const auto& cam = Camera();
  const auto& pts = UndistortedD();
  size_t i = 0;
  for (auto _ : state) {
    Eigen::Vector2d u = cam.Correct(pts[i++ & 4095]);
    benchmark::DoNotOptimize(u);
  }
}
BENCHMARK(BM_Correction);

void BM_RayFromPixel(benchmark::State& state) {
  const auto& cam = Camera();
  const auto& pts = UndistortedD();
  size_t i = 0;
  for (auto _ : state) {
    pt::CameraRay r = cam.RayFromPixel(cam.DToPixel(pts[i++ & 4095]));
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_RayFromPixel);

}  // namespace
