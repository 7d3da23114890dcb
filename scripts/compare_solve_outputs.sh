#!/bin/bash
# Before/after check of a refactor that must not change what `pupiltrack
# solve` writes (issue 14): runs the same solves with two builds of
# pupiltrack and compares their outputs byte for byte.
#
#   scripts/compare_solve_outputs.sh BEFORE_BIN AFTER_BIN WORKDIR [IMAGE_SHOT]
#
# BEFORE_BIN, AFTER_BIN: two pupiltrack executables (e.g. a copy of main's
# build/pupiltrack and the branch's). WORKDIR: scratch folder (created; the
# shots are generated there once, with BEFORE_BIN's synth, --ideal-take where
# it knows it, and reused). IMAGE_SHOT (optional): a shot folder with images/
# and no tracks.csv, solved in two passes (track, solve, second pass,
# re-solve), e.g. build/test_scratch/tracker_pipeline_handheld72 without its
# tracks files.
#
# Per shot, with and without --no-imu, --threads 1 (deterministic): every
# file of the output folder (camera.csv, points.csv, nuke.chan, tracks.csv,
# tracks_second_pass.csv, first_pass/...) must be identical, report.json
# apart from "timings" and "shot" (the folder name), opentrackio.jsonl apart
# from the folder name in its notes, report.html apart from the folder name
# and its timing rows, and stdout and the exit
# code the same (output folder names substituted). stderr differences are
# listed in parentheses (its timings vary). Exit code: 0 when every run is
# identical, 1 otherwise.
set -u
if [ $# -lt 3 ]; then
  sed -n '2,24p' "$0"
  exit 1
fi
BEFORE=$(realpath "$1"); AFTER=$(realpath "$2"); W=$3; IMG=${4:-}
mkdir -p "$W" && cd "$W" || exit 1
SHOTS="handheld dolly nodal_pan focus_pull low_texture"
IDEAL=""
"$BEFORE" synth --help 2>&1 | grep -q -- --ideal-take && IDEAL=--ideal-take
for s in $SHOTS; do
  [ -f "shot_$s/truth/params.json" ] || "$BEFORE" synth --scenario "$s" $IDEAL -o "shot_$s" > "synth_$s.log" 2>&1 \
    || { echo "synth $s failed (synth_$s.log)"; exit 1; }
done
runs=()
for tag in before after; do
  bin=$BEFORE; [ $tag = after ] && bin=$AFTER
  for s in $SHOTS; do
    for mode in imu noimu; do
      flag=""; [ $mode = noimu ] && flag=--no-imu
      n=${s}_$mode; rm -rf "${tag}_$n"
      "$bin" solve "shot_$s" -o "${tag}_$n" $flag --threads 1 -q > "${tag}_$n.out" 2> "${tag}_$n.err"
      echo $? > "${tag}_$n.rc"
      [ $tag = before ] && runs+=("$n")
    done
  done
  if [ -n "$IMG" ]; then
    rm -rf "${tag}_images"
    "$bin" solve "$IMG" -o "${tag}_images" --threads 1 > "${tag}_images.out" 2> "${tag}_images.err"
    echo $? > "${tag}_images.rc"
    [ $tag = before ] && runs+=(images)
  fi
done
status=0
for n in "${runs[@]}"; do
  b=before_$n; a=after_$n; ok=1
  if [ "$(cd $b && find . -type f | sort)" != "$(cd $a && find . -type f | sort)" ]; then
    echo "  $n: the output folders hold different files"; ok=0
  fi
  for f in $(cd $b && find . -type f | sort); do
    [ -f "$a/$f" ] || continue
    case $f in
      *report.json)
        python3 - "$b/$f" "$a/$f" <<'PY' || { echo "  $n: $f differs (timings aside)"; ok=0; }
import json, sys
a, b = [json.load(open(p)) for p in sys.argv[1:3]]
for j in (a, b):
    j.pop('timings', None); j.pop('shot', None)
sys.exit(0 if a == b else 1)
PY
        ;;
      *opentrackio.jsonl)  # its notes name the output folder
        diff -q <(sed "s/before_/X_/g" "$b/$f") <(sed "s/after_/X_/g" "$a/$f") > /dev/null \
          || { echo "  $n: $f differs (folder names aside)"; ok=0; } ;;
      *report.html)  # the folder names and the timing rows aside
        diff -q <(sed "s/before_/X_/g" "$b/$f" | grep -v 'timings\|data-stage') \
                <(sed "s/after_/X_/g" "$a/$f" | grep -v 'timings\|data-stage') > /dev/null \
          || { echo "  $n: $f differs (folder names and timings aside)"; ok=0; } ;;
      *) cmp -s "$b/$f" "$a/$f" || { echo "  $n: $f differs"; ok=0; } ;;
    esac
  done
  cmp -s $b.rc $a.rc || { echo "  $n: exit code $(cat $b.rc) -> $(cat $a.rc)"; ok=0; }
  diff -q <(sed "s/before_/X_/g" $b.out) <(sed "s/after_/X_/g" $a.out) > /dev/null \
    || { echo "  $n: stdout differs"; ok=0; }
  diff -q <(sed "s/before_/X_/g" $b.err | grep -v ' s)\|s wall\|seconds') \
          <(sed "s/after_/X_/g" $a.err | grep -v ' s)\|s wall\|seconds') > /dev/null \
    || echo "  ($n: stderr differs)"
  if [ $ok = 1 ]; then echo "$n: identical (exit $(cat $a.rc))"; else status=1; fi
done
exit $status
