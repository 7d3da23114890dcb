// Intersection areas of two circles and of three circles with collinear
// centres, for the optical-vignetting model (seed section 9, corrected by
// ../shared/spec/ERRATA.md items 2 and 5).
//
// Units: radii and distances in any one length unit; areas in that unit
// squared. The shading model uses the iris unit (1 / T-stop).
//
// Both functions are templated on the scalar (double, float, ceres::Jet).
// Branch decisions compare scalar values (for a Jet, its value part), so a
// Jet's derivative is that of the branch taken. The value is continuous
// across every branch boundary (tested in tests/lensmodel/circle_area_test.cc);
// the derivative need not be.
//
// Conventions settled here (docs/shading.md):
// - A radius <= 0 is an empty circle: every area involving it is 0. (The
//   shading polynomials a_f(x), a_r(x) can go negative far outside the fitted
//   range; an element of non-positive radius passes no light.)
// - Distances must be >= 0 (the caller orders the circles along the line;
//   see OpticalVignetting in lensmodel/shading.h).
// - Eq. 13 is evaluated through atan2 (same value, no acos domain issue at
//   tangency); a tangency detected only through rounding returns the limit.
#pragma once

#include <cmath>

namespace pt {

namespace circle_area_internal {
constexpr double kPi = 3.14159265358979323846;

}  // namespace circle_area_internal

// The branch of eqs. 11-13 that TwoCircleArea takes (for tests and docs).
enum class TwoCircleBranch {
  kEmpty,        // a radius <= 0
  kDisjoint,     // eq. 11: r + R < d
  kSmallInside,  // eq. 12, first case: r <= R - d (circle r inside circle R)
  kLargeInside,  // eq. 12, second case: R <= r - d (circle R inside circle r)
  kLens,         // eq. 13: the circles properly intersect
};

template <typename T>
TwoCircleBranch TwoCircleAreaBranch(const T& R, const T& r, const T& d) {
  if (!(R > T(0)) || !(r > T(0))) return TwoCircleBranch::kEmpty;
  if (r + R < d) return TwoCircleBranch::kDisjoint;
  if (r <= R - d) return TwoCircleBranch::kSmallInside;
  if (R <= r - d) return TwoCircleBranch::kLargeInside;
  return TwoCircleBranch::kLens;
}

// A(R, r, d): area of the intersection of two circles of radii R and r whose
// centres are d apart (seed section 9.1, eqs. 11-13; ERRATA 2: `<=` in eq. 12):
//   A = 0                                 if r + R < d                 (11)
//   A = pi r^2                            if r <= R - d                (12)
//   A = pi R^2                            if R <= r - d                (12)
//   A = r^2 acos((d^2 + r^2 - R^2) / (2 d r))
//     + R^2 acos((d^2 + R^2 - r^2) / (2 d R))
//     - 1/2 sqrt((-d + r + R)(d + r - R)(d - r + R)(d + r + R))    otherwise (13)
// Eq. 13 is reached only with |R - r| < d <= R + r, hence d > 0 and r, R > 0:
// no division by zero (in particular at d = 0, where eq. 12 always applies).
template <typename T>
T TwoCircleArea(const T& R, const T& r, const T& d) {
  using circle_area_internal::kPi;
  using std::atan2;
  using std::sqrt;
  switch (TwoCircleAreaBranch(R, r, d)) {
    case TwoCircleBranch::kEmpty:
    case TwoCircleBranch::kDisjoint:
      return T(0);
    case TwoCircleBranch::kSmallInside:
      return T(kPi) * r * r;
    case TwoCircleBranch::kLargeInside:
      return T(kPi) * R * R;
    case TwoCircleBranch::kLens:
      break;
  }
  // Eq. 13, evaluated in the equivalent, well-conditioned form: with the
  // triangle of sides d, r, R (Heron: its area is sqrt(q) / 4), the angle at
  // the centre of circle r is acos((d^2 + r^2 - R^2) / (2 d r))
  // = atan2(sqrt(q), d^2 + r^2 - R^2), and likewise for R. (acos near +-1
  // loses half the digits near tangency; atan2 does not.)
  const T q = (-d + r + R) * (d + r - R) * (d - r + R) * (d + r + R);
  if (!(q > T(0))) {
    // Tangent to rounding: the limit of eq. 13 (external tangency d = r + R
    // gives 0, internal tangency d = |R - r| gives pi min(r, R)^2). Returned
    // directly so that a Jet does not see sqrt'(0) = inf.
    // The two tangencies lie on either side of d = max(r, R).
    const bool r_smaller = r < R;
    if (d >= (r_smaller ? R : r)) return T(0);
    return r_smaller ? T(kPi) * r * r : T(kPi) * R * R;
  }
  const T sqrt_q = sqrt(q);
  const T angle_r = atan2(sqrt_q, d * d + r * r - R * R);
  const T angle_R = atan2(sqrt_q, d * d + R * R - r * r);
  return r * r * angle_r + R * R * angle_R - T(0.5) * sqrt_q;
}

// The branch of eqs. 14-18 that ThreeCircleArea takes (for tests and docs).
enum class ThreeCircleBranch {
  kEmpty,           // a radius <= 0
  kDisjoint12,      // eq. 14: r1 + r2 < d12
  kDisjoint23,      // eq. 14: r2 + r3 < d23
  kDisjoint13,      // eq. 14: r1 + r3 < d13
  kOneInsideAll,    // eq. 15, circle 1 inside circles 2 and 3
  kTwoInsideAll,    // eq. 15, circle 2 inside circles 1 and 3
  kThreeInsideAll,  // eq. 15, circle 3 inside circles 1 and 2
  kCovered1,        // eq. 16, circle 1 covers circle 2 or 3: A(r2, r3, d23)
  kCovered2,        // eq. 16, circle 2 covers circle 1 or 3: A(r1, r3, d13)
  kCovered3,        // eq. 16, circle 3 covers circle 1 or 2: A(r1, r2, d12)
  kMiddleFree,      // eq. 18, d_2,13 <= r2: A(r1, r3, d13)
  kMiddleCuts,      // eq. 18, d_2,13 > r2: A(r1, r2, d12) + A(r2, r3, d23) - pi r2^2
};

// d_2,13 squared (seed eq. 17, correct per ERRATA 5): squared distance from
// the middle centre p2 to the intersection points of circles 1 and 3, by
// Stewart's theorem on the collinear centres (d13 = d12 + d23 > 0):
//   d_2,13^2 = (d12 (r3^2 - d23^2) + d23 (r1^2 - d12^2)) / (d12 + d23).
// Meaningful only when circles 1 and 3 properly intersect.
template <typename T>
T MiddleToCornerDistanceSquared(const T& r1, const T& r3, const T& d12, const T& d23) {
  return (d12 * (r3 * r3 - d23 * d23) + d23 * (r1 * r1 - d12 * d12)) / (d12 + d23);
}

template <typename T>
ThreeCircleBranch ThreeCircleAreaBranch(const T& r1, const T& r2, const T& r3, const T& d12,
                                        const T& d23) {
  const T d13 = d12 + d23;
  if (!(r1 > T(0)) || !(r2 > T(0)) || !(r3 > T(0))) return ThreeCircleBranch::kEmpty;
  // Eq. 14.
  if (r1 + r2 < d12) return ThreeCircleBranch::kDisjoint12;
  if (r2 + r3 < d23) return ThreeCircleBranch::kDisjoint23;
  if (r1 + r3 < d13) return ThreeCircleBranch::kDisjoint13;
  // Eq. 15.
  if (r1 <= r2 - d12 && r1 <= r3 - d13) return ThreeCircleBranch::kOneInsideAll;
  if (r2 <= r1 - d12 && r2 <= r3 - d23) return ThreeCircleBranch::kTwoInsideAll;
  if (r3 <= r1 - d13 && r3 <= r2 - d23) return ThreeCircleBranch::kThreeInsideAll;
  // Eq. 16.
  if (r2 <= r1 - d12 || r3 <= r1 - d13) return ThreeCircleBranch::kCovered1;
  if (r1 <= r2 - d12 || r3 <= r2 - d23) return ThreeCircleBranch::kCovered2;
  if (r1 <= r3 - d13 || r2 <= r3 - d23) return ThreeCircleBranch::kCovered3;
  // Eqs. 17-18. Here circles 1 and 3 properly intersect, so d13 > 0.
  if (MiddleToCornerDistanceSquared(r1, r3, d12, d23) <= r2 * r2) {
    return ThreeCircleBranch::kMiddleFree;
  }
  return ThreeCircleBranch::kMiddleCuts;
}

// B(r1, r2, r3, d12, d23): area of the intersection of three circles with
// collinear centres p1, p2, p3 in that order along the line, |p1 p2| = d12,
// |p2 p3| = d23, d13 = d12 + d23 (seed section 9.2, eqs. 14-18):
//   B = 0 if r1 + r2 < d12, or r2 + r3 < d23, or r1 + r3 < d13          (14)
//   B = pi r_i^2 if circle i is inside both others (r_i <= r_j - d_ij)  (15)
//   B = A of the other two if one circle covers another                 (16)
//   d_2,13 from eq. 17;
//   B = A(r1, r3, d13)                           if d_2,13 <= r2        (18)
//   B = A(r1, r2, d12) + A(r2, r3, d23) - pi r2^2 if d_2,13 > r2        (18)
// Preconditions (not checked: hot templated code): d12 >= 0, d23 >= 0.
template <typename T>
T ThreeCircleArea(const T& r1, const T& r2, const T& r3, const T& d12, const T& d23) {
  using circle_area_internal::kPi;
  const T d13 = d12 + d23;
  switch (ThreeCircleAreaBranch(r1, r2, r3, d12, d23)) {
    case ThreeCircleBranch::kEmpty:
    case ThreeCircleBranch::kDisjoint12:
    case ThreeCircleBranch::kDisjoint23:
    case ThreeCircleBranch::kDisjoint13:
      return T(0);
    case ThreeCircleBranch::kOneInsideAll:
      return T(kPi) * r1 * r1;
    case ThreeCircleBranch::kTwoInsideAll:
      return T(kPi) * r2 * r2;
    case ThreeCircleBranch::kThreeInsideAll:
      return T(kPi) * r3 * r3;
    case ThreeCircleBranch::kCovered1:
      return TwoCircleArea(r2, r3, d23);
    case ThreeCircleBranch::kCovered2:
      return TwoCircleArea(r1, r3, d13);
    case ThreeCircleBranch::kCovered3:
      return TwoCircleArea(r1, r2, d12);
    case ThreeCircleBranch::kMiddleFree:
      return TwoCircleArea(r1, r3, d13);
    case ThreeCircleBranch::kMiddleCuts:
      break;
  }
  const T b = TwoCircleArea(r1, r2, d12) + TwoCircleArea(r2, r3, d23) - T(kPi) * r2 * r2;
  return b > T(0) ? b : T(0);  // >= 0 exactly; guards rounding only
}

}  // namespace pt
