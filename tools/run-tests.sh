#!/usr/bin/env bash
# Set up, build, and run the test suite (labels unit and physics; `long` is left out unless
# SWELL_TEST_LABELS is set, e.g. SWELL_TEST_LABELS='unit|physics|long').
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/tools/setup.sh"
bash "$root/tools/build.sh"
labels="${SWELL_TEST_LABELS:-unit|physics}"
ctest --test-dir "$root/build" -L "$labels" -j"$(nproc)" --output-on-failure --timeout 1800
