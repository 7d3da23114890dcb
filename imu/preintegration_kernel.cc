// The two-clock preintegration kernel and the choice of its build
// (preintegration_kernel.h).
#include "imu/preintegration_kernel.h"

#include <algorithm>
#include <atomic>
#include <cstring>

#include "imu/inverse_factorials.h"
#include "imu/preintegration.h"

namespace pt {
namespace internal {

namespace {

// GCC / Clang vector extensions.
typedef double V4 __attribute__((vector_size(32)));
typedef long long V4i __attribute__((vector_size(32)));
#if defined(__clang__)
#define PT_V4_PERM(a, i, j, k) __builtin_shufflevector((a), (a), i, j, k, 3)
#else
#define PT_V4_PERM(a, i, j, k) __builtin_shuffle((a), V4i{i, j, k, 3})
#endif

PT_PREINT_INLINE void Load4(V4& r, const double* p) { std::memcpy(&r, p, sizeof(V4)); }
PT_PREINT_INLINE void Store4(double* p, const V4& r) { std::memcpy(p, &r, sizeof(V4)); }
// r = x cross m, with x's permutations xp = x.yzx, xq = x.zxy precomputed.
PT_PREINT_INLINE void CrossPre(V4& r, const V4& xp, const V4& xq, const V4& mp, const V4& mq) {
  r = xp * mq - xq * mp;
}

// 3x3 blocks as 3 columns: out = M N, out = [x]x M, out = M [x]x, out = M^T.
PT_PREINT_INLINE void Mul33(V4* out, const V4* M, const V4* N) {
  for (int c = 0; c < 3; ++c) out[c] = M[0] * N[c][0] + M[1] * N[c][1] + M[2] * N[c][2];
}
PT_PREINT_INLINE void HatMul(V4* out, const V4& x, const V4* M) {
  const V4 xp = PT_V4_PERM(x, 1, 2, 0), xq = PT_V4_PERM(x, 2, 0, 1);
  for (int c = 0; c < 3; ++c) {
    CrossPre(out[c], xp, xq, PT_V4_PERM(M[c], 1, 2, 0), PT_V4_PERM(M[c], 2, 0, 1));
  }
}
PT_PREINT_INLINE void MulHat(V4* out, const V4* M, const V4& x) {
  out[0] = x[2] * M[1] - x[1] * M[2];
  out[1] = x[0] * M[2] - x[2] * M[0];
  out[2] = x[1] * M[0] - x[0] * M[1];
}
PT_PREINT_INLINE void Transpose33(V4* out, const V4* M) {
  for (int c = 0; c < 3; ++c) out[c] = V4{M[0][c], M[1][c], M[2][c], 0.0};
}
PT_PREINT_INLINE void Store33(double* out, const V4* M) {
  for (int c = 0; c < 3; ++c) Store4(out + 4 * c, M[c]);
}
// Block (I, J) of a column-major 9x9 from 3 columns.
PT_PREINT_INLINE void Put9(double* cov, int I, int J, const V4* M) {
  for (int c = 0; c < 3; ++c) {
    double* col = cov + 9 * (3 * J + c) + 3 * I;
    col[0] = M[c][0];
    col[1] = M[c][1];
    col[2] = M[c][2];
  }
}

// Index of the lower 3x3 block (I, J), I >= J, of the z covariance in KernelOut::P.
constexpr int kBlk[3][3] = {{0, -1, -1}, {1, 3, -1}, {2, 4, 5}};

// FlowCoefficientsFast with the small-angle series evaluated two polynomials
// at a time: lanes {f2, f3, f4, g2} and {g3, g4, -, -}, the same Horner
// scheme (degree 4; g's leading coefficient 0). c: 8 doubles.
PT_PREINT_INLINE void FlowCoefficientsPacked(double u, double* c) {
  if (!(u < 1e-3)) {
    FlowCoefficients(u, c);
    return;
  }
  // 1/k! (imu/inverse_factorials.h).
  constexpr double k2 = kInvFact[2], k3 = kInvFact[3], k4 = kInvFact[4], k5 = kInvFact[5],
                   k6 = kInvFact[6], k7 = kInvFact[7], k8 = kInvFact[8], k9 = kInvFact[9],
                   k10 = kInvFact[10], k11 = kInvFact[11], k12 = kInvFact[12];
  const V4 a4 = {k10, k11, k12, 0.0}, a3 = {-k8, -k9, -k10, 4 * k10},
           a2 = {k6, k7, k8, -3 * k8}, a1 = {-k4, -k5, -k6, 2 * k6}, a0 = {k2, k3, k4, -k4};
  const V4 b3 = {4 * k11, 4 * k12, 0.0, 0.0}, b2 = {-3 * k9, -3 * k10, 0.0, 0.0},
           b1 = {2 * k7, 2 * k8, 0.0, 0.0}, b0 = {-k5, -k6, 0.0, 0.0};
  const V4 f = (((a4 * u + a3) * u + a2) * u + a1) * u + a0;
  const V4 g = ((b3 * u + b2) * u + b1) * u + b0;
  Store4(c, f);
  Store4(c + 4, g);
}

// P block += C_I diag(var) C_J^T, sc[k] = var_k C_J[:, k] (4 doubles each):
// column c += sum_k C_I[k] sc[k][c].
PT_PREINT_INLINE void FoldBlock(V4* blk, const V4* CI, const double (*sc)[4]) {
  for (int c = 0; c < 3; ++c) blk[c] += CI[0] * sc[0][c] + CI[1] * sc[1][c] + CI[2] * sc[2][c];
}

// Fold a slot C (3 blocks phi, v, p for gyro; 2 blocks v, p for accel, each
// 3 columns = noise axes) with per-axis variances var into the lower blocks
// of the z covariance P (diagonal blocks in full) and into the bias
// Jacobian sum Z.
PT_PREINT_INLINE void FoldGyro(const V4* C, const V4& var, V4* P, V4* Z) {
  alignas(32) double sc[3][3][4];
  for (int b = 0; b < 3; ++b) {
    for (int k = 0; k < 3; ++k) Store4(sc[b][k], C[3 * b + k] * var[k]);
  }
  FoldBlock(P + 3 * kBlk[0][0], C, sc[0]);
  FoldBlock(P + 3 * kBlk[1][0], C + 3, sc[0]);
  FoldBlock(P + 3 * kBlk[2][0], C + 6, sc[0]);
  FoldBlock(P + 3 * kBlk[1][1], C + 3, sc[1]);
  FoldBlock(P + 3 * kBlk[2][1], C + 6, sc[1]);
  FoldBlock(P + 3 * kBlk[2][2], C + 6, sc[2]);
  for (int i = 0; i < 9; ++i) Z[i] += C[i];
}
PT_PREINT_INLINE void FoldAccel(const V4* C, const V4& var, V4* P, V4* Z) {
  alignas(32) double sc[2][3][4];
  for (int b = 0; b < 2; ++b) {
    for (int k = 0; k < 3; ++k) Store4(sc[b][k], C[3 * b + k] * var[k]);
  }
  FoldBlock(P + 3 * kBlk[1][1], C, sc[0]);
  FoldBlock(P + 3 * kBlk[2][1], C + 3, sc[0]);
  FoldBlock(P + 3 * kBlk[2][2], C + 3, sc[1]);
  for (int i = 0; i < 6; ++i) Z[i] += C[i];
}

// ~265 lines on purpose: the whole per-sample loop in one inlined body, so
// the compiler keeps the AVX2 registers of the running deltas and the
// covariance blocks live across the sample (split into calls, they spill);
// the steps are marked by their comments; the reference integrator
// (imu/preintegration.cc) computes the same and the tests compare the two.
template <bool Cov>
PT_PREINT_INLINE void TwoClockKernelBody(const KernelArgs& in, KernelOut* out) {
  const V4 zero = {0.0, 0.0, 0.0, 0.0};
  V4 R[3] = {{1.0, 0.0, 0.0, 0.0}, {0.0, 1.0, 0.0, 0.0}, {0.0, 0.0, 1.0, 0.0}};
  V4 dv = zero, dp = zero;
  double T = 0.0;
  V4 Zg[9], Za[6], P[18];
  V4 gL[9], gR[9], aL[6], aR[6];
  for (int i = 0; i < 9; ++i) Zg[i] = gL[i] = gR[i] = zero;
  for (int i = 0; i < 6; ++i) Za[i] = aL[i] = aR[i] = zero;
  for (int i = 0; i < 18; ++i) P[i] = zero;
  V4 bias_a, bias_g, sig2_a, sig2_g;
  Load4(bias_a, in.bias_a);
  Load4(bias_g, in.bias_g);
  Load4(sig2_a, in.var_a);
  Load4(sig2_g, in.var_g);
  const KernelStream& A = in.accel;
  const KernelStream& G = in.gyro;
  int ia = 0, ig = 0, steps = 0;
  V4 var_aL = zero, var_aR = zero, var_gL = zero, var_gR = zero;
  int64_t tau = in.t0;
  const int64_t t1 = in.t1;
  if (Cov && tau < t1) {
    var_aL = sig2_a * A.inv_h[0];
    var_aR = sig2_a * A.inv_h[1];
    var_gL = sig2_g * G.inv_h[0];
    var_gR = sig2_g * G.inv_h[1];
  }
  // Brackets: bounds, 1 / length (ns), left value (bias-corrected), difference.
  int64_t a_lo = 0, a_hi = 0, g_lo = 0, g_hi = 0;
  double a_inv = 0.0, g_inv = 0.0;
  V4 a_l = zero, a_d = zero, g_l = zero, g_d = zero;
  auto load_accel = [&]() {
    a_lo = A.t[ia];
    a_hi = A.t[ia + 1];
    a_inv = 1.0 / double(a_hi - a_lo);
    V4 v0, v1;
    Load4(v0, A.v + 4 * ia);
    Load4(v1, A.v + 4 * ia + 4);
    a_l = v0 - bias_a;
    a_d = v1 - v0;
  };
  auto load_gyro = [&]() {
    g_lo = G.t[ig];
    g_hi = G.t[ig + 1];
    g_inv = 1.0 / double(g_hi - g_lo);
    V4 v0, v1;
    Load4(v0, G.v + 4 * ig);
    Load4(v1, G.v + 4 * ig + 4);
    g_l = v0 - bias_g;
    g_d = v1 - v0;
  };
  if (tau < t1) {
    load_accel();
    load_gyro();
  }
  while (tau < t1) {
    const int64_t end = std::min(std::min(a_hi, g_hi), t1);
    // Weights of the right samples at the midpoint of the step [tau, end].
    const double wa = 0.5 * double((tau - a_lo) + (end - a_lo)) * a_inv;
    const double wg = 0.5 * double((tau - g_lo) + (end - g_lo)) * g_inv;
    const V4 a = a_l + wa * a_d;
    const V4 w = g_l + wg * g_d;
    const double dt = NsToSeconds(end - tau);
    const double dt2 = dt * dt, dt3 = dt2 * dt;
    const V4 phi = w * dt;
    const double p[3] = {phi[0], phi[1], phi[2]};
    const double av[3] = {a[0], a[1], a[2]};
    const double u = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
    alignas(32) double c[8];
    FlowCoefficientsPacked(u, c);
    // Local vectors: x = phi x a, y = phi x (phi x a), pa = phi.a.
    const double x[3] = {p[1] * av[2] - p[2] * av[1], p[2] * av[0] - p[0] * av[2],
                         p[0] * av[1] - p[1] * av[0]};
    const double y[3] = {p[1] * x[2] - p[2] * x[1], p[2] * x[0] - p[0] * x[2],
                         p[0] * x[1] - p[1] * x[0]};
    const double pa = p[0] * av[0] + p[1] * av[1] + p[2] * av[2];
    // Products with R (start of step) shared by the columns.
    const V4 q = p[0] * R[0] + p[1] * R[1] + p[2] * R[2];
    const V4 Ra = av[0] * R[0] + av[1] * R[1] + av[2] * R[2];
    const V4 Rx = x[0] * R[0] + x[1] * R[1] + x[2] * R[2];
    const V4 Ry = y[0] * R[0] + y[1] * R[1] + y[2] * R[2];
    // Increments: dv_inc = dt R Gamma1 a, dp_inc = dt^2 R Gamma2 a.
    const V4 dv_inc = dt * (Ra + c[0] * Rx + c[1] * Ry);
    const V4 dp_inc = dt2 * (0.5 * Ra + c[1] * Rx + c[2] * Ry);
    dp += dv * dt + dp_inc;
    dv += dv_inc;
    T += dt;
    // Bv = -dt^2 R D1, Bp = -dt^3 R D2: column j =
    // s [phi_j R v + fb (a_j q + pa R_j) - fa RA_j], R v = 2 s (ga' Rx + gb Ry - fb Ra).
    const double s1 = -dt2, s2 = -dt3;
    const V4 Rv1 = (2.0 * s1 * c[3]) * Rx + (2.0 * s1 * c[4]) * Ry - (2.0 * s1 * c[1]) * Ra;
    const V4 Rv2 = (2.0 * s2 * c[4]) * Rx + (2.0 * s2 * c[5]) * Ry - (2.0 * s2 * c[2]) * Ra;
    const double fb1 = s1 * c[1], fa1 = s1 * c[0], fb2 = s2 * c[2], fa2 = s2 * c[1];
    // Bphi = -dt R Gamma1, A2 = -dt^2 R Gamma2, E (R' = R E).
    const double b_al = -dt * (1.0 - c[1] * u), b_be = -dt * c[0], b_ga = -dt * c[1];
    const double m_al = -dt2 * (0.5 - c[2] * u), m_be = -dt2 * c[1], m_ga = -dt2 * c[2];
    const double e_al = 1.0 - c[0] * u, e_be = 1.0 - u * c[1], e_ga = c[0];
    // z-space inputs with the increments after the step; dpv = dp - T dv,
    // permuted lane-wise.
    const V4 dv_p = PT_V4_PERM(dv, 1, 2, 0), dv_q = PT_V4_PERM(dv, 2, 0, 1);
    const V4 dpv_p = PT_V4_PERM(dp, 1, 2, 0) - T * dv_p;
    const V4 dpv_q = PT_V4_PERM(dp, 2, 0, 1) - T * dv_q;
    // Column by column (noise axis j): the local blocks, the z inputs
    // G_g = [Bphi; Bv + [Dv]x Bphi; Bp - T Bv + [Dpv]x Bphi], G_a = [Bphi; A2 - T Bphi],
    // and their share to the live samples (C += weight G; in z no propagation
    // is needed).
    V4 Rn[3];
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      // Columns j of R [phi]x, R [a]x, R S: R [x]x e_j = x_j2 R_j1 - x_j1 R_j2.
      const V4 RK = p[j2] * R[j1] - p[j1] * R[j2];
      const V4 RA = av[j2] * R[j1] - av[j1] * R[j2];
      const V4 pq = p[j] * q;
      const V4 Bphi = b_al * R[j] + b_be * RK + b_ga * pq;
      const V4 A2 = m_al * R[j] + m_be * RK + m_ga * pq;
      Rn[j] = e_al * R[j] + e_be * RK + e_ga * pq;
      const V4 Y = av[j] * q + pa * R[j];  // R (phi a^T + (phi.a) I), column j
      const V4 Bv = p[j] * Rv1 + fb1 * Y - fa1 * RA;
      const V4 Bp = p[j] * Rv2 + fb2 * Y - fa2 * RA;
      const V4 mp = PT_V4_PERM(Bphi, 1, 2, 0), mq = PT_V4_PERM(Bphi, 2, 0, 1);
      V4 hv, hp;
      CrossPre(hv, dv_p, dv_q, mp, mq);
      CrossPre(hp, dpv_p, dpv_q, mp, mq);
      const V4 Gg[3] = {Bphi, Bv + hv, Bp - T * Bv + hp};
      const V4 Ga[2] = {Bphi, A2 - T * Bphi};
      if (Cov) {
        for (int b = 0; b < 3; ++b) {
          const V4 wG = wg * Gg[b];
          gL[3 * b + j] += Gg[b] - wG;
          gR[3 * b + j] += wG;
        }
        for (int b = 0; b < 2; ++b) {
          const V4 wA = wa * Ga[b];
          aL[3 * b + j] += Ga[b] - wA;
          aR[3 * b + j] += wA;
        }
      } else {
        for (int b = 0; b < 3; ++b) Zg[3 * b + j] += Gg[b];
        for (int b = 0; b < 2; ++b) Za[3 * b + j] += Ga[b];
      }
    }
    R[0] = Rn[0];
    R[1] = Rn[1];
    R[2] = Rn[2];
    ++steps;
    tau = end;
    if (tau >= t1) break;
    if (tau == a_hi) {
      ++ia;
      if (Cov) {
        FoldAccel(aL, var_aL, P, Za);
        for (int i = 0; i < 6; ++i) {
          aL[i] = aR[i];
          aR[i] = zero;
        }
        var_aL = var_aR;
        var_aR = sig2_a * A.inv_h[ia + 1];
      }
      load_accel();
    }
    if (tau == g_hi) {
      ++ig;
      if (Cov) {
        FoldGyro(gL, var_gL, P, Zg);
        for (int i = 0; i < 9; ++i) {
          gL[i] = gR[i];
          gR[i] = zero;
        }
        var_gL = var_gR;
        var_gR = sig2_g * G.inv_h[ig + 1];
      }
      load_gyro();
    }
  }
  if (Cov) {
    // The bracket's samples.
    FoldGyro(gL, var_gL, P, Zg);
    FoldGyro(gR, var_gR, P, Zg);
    FoldAccel(aL, var_aL, P, Za);
    FoldAccel(aR, var_aR, P, Za);
  }
  // Map z to x = [theta, v, p] (as ImuPreintegrator::GetInto): with
  // M = [[Rt, 0, 0], [-Kv, I, 0], [-Kp, T I, I]] (Kv = [dv]x, Kp = [dp]x),
  // J = M Z and cov = M Pz M^T block by block.
  V4 Rt[3];
  Transpose33(Rt, R);
  {
    V4 X[3], H[3];
    Mul33(X, Rt, Zg);
    Store33(out->J[0], X);  // dR_dbg
    Store33(out->J[1], Za);  // dv_dba
    HatMul(H, dv, Zg);
    for (int c = 0; c < 3; ++c) X[c] = Zg[3 + c] - H[c];
    Store33(out->J[2], X);  // dv_dbg
    for (int c = 0; c < 3; ++c) X[c] = Za[3 + c] + T * Za[c];
    Store33(out->J[3], X);  // dp_dba
    HatMul(H, dp, Zg);
    for (int c = 0; c < 3; ++c) X[c] = Zg[6 + c] + T * Zg[3 + c] - H[c];
    Store33(out->J[4], X);  // dp_dbg
  }
  if (Cov) {
    // Position noise injected per step has G = [0; 0; I] in z: iv * sum dt.
    for (int c = 0; c < 3; ++c) P[3 * kBlk[2][2] + c][c] += in.integration_variance * T;
    const V4* P00 = P + 3 * kBlk[0][0];
    const V4* P10 = P + 3 * kBlk[1][0];
    const V4* P20 = P + 3 * kBlk[2][0];
    const V4* P11 = P + 3 * kBlk[1][1];
    const V4* P21 = P + 3 * kBlk[2][1];
    const V4* P22 = P + 3 * kBlk[2][2];
    V4 P01[3], P02[3], P12[3];
    Transpose33(P01, P10);
    Transpose33(P02, P20);
    Transpose33(P12, P21);
    //   W = M Pz:  W00 = Rt P00, W10 = P10 - Kv P00, W11 = P11 - Kv P01,
    //              W20 = P20 + T P10 - Kp P00, W21 = P21 + T P11 - Kp P01,
    //              W22 = P22 + T P12 - Kp P02;
    //   cov = W M^T: c00 = W00 dR, c10 = W10 dR, c20 = W20 dR,
    //              c11 = W11 + W10 Kv, c21 = W21 + W20 Kv, c22 = W22 + T W21 + W20 Kp.
    V4 W00[3], W10[3], W11[3], W20[3], W21[3], W22[3], H[3];
    Mul33(W00, Rt, P00);
    HatMul(H, dv, P00);
    for (int c = 0; c < 3; ++c) W10[c] = P10[c] - H[c];
    HatMul(H, dv, P01);
    for (int c = 0; c < 3; ++c) W11[c] = P11[c] - H[c];
    HatMul(H, dp, P00);
    for (int c = 0; c < 3; ++c) W20[c] = P20[c] + T * P10[c] - H[c];
    HatMul(H, dp, P01);
    for (int c = 0; c < 3; ++c) W21[c] = P21[c] + T * P11[c] - H[c];
    HatMul(H, dp, P02);
    for (int c = 0; c < 3; ++c) W22[c] = P22[c] + T * P12[c] - H[c];
    V4 C00[3], C10[3], C20[3], C11[3], C21[3], C22[3], Tr[3];
    Mul33(C00, W00, R);
    Mul33(C10, W10, R);
    Mul33(C20, W20, R);
    MulHat(H, W10, dv);
    for (int c = 0; c < 3; ++c) C11[c] = W11[c] + H[c];
    MulHat(H, W20, dv);
    for (int c = 0; c < 3; ++c) C21[c] = W21[c] + H[c];
    MulHat(H, W20, dp);
    for (int c = 0; c < 3; ++c) C22[c] = W22[c] + T * W21[c] + H[c];
    // Lower blocks, their mirror, and the diagonal blocks made exactly symmetric.
    double* cov = out->cov;
    Put9(cov, 1, 0, C10);
    Put9(cov, 2, 0, C20);
    Put9(cov, 2, 1, C21);
    Transpose33(Tr, C10);
    Put9(cov, 0, 1, Tr);
    Transpose33(Tr, C20);
    Put9(cov, 0, 2, Tr);
    Transpose33(Tr, C21);
    Put9(cov, 1, 2, Tr);
    V4* diag[3] = {C00, C11, C22};
    for (int b = 0; b < 3; ++b) {
      Transpose33(Tr, diag[b]);
      for (int c = 0; c < 3; ++c) Tr[c] = 0.5 * (diag[b][c] + Tr[c]);
      Put9(cov, b, b, Tr);
    }
  }
  Store33(out->R, R);
  Store4(out->dv, dv);
  Store4(out->dp, dp);
  out->T = T;
  out->steps = steps;
  out->ia = ia;
  out->ig = ig;
}

template <bool Cov>
void TwoClockKernelPortable(const KernelArgs& in, KernelOut* out) {
  TwoClockKernelBody<Cov>(in, out);
}
#if defined(__x86_64__) || defined(__i386__)
#define PT_PREINT_HAVE_AVX2_KERNEL 1
template <bool Cov>
__attribute__((target("avx2,fma"))) void TwoClockKernelAvx2(const KernelArgs& in, KernelOut* out) {
  TwoClockKernelBody<Cov>(in, out);
}
#endif

// Kernel selection: 0 = by CPU, 1 = portable (test hook).
std::atomic<int> g_kernel_choice{0};

bool CpuHasAvx2() {
#if defined(PT_PREINT_HAVE_AVX2_KERNEL)
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") != 0 && __builtin_cpu_supports("fma") != 0;
  }();
  return has;
#else
  return false;
#endif
}

}  // namespace

void ForcePortablePreintegrationKernel(bool force) { g_kernel_choice = force ? 1 : 0; }
bool PreintegrationAvx2KernelAvailable() { return CpuHasAvx2(); }

void RunTwoClockKernel(const KernelArgs& args, bool compute_covariance, KernelOut* k) {
#if defined(PT_PREINT_HAVE_AVX2_KERNEL)
  const bool avx2 = g_kernel_choice.load(std::memory_order_relaxed) == 0 && CpuHasAvx2();
  if (avx2) {
    if (compute_covariance) {
      TwoClockKernelAvx2<true>(args, k);
    } else {
      TwoClockKernelAvx2<false>(args, k);
    }
    return;
  }
#endif
  if (compute_covariance) {
    TwoClockKernelPortable<true>(args, k);
  } else {
    TwoClockKernelPortable<false>(args, k);
  }
}

}  // namespace internal
}  // namespace pt
