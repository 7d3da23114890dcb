#!/usr/bin/env bash
# fuzz/run_one.sh HARNESS CORPUS SCRATCH SECONDS
# Replays every file of CORPUS (the repository's seeds and regressions, read
# only) once, then fuzzes for SECONDS with new inputs written to SCRATCH/new
# and any crash to SCRATCH/ (never into CORPUS). Exit non-zero on any crash,
# leak, sanitizer report or timeout.
set -euo pipefail
harness=$1 corpus=$2 scratch=$3 seconds=$4
mkdir -p "$scratch/new"
cd "$scratch"
# 1. Replay: each corpus file once (libFuzzer runs the files given as arguments).
"$harness" -runs=0 -rss_limit_mb=2048 -timeout=10 "$corpus"
# 2. A short fuzzing run, seeded from the corpus (new units go to SCRATCH/new).
if [ "$seconds" -gt 0 ]; then
  "$harness" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \
    -artifact_prefix="$scratch/" "$scratch/new" "$corpus"
fi
