#!/usr/bin/env bash
# Set up, build, and run the test suite (labels unit and physics; `long` is left out unless
# SWELL_TEST_LABELS is set, e.g. SWELL_TEST_LABELS='unit|physics|long').
# In CI (CI set) it then runs the sanitized subset and the fuzzers' short runs
# (tools/run-sanitized-tests.sh --fuzz; docs/robustness.md has the timing that decided this);
# SWELL_CI_SANITIZE=0 leaves them out.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/tools/setup.sh"
bash "$root/tools/build.sh"
labels="${SWELL_TEST_LABELS:-unit|physics}"
ctest --test-dir "$root/build" -L "$labels" -j"$(nproc)" --output-on-failure --timeout 1800
if [[ -n "${CI:-}" && "${SWELL_CI_SANITIZE:-1}" != 0 ]]; then
  # The subset: the unit and physics tests except the longest trajectory comparison (10^4 dense
  # steps, over 12 min under ASan; the same code runs in the other tests), plus the fuzzers'
  # short runs (docs/robustness.md, "Sanitizers", has the timing).
  SWELL_SANITIZE_LABELS='unit|physics' \
  SWELL_SANITIZE_EXCLUDE="${SWELL_SANITIZE_EXCLUDE:-SimdKernel.DensePackingTrajectoryFollowsTheReference}" \
    bash "$root/tools/run-sanitized-tests.sh" --fuzz
fi
