#!/usr/bin/env bash
# scripts/sanitize.sh [--fast | --replay] [-- CTEST_ARGS...]
#
# Builds the project with AddressSanitizer + UndefinedBehaviorSanitizer
# (gcc: -fsanitize=address,undefined -fno-sanitize-recover=all
# -fno-omit-frame-pointer, RelWithDebInfo) in build-asan/ and runs the test
# suite under it, failing on any sanitizer report (halt_on_error; every
# report aborts the process, so the test fails).
#   --fast   only the readers' and the command line's tests: core/, imu/,
#            lensmodel/, exports/, cli/, and the replay of every fuzz corpus
#            (fuzz/<reader>_replay; builds only their targets and pupiltrack)
#   --replay the fuzz corpus replays only (fuzz/<reader>_replay: every reader of
#            a shot folder on every corpus file, ~2,300 inputs); builds only
#            the readers' libraries and the harnesses, no solver, in
#            build-asan-replay/ at -O1 -g1: the part CI runs (.ci/run, the
#            README's test command)
# Figures of the last runs: README.md, "Fuzzing and sanitizers".
set -euo pipefail
cd "$(dirname "$0")/.."
mode=full
ctest_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --fast) mode=fast ;;
    --replay) mode=replay ;;
    --) shift; ctest_args=("$@"); break ;;
    *) echo "usage: scripts/sanitize.sh [--fast | --replay] [-- CTEST_ARGS...]" >&2; exit 2 ;;
  esac
  shift
done
B=build-asan
flags="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
if [ $mode = replay ]; then
  # The replay's own build: -O1 with line tables only (stack traces keep
  # file:line) and asserts on: 2.1 min from empty at -j2 idle, for CI's share.
  B=build-asan-replay
fi
# The build type's own flags: RelWithDebInfo's (-O2 -g -DNDEBUG) for the
# suite; -O1 -g1 for the replay (asserts on).
bt_flags=()
[ $mode = replay ] && bt_flags=(-DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1")
# Each test's ctest TIMEOUT (the Release suite's is 600 s; under the
# sanitizers the solver's tests run ~5-10x slower). TIMEOUT=S overrides.
timeout=${TIMEOUT:-7200}
if [ ! -f $B/CMakeCache.txt ]; then
  cmake -S . -B $B -DCMAKE_BUILD_TYPE=RelWithDebInfo "${bt_flags[@]}" -DCMAKE_CXX_FLAGS="$flags" \
        -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DPUPILTRACK_FUZZ_REPLAY=ON \
        -DPT_TEST_TIMEOUT="$timeout" >/dev/null
else
  cmake -S . -B $B -DPT_TEST_TIMEOUT="$timeout" >/dev/null
fi
jobs=${JOBS:-2}
if [ $mode = fast ]; then
  targets=(pupiltrack)
  for t in tests/core/*_test.cc tests/imu/*_test.cc tests/lensmodel/*_test.cc \
           tests/exports/*_test.cc tests/cli/*_test.cc; do
    m=$(basename "$(dirname "$t")")
    n=$(basename "$t" _test.cc)
    targets+=("test_${m}_${n}")
  done
  for c in fuzz/corpus/*/; do targets+=("fuzz_replay_$(basename "$c")"); done
  cmake --build $B -j"$jobs" --target "${targets[@]}"
  regex='^(core|imu|lensmodel|exports|cli|fuzz)/'
elif [ $mode = replay ]; then
  cmake --build $B -j"$jobs" --target fuzz_replay_all
  regex='^fuzz/'
else
  cmake --build $B -j"$jobs"
  regex='.'
fi
# LeakSanitizer stays on; scripts/lsan.supp lists third-party one-time
# allocations that are not ours (if any).
export ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1
export LSAN_OPTIONS=suppressions=$PWD/scripts/lsan.supp:print_suppressions=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
start=$(date +%s)
set +e
ctest --test-dir $B -R "$regex" -j"$jobs" --output-on-failure "${ctest_args[@]}"
rc=$?
set -e
echo "sanitize.sh: ctest exit $rc, $(( $(date +%s) - start )) s ($mode suite)"
exit $rc
