#!/usr/bin/env bash
# Runs one libFuzzer target for a bounded number of inputs (ctest Fuzz.* tests).
#   run_fuzz.sh TARGET WORKDIR RUNS SECONDS MAX_LEN DICT SEED_DIR...
# DICT is a libFuzzer dictionary (tokens of the format), or "" for none.
# New inputs go to WORKDIR/corpus (never into the source tree); the seed directories (the corpus
# and the saved regressions) are only read. Fails if the target crashes, hangs (10 s per input),
# leaks or trips a sanitizer, and then names the crashing input to copy into
# tests/fuzz/regressions/<kind>/.
set -uo pipefail
target="$1" work="$2" runs="$3" seconds="$4" max_len="$5" dict="$6"
shift 6
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$here/../lsan.supp:print_suppressions=0}"
mkdir -p "$work/corpus" "$work/artifacts"
rm -f "$work"/artifacts/*
seeds=()
for d in "$@"; do [[ -d "$d" ]] && seeds+=("$d"); done
"$target" -runs="$runs" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len="$max_len" \
  ${dict:+-dict="$dict"} -print_final_stats=1 -artifact_prefix="$work/artifacts/" "$work/corpus" "${seeds[@]}"
rc=$?
shopt -s nullglob
found=("$work"/artifacts/*)
if [[ $rc -ne 0 || ${#found[@]} -gt 0 ]]; then
  echo "run_fuzz: $(basename "$target") failed (exit $rc); inputs: ${found[*]:-none}" >&2
  echo "run_fuzz: after the fix, keep each one: cp INPUT tests/fuzz/regressions/<kind>/" >&2
  exit 1
fi
