#!/usr/bin/env bash
# Builds swell with AddressSanitizer + UndefinedBehaviorSanitizer (g++, build-asan/) and runs the
# tests under them; with --fuzz also builds the libFuzzer targets (clang, build-fuzz/) and runs
# each briefly (ctest label fuzz-ci). Any sanitizer report aborts the test that triggered it.
#   tools/run-sanitized-tests.sh [--fuzz]
# Environment: SWELL_SANITIZE_LABELS (ctest labels, default 'unit|physics'),
#   SWELL_SANITIZE_EXCLUDE (ctest -E regex of tests to leave out, default none),
#   SWELL_JOBS (build and test parallelism, default 2).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jobs="${SWELL_JOBS:-2}"
labels="${SWELL_SANITIZE_LABELS:-unit|physics}"
exclude="${SWELL_SANITIZE_EXCLUDE:-}"
fuzz=0
[[ "${1:-}" == "--fuzz" ]] && fuzz=1

# Halt on the first report (the build already uses -fno-sanitize-recover); stack traces for UBSan.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
# libhdf5 keeps blocks after failing to open a damaged file (the corruption tests do that on
# purpose); only leaks whose stack is in libhdf5 are suppressed (tests/lsan.supp).
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$root/tests/lsan.supp:print_suppressions=0}"

start=$SECONDS
if [[ $fuzz -eq 1 ]]; then bash "$root/tools/setup.sh" --fuzz; else bash "$root/tools/setup.sh"; fi
cmake -S "$root" -B "$root/build-asan" -DSWELL_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DSWELL_BUILD_BENCH=OFF >/dev/null
cmake --build "$root/build-asan" -j"$jobs" 2>&1 | grep -vE '^\[ *[0-9]+%\]|^gmake|^Consolidate|^-- ' || true
echo "run-sanitized-tests: sanitized build $((SECONDS - start)) s" >&2
t=$SECONDS
ctest --test-dir "$root/build-asan" -L "$labels" ${exclude:+-E "$exclude"} -j"$jobs" --output-on-failure \
  --timeout 1800
echo "run-sanitized-tests: sanitized tests ($labels) $((SECONDS - t)) s" >&2

if [[ $fuzz -eq 1 ]]; then
  t=$SECONDS
  cmake -S "$root" -B "$root/build-fuzz" -DSWELL_FUZZ=ON -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSWELL_BUILD_BENCH=OFF >/dev/null
  # Only the fuzz targets: the rest of a clang build adds nothing the g++ builds do not cover.
  targets=$(cmake --build "$root/build-fuzz" --target help | sed -n 's/^\.\.\. \(fuzz_[a-z_]*\)$/\1/p')
  cmake --build "$root/build-fuzz" -j"$jobs" --target $targets 2>&1 \
    | grep -vE '^\[ *[0-9]+%\]|^gmake|^Consolidate|^-- ' || true
  ctest --test-dir "$root/build-fuzz" -L fuzz-ci --output-on-failure
  echo "run-sanitized-tests: fuzz build and short runs $((SECONDS - t)) s" >&2
fi
echo "run-sanitized-tests: total $((SECONDS - start)) s" >&2
