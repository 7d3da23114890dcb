#!/usr/bin/env python3
"""The time offset between a real EuRoC recording's gyro and its ground truth.

Usage: scripts/euroc_time_offset_check.py [DIR] [START_S END_S]
DIR holds imu0/data.csv and gt0/data.csv (default: the shared V1_02 excerpt).
Pure Python (no numpy), a few seconds.

For each pair of consecutive ground-truth rows (i, i+1), the truth's relative
rotation R_i^T R_{i+1} is compared with the gyro (minus the truth's own gyro
bias) integrated over [t_i + d, t_{i+1} + d] (linear interpolation between
samples, a rotation-vector step per sample interval); the offset d that
minimises the summed squared angle between the two is the gyro's clock minus
the truth's. Only pairs that turn by more than 0.5 deg count (at rest the
offset is not observable). A replay shot's true td is the generator's, built
on the truth's clock: a solve that estimates the time from the real gyro
lands d away from it (docs/solver.md "Real recording: what limits the
replay").
"""
import bisect
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from euroc_common import DEFAULT, load  # noqa: E402


def qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def qconj(q):
    return (q[0], -q[1], -q[2], -q[3])


def qexp(v):
    th = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
    if th < 1e-12:
        return (1.0, v[0] / 2, v[1] / 2, v[2] / 2)
    s = math.sin(th / 2) / th
    return (math.cos(th / 2), v[0] * s, v[1] * s, v[2] * s)


def qangle(q):
    # Robust to unnormalised input (the truth's quaternions are rounded).
    return 2 * math.atan2(math.sqrt(q[1] ** 2 + q[2] ** 2 + q[3] ** 2), abs(q[0]))


def gyro_at(t, w, ts):
    k = bisect.bisect_right(ts, t) - 1
    k = max(0, min(k, len(ts) - 2))
    u = (t - ts[k]) / (ts[k + 1] - ts[k])
    return [(1 - u) * w[k][i] + u * w[k + 1][i] for i in range(3)]


def integrate(t0, t1, w, ts):
    # Knots: t0, the samples inside, t1; midpoint rule on each piece.
    knots = [t0] + ts[bisect.bisect_right(ts, t0):bisect.bisect_left(ts, t1)] + [t1]
    q = (1.0, 0.0, 0.0, 0.0)
    for a, b in zip(knots, knots[1:]):
        m = gyro_at(0.5 * (a + b), w, ts)
        q = qmul(q, qexp([m[i] * (b - a) for i in range(3)]))
    return q


def main():
    args = sys.argv[1:]
    d = DEFAULT
    if args and not args[0].replace(".", "").replace("-", "").isdigit():
        d = args.pop(0)
    imu = load(os.path.join(d, "imu0", "data.csv"))
    gt = load(os.path.join(d, "gt0", "data.csv"))
    t_ref = gt[0][0]
    start = float(args[0]) if len(args) >= 2 else -1e9
    end = float(args[1]) if len(args) >= 2 else 1e9
    ts = [(r[0] - t_ref) * 1e-9 for r in imu]
    bias = gt[0][11:14]
    w = [[r[1 + i] - bias[i] for i in range(3)] for r in imu]
    pairs = []
    for a, b in zip(gt, gt[1:]):
        ta, tb = (a[0] - t_ref) * 1e-9, (b[0] - t_ref) * 1e-9
        if ta < start or tb > end or ta < ts[0] + 0.01 or tb > ts[-1] - 0.01:
            continue
        qa, qb = tuple(a[4:8]), tuple(b[4:8])
        rel = qmul(qconj(qa), qb)
        if qangle(rel) < math.radians(0.5):
            continue
        pairs.append((ta, tb, rel))

    def cost(off):
        c = 0.0
        for ta, tb, rel in pairs:
            q = integrate(ta + off, tb + off, w, ts)
            c += qangle(qmul(qconj(rel), q)) ** 2
        return c

    best = None
    for i in range(-40, 41):
        off = i * 1e-4
        c = cost(off)
        if best is None or c < best[1]:
            best = (off, c)
    # Parabola through the best and its neighbours.
    o, c0 = best
    cm, cp = cost(o - 1e-4), cost(o + 1e-4)
    den = cm - 2 * c0 + cp
    ref = o + (0.5 * (cm - cp) / den * 1e-4 if den > 0 else 0.0)
    rms = math.sqrt(cost(ref) / len(pairs))
    rms0 = math.sqrt(cost(0.0) / len(pairs))
    print(f"{len(pairs)} ground-truth intervals turning > 0.5 deg")
    print(f"gyro clock minus truth clock: {ref * 1e3:+.3f} ms")
    print(f"RMS angle per 25 ms interval: {math.degrees(rms):.4f} deg at that offset, "
          f"{math.degrees(rms0):.4f} deg at 0")


if __name__ == "__main__":
    main()
