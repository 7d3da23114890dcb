#!/usr/bin/env python3
"""How well a real EuRoC recording's accelerometer agrees with its ground truth.

Usage: scripts/euroc_gravity_check.py [DIR] [START_S END_S [WINDOW_S]]
DIR holds imu0/data.csv and gt0/data.csv (default: the shared V1_02 excerpt).
Times are seconds after the first ground-truth row (default: all), windows
1 s. Pure Python (no numpy), a few seconds.

Over windows [t_a, t_b] of the IMU samples, the ground truth's velocity change
is compared with the integrated specific force:
    v_b - v_a = kappa * sum R_k a_k dt - sum R_k (kappa b_a) dt + g_W T
(R_k the truth's rotation at sample k, a_k the measured acceleration). Fits:
  1. b_a = the truth's own biases, kappa = 1: g_W from the mean (the gravity
     the recording's accelerometer puts in the truth's frame);
  2. b_a and g_W free, kappa = 1;
  3. kappa, b_a and g_W free;
  4. kappa and b_a free, |g_W| pinned to 9.80665 along fit 3's direction.
Prints |g_W|, its tilt from the truth's -z, the biases, kappa and the RMS of the
velocity residual per window (docs/solver.md "Real recording: what limits the
replay").
"""
import bisect
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from euroc_common import DEFAULT, load  # noqa: E402


def rotate(q, v):
    w, x, y, z = q
    r = [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
         [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
         [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
    return [sum(r[i][j] * v[j] for j in range(3)) for i in range(3)]


def solve(rows, rhs):
    """Least squares by the normal equations (small n)."""
    n = len(rows[0])
    m = [[sum(r[a] * r[b] for r in rows) for b in range(n)] +
         [sum(r[a] * y for r, y in zip(rows, rhs))] for a in range(n)]
    for c in range(n):
        p = max(range(c, n), key=lambda i: abs(m[i][c]))
        m[c], m[p] = m[p], m[c]
        for i in range(n):
            if i != c:
                f = m[i][c] / m[c][c]
                m[i] = [x - f * y for x, y in zip(m[i], m[c])]
    x = [m[k][n] / m[k][k] for k in range(n)]
    res = [sum(r[a] * x[a] for a in range(n)) - y for r, y in zip(rows, rhs)]
    return x, math.sqrt(sum(e * e for e in res) / len(res))


def tilt_deg(g):
    n = math.sqrt(sum(v * v for v in g))
    return n, math.degrees(math.acos(-g[2] / n))


def main():
    args = sys.argv[1:]
    d = args.pop(0) if args and not args[0].replace(".", "").isdigit() else DEFAULT
    t0 = float(args[0]) if len(args) > 0 else 0.0
    t1 = float(args[1]) if len(args) > 1 else 1e9
    win = float(args[2]) if len(args) > 2 else 1.0
    gt = load(os.path.join(d, "gt0", "data.csv"))
    imu = load(os.path.join(d, "imu0", "data.csv"))
    tg = [r[0] * 1e-9 for r in gt]

    def truth(t):
        i = bisect.bisect_right(tg, t) - 1
        f = (t - tg[i]) / (tg[i + 1] - tg[i])
        a, b = gt[i], gt[i + 1]
        qa, qb = a[4:8], b[4:8]
        if sum(x * y for x, y in zip(qa, qb)) < 0:
            qb = [-x for x in qb]
        q = [(1 - f) * x + f * y for x, y in zip(qa, qb)]
        n = math.sqrt(sum(x * x for x in q))
        lerp = lambda k: [(1 - f) * a[k + j] + f * b[k + j] for j in range(3)]
        return [x / n for x in q], lerp(8), lerp(14)

    samples = [r for r in imu if tg[0] < r[0] * 1e-9 < tg[-1] and
               t0 <= r[0] * 1e-9 - tg[0] <= t1]
    dt = (samples[-1][0] - samples[0][0]) * 1e-9 / (len(samples) - 1)
    # Per window: SA = sum R a dt, SK[l][k] = sum R[l][k] a_k dt, SR = sum R dt,
    # SB = sum R b_truth dt, T, dv.
    wins = []
    i = 0
    while i < len(samples):
        ts = samples[i][0] * 1e-9
        sa, sb = [0.0] * 3, [0.0] * 3
        sr = [[0.0] * 3 for _ in range(3)]
        j = i
        while j < len(samples) and samples[j][0] * 1e-9 - ts < win:
            q, _, ba = truth(samples[j][0] * 1e-9)
            a = samples[j][4:7]
            ra, rb = rotate(q, a), rotate(q, ba)
            for k in range(3):
                sa[k] += ra[k] * dt
                sb[k] += rb[k] * dt
                col = rotate(q, [1.0 if c == k else 0.0 for c in range(3)])
                for l in range(3):
                    sr[l][k] += col[l] * dt
            j += 1
        if j >= len(samples):
            break
        _, va, _ = truth(ts)
        te = samples[j][0] * 1e-9
        _, vb, _ = truth(te)
        wins.append((sa, sb, sr, te - ts, [vb[k] - va[k] for k in range(3)]))
        i = j
    total_t = sum(w[3] for w in wins)
    # 1. truth biases: g = (sum dv - sum (SA - SB)) / T
    g1 = [(sum(w[4][k] for w in wins) - sum(w[0][k] - w[1][k] for w in wins)) / total_t
          for k in range(3)]
    n1, t1d = tilt_deg(g1)
    print("windows %d of %.2f s, %.1f s in all" % (len(wins), win, total_t))
    print("1. truth's biases:      |g| %.4f, tilt %.4f deg, g_W %s" %
          (n1, t1d, [round(v, 4) for v in g1]))
    rows2, rhs2, rows3, rhs3 = [], [], [], []
    for sa, _, sr, T, dv in wins:
        for l in range(3):
            e = [T if l == k else 0.0 for k in range(3)]
            rows2.append([-sr[l][0], -sr[l][1], -sr[l][2]] + e)
            rhs2.append(dv[l] - sa[l])
            rows3.append([sa[l], -sr[l][0], -sr[l][1], -sr[l][2]] + e)
            rhs3.append(dv[l])
    x2, rms2 = solve(rows2, rhs2)
    n2, t2d = tilt_deg(x2[3:])
    print("2. b_a, g free:         |g| %.4f, tilt %.4f deg, b_a %s, rms dv %.4f m/s" %
          (n2, t2d, [round(v, 4) for v in x2[:3]], rms2))
    x3, rms3 = solve(rows3, rhs3)
    n3, t3d = tilt_deg(x3[4:])
    print("3. kappa, b_a, g free:  |g| %.4f, tilt %.4f deg, kappa %.5f, b_a %s, rms dv %.4f m/s" %
          (n3, t3d, x3[0], [round(v / x3[0], 4) for v in x3[1:4]], rms3))
    gp = [9.80665 * v / n3 for v in x3[4:]]
    rows4 = [r[:4] for r in rows3]
    rhs4 = [y - sum(r[4 + k] * gp[k] for k in range(3)) for r, y in zip(rows3, rhs3)]
    x4, rms4 = solve(rows4, rhs4)
    print("4. |g| pinned 9.80665:  kappa %.5f, b_a %s, rms dv %.4f m/s" %
          (x4[0], [round(v / x4[0], 4) for v in x4[1:4]], rms4))


if __name__ == "__main__":
    main()
