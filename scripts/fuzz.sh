#!/usr/bin/env bash
# scripts/fuzz.sh [SECONDS] [--merge] [READER...]
#
# Builds the libFuzzer harnesses of fuzz/ with clang in build-fuzz/
# (-DPUPILTRACK_FUZZ=ON: every library instrumented, AddressSanitizer and
# UndefinedBehaviorSanitizer on) and runs each for SECONDS (default 60), one
# after another, seeded from fuzz/corpus/<reader>/. New inputs go to
# build-fuzz/fuzz_scratch/<reader>/new, crashes to build-fuzz/fuzz_scratch/<reader>/.
# --merge: afterwards, merge the new inputs that add coverage into
# fuzz/corpus/<reader>/ (libFuzzer -merge=1, inputs of at most 4 KB).
# READER...: only these (kdi k61 lens_distortion lens_shading shot_json
# frames_csv tracks_csv camera_csv imu_csv image); default all.
#
# Prints one line per harness: executions, exec/s, coverage (edges), features,
# corpus size, crashes; exit 1 if any harness crashed. The full libFuzzer
# output is in build-fuzz/fuzz_logs/<reader>.log.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=60
merge=0
readers=()
for a in "$@"; do
  case "$a" in
    --merge) merge=1 ;;
    [0-9]*) seconds=$a ;;
    *) readers+=("$a") ;;
  esac
done
[ ${#readers[@]} -gt 0 ] || readers=(kdi k61 lens_distortion lens_shading shot_json frames_csv
                                     tracks_csv camera_csv imu_csv image)
CXX=${CXX_FUZZ:-clang++}
command -v "$CXX" >/dev/null || { echo "fuzz.sh: $CXX not found (clang is needed)" >&2; exit 2; }
B=build-fuzz
if [ ! -f $B/CMakeCache.txt ]; then
  cmake -S . -B $B -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$CXX" \
        -DPUPILTRACK_FUZZ=ON >/dev/null
fi
targets=()
for r in "${readers[@]}"; do targets+=("fuzz_$r"); done
cmake --build $B -j"${JOBS:-2}" --target "${targets[@]}" >/dev/null
mkdir -p $B/fuzz_logs
export ASAN_OPTIONS=halt_on_error=1:detect_leaks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
failed=0
printf '%-16s %12s %9s %7s %9s %7s %8s\n' reader execs exec/s cov features corpus crashes
for r in "${readers[@]}"; do
  scratch=$PWD/$B/fuzz_scratch/$r
  mkdir -p "$scratch/new"
  log=$B/fuzz_logs/$r.log
  set +e
  (cd "$scratch" && "$OLDPWD/$B/fuzz/fuzz_$r" -max_total_time="$seconds" -rss_limit_mb=2048 \
     -timeout=10 -print_final_stats=1 -artifact_prefix="$scratch/" \
     "$scratch/new" "$OLDPWD/fuzz/corpus/$r") >"$log" 2>&1
  rc=$?
  set -e
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
  last=$(grep -E '^#[0-9]+' "$log" | tail -1)
  cov=$(echo "$last" | grep -o 'cov: [0-9]*' | grep -o '[0-9]*' || true)
  ft=$(echo "$last" | grep -o 'ft: [0-9]*' | grep -o '[0-9]*' || true)
  corp=$(echo "$last" | grep -o 'corp: [0-9]*' | grep -o '[0-9]*' || true)
  crashes=$(ls "$scratch" | grep -cE '^(crash|leak|timeout|oom)-' || true)
  printf '%-16s %12s %9s %7s %9s %7s %8s\n' "$r" "${execs:-?}" "${rate:-?}" "${cov:-?}" \
         "${ft:-?}" "${corp:-?}" "$crashes"
  if [ $rc -ne 0 ] || [ "$crashes" -gt 0 ]; then
    failed=1
    echo "  $r: exit $rc, see $log and $scratch/" >&2
  fi
  if [ $merge = 1 ]; then
    (cd "$scratch" && "$OLDPWD/$B/fuzz/fuzz_$r" -merge=1 -max_len=4096 -rss_limit_mb=2048 \
       -timeout=10 "$OLDPWD/fuzz/corpus/$r" "$scratch/new") >>"$log" 2>&1 || failed=1
  fi
done
exit $failed
