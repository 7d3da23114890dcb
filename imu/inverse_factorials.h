// 1/n! for n = 0..16: the coefficients of the small-angle series of the
// preintegration's flow coefficients, f_m(u) = sum_n (-1)^n u^n / (2n + m)!
// (FlowCoefficients in imu/preintegration.h). One table for the three
// evaluations of that series: the templated one (double and ceres::Jet), its
// unrolled double version (FlowCoefficientsFast, imu/preintegration.cc) and
// the kernel's packed one (FlowCoefficientsPacked,
// imu/preintegration_kernel.cc), so that they use the same constants to the
// bit. Internal to pt_imu.
#pragma once

namespace pt::internal {

inline constexpr double kInvFact[17] = {1.0,
                                        1.0,
                                        1.0 / 2,
                                        1.0 / 6,
                                        1.0 / 24,
                                        1.0 / 120,
                                        1.0 / 720,
                                        1.0 / 5040,
                                        1.0 / 40320,
                                        1.0 / 362880,
                                        1.0 / 3628800,
                                        1.0 / 39916800,
                                        1.0 / 479001600,
                                        1.0 / 6227020800.0,
                                        1.0 / 87178291200.0,
                                        1.0 / 1307674368000.0,
                                        1.0 / 20922789888000.0};

}  // namespace pt::internal
