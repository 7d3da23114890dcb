// The two-clock preintegration kernel: PreintegrateTwoClock's step loop
// (imu/preintegration.h; the readable reference is ImuPreintegrator::Step in
// imu/preintegration.cc) on plain double arrays, and the choice of its build.
// Internal to pt_imu: preintegration.cc copies a window's samples into
// KernelArgs, calls RunTwoClockKernel and copies KernelOut into the
// PreintegratedImu.
//
// Two-clock kernel (PreintegrateTwoClock's step loop) on plain double arrays.
//
// The same scheme and the same z-space bookkeeping as ImuPreintegrator::Step
// plus the live-sample slots (see the header comment), written with GCC/Clang
// vector extensions: a 3-vector is one 4-lane vector (x, y, z, 0) and a 3x3
// block is three such columns. The body is compiled twice, for the baseline
// ISA and (if the CPU has them, chosen once at run time) for AVX2 + FMA. The
// two builds do the same operations in the same order except that the AVX2
// one contracts a * b + c into fused multiply-adds (12 % fewer instructions),
// so they agree to rounding (~1e-15 relative), not bit for bit; on a given
// CPU the results are deterministic. No Eigen inside the kernel (its
// templates must not be compiled for another ISA): the wrapper copies the
// window's samples into plain arrays, the kernel maps z to the 9-state
// itself (as ImuPreintegrator::GetInto) and the wrapper copies the result
// into the PreintegratedImu.
//
// Per step, with R = dR (start of step), phi = w dt, K = [phi]x,
// S = phi phi^T, RK = R K, q = R phi, RA = R [a]x, c = {f2, f3, f4, g2, g3, g4}
// (FlowCoefficients), the products with R are formed from the structure of
// the local blocks instead of 3x3 products:
//   R (al I + be K + ga S)   column j = al R_j + be RK_j + (ga phi_j) q
//     E:    al = 1 - f2 u, be = 1 - f3 u, ga = f2        (R' = R E)
//     Bphi: -dt (1 - f3 u), -dt f2, -dt f3               (= -dt R Gamma1)
//     A2:   -dt^2 (1/2 - f4 u), -dt^2 f3, -dt^2 f4        (= -dt^2 R Gamma2)
//   s R D = s [(R v) phi^T + fb q a^T + fb (phi.a) R - fa RA],
//     v = 2 ga' (phi x a) + 2 gb (phi x (phi x a)) - 2 fb a:
//     Bv = -dt^2 R D1 (ga', gb, fb, fa) = (g2, g3, f3, f2),
//     Bp = -dt^3 R D2 (g3, g4, f4, f3)
//   dv_inc = dt R (a + f2 phi x a + f3 phi x (phi x a))  (= dt R Gamma1 a)
//   dp_inc = dt^2 R (a/2 + f3 phi x a + f4 phi x (phi x a))
// and the z-space inputs G_g = [Bphi; Bv + [Dv]x Bphi; Bp - T Bv + [Dp - T Dv]x Bphi],
// G_a = [Bphi; A2 - T Bphi] with the increments after the step.
// Bias Jacobians: Z = sum over steps of G = sum over samples of their slot C
// (the two interpolation weights of a step add up to one), so with the
// covariance they are summed when a slot is folded.
//
// The kernel is in its own file (preintegration_kernel.cc) next to the
// reference integrator, as basalt keeps its hot kernels;
// tests/imu/preintegration_kernel_test.cc checks that the two agree and
// that the AVX2 and portable builds agree to rounding.
#pragma once

#include <cstdint>

// The hot functions are flattened (every call inlined): GCC's inlining
// budget otherwise leaves Eigen's small fixed-size kernels as calls.
#if defined(__GNUC__)
#define PT_PREINT_INLINE __attribute__((always_inline)) inline
#define PT_PREINT_FLATTEN __attribute__((flatten))
#else
#define PT_PREINT_INLINE inline
#define PT_PREINT_FLATTEN
#endif

namespace pt::internal {

// One sensor's samples of the window (copied): times, raw values (4 doubles
// per sample, lane 3 zero) and 1 / local spacing (0 where undefined).
struct KernelStream {
  const int64_t* t;
  const double* v;
  const double* inv_h;
};
struct KernelArgs {
  KernelStream accel, gyro;
  int64_t t0, t1;
  double bias_a[4], bias_g[4];  // lane 3 zero
  double var_a[4], var_g[4];    // density^2, lane 3 zero
  double integration_variance;
};
// The window's result (3x3 blocks as 3 columns of 4 lanes, lane 3 unused).
struct KernelOut {
  double R[12];  // dR
  double dv[4], dp[4];
  double T;         // sum of the step lengths, s
  double J[5][12];  // dR_dbg, dv_dba, dv_dbg, dp_dba, dp_dbg
  double cov[81];   // [dtheta, dv, dp], column-major (only if Cov)
  int steps;
  int ia, ig;  // final bracket (left sample) of each sensor, local index
};

// Runs the kernel on one window (args.t0 <= args.t1; with t1 > t0 the
// streams hold the samples bracketing [t0, t1], checked by the caller):
// the AVX2 + FMA build when the CPU has both (and the portable one is not
// forced: ForcePortablePreintegrationKernel, imu/preintegration.h), else the
// portable build. compute_covariance = false leaves out->cov unset.
void RunTwoClockKernel(const KernelArgs& args, bool compute_covariance, KernelOut* out);

}  // namespace pt::internal
