#!/usr/bin/env bash
# scripts/init_curve.sh [PUPILTRACK]: docs/solver.md "The init's growth with the shot's length".
# Writes its shots under $TMPDIR (default /tmp), pupiltrack_init_curve_N[_out]: rm -rf of those only.
# focus_pull (ideal take, seed 1) at 24/48/96/192 frames: the init's time and share.
B=${1:-$(dirname "$0")/../build/pupiltrack}
for n in 24 48 96 192; do
  S=${TMPDIR:-/tmp}/pupiltrack_init_curve_$n; O=${TMPDIR:-/tmp}/pupiltrack_init_curve_${n}_out
  rm -rf $S $O
  $B synth --scenario focus_pull --ideal-take --frames $n -o $S -q
  $B solve $S -o $O --no-export -q > /dev/null 2>&1
  python3 - "$S" "$O" "$n" <<'PY'
import json, sys, csv
S, O, n = sys.argv[1], sys.argv[2], sys.argv[3]
r = json.load(open(O + "/report.json"))
t = r["timings"]
nobs = sum(1 for _ in open(S + "/tracks.csv")) - 1
print("%s frames, %d observations: init %.2f s of %.2f s (%.0f %%), init us/obs %.1f, BA %.2f, outliers+noise+cov %.2f" % (
    n, nobs, t["init_s"], t["total_s"], 100 * t["init_s"] / t["total_s"], 1e6 * t["init_s"] / nobs,
    t["bundle_adjustment_s"], t["outliers_and_resolve_s"]))
PY
done
