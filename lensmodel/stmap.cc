#include "lensmodel/stmap.h"

#include <algorithm>
#include <cmath>
#include <new>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "lensmodel/parallel_rows.h"

namespace pt {

namespace {

// An uninitialised float buffer, 2 MB aligned and (Linux) advised to use
// transparent huge pages: first-touch page faults dominate otherwise.
float* AllocateMapBuffer(size_t floats) {
  constexpr size_t kAlign = size_t(2) << 20;
  const size_t bytes = (floats * sizeof(float) + kAlign - 1) / kAlign * kAlign;
  void* p = std::aligned_alloc(kAlign, bytes);
  if (p == nullptr) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  madvise(p, bytes, MADV_HUGEPAGE);  // advisory; failure only costs speed
#endif
  return static_cast<float*>(p);
}

}  // namespace

StMap ComputeStMap(const CookeCamera& camera, StMapKind kind, int threads) {
  StMap map;
  const int W = camera.width(), H = camera.height();
  map.width = W;
  map.height = H;
  map.rgba.reset(AllocateMapBuffer(map.size()));  // uninitialised: every value is written below
  const double valid_r2 = camera.valid_radius_d() * camera.valid_radius_d();
  // Per band: invalid count and max displacement, merged after the join.
  struct BandStats {
    int64_t invalid = 0;
    double max_disp = 0;
  };
  std::vector<BandStats> rows(static_cast<size_t>(H));
  ParallelRows(H, threads, [&](int row_begin, int row_end) {
    for (int j = row_begin; j < row_end; ++j) {
      BandStats& st = rows[size_t(j)];
      float* out = map.rgba.get() + size_t(j) * size_t(W) * 4;
      // Newton for the undistort map starts from the linear extrapolation of
      // the two previous pixels' solutions (error O(pixel^2 x curvature)), so
      // it converges in two or three iterations instead of five or six from
      // the undistorted point; the fixed point is the same (the correction is
      // one-to-one on the valid region).
      Eigen::Vector2d prev_src = Eigen::Vector2d::Zero(), prev2_src = prev_src, start = prev_src;
      int have_prev = 0;  // consecutive valid solutions just before pixel i
      for (int i = 0; i < W; ++i, out += 4) {
        const Eigen::Vector2d q{double(i), double(j)};
        Eigen::Vector2d src;
        bool ok;
        if (kind == StMapKind::kUndistort) {
          if (have_prev >= 2) start = 2.0 * prev_src - prev2_src;
          if (have_prev == 1) start = prev_src;
          ok = camera.DistortPixel(q, &src, have_prev ? &start : nullptr);
          have_prev = ok ? std::min(have_prev + 1, 2) : 0;
          prev2_src = prev_src;
          prev_src = src;
        } else {
          ok = camera.PixelToD(q).squaredNorm() <= valid_r2;
          src = camera.UndistortPixel(q);
        }
        ok = ok && src.allFinite();
        if (!ok) {
          out[0] = out[1] = kInvalidStValue;
          out[2] = out[3] = 0.0f;
          ++st.invalid;
          continue;
        }
        out[0] = float(PixelToStS(src.x(), W));
        out[1] = float(PixelToStT(src.y(), H));
        out[2] = 0.0f;
        out[3] = 1.0f;
        st.max_disp = std::max(st.max_disp, (src - q).norm());
      }
    }
  });
  for (const BandStats& st : rows) {
    map.invalid_pixels += st.invalid;
    map.max_displacement_px = std::max(map.max_displacement_px, st.max_disp);
  }
  return map;
}

}  // namespace pt
