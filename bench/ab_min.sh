#!/usr/bin/env bash
# Two builds compared by the fastest of many short runs, for a machine whose speed swings within
# seconds (docs/benchmarks.md, "Thirtieth session": single rounds of ab_steps.sh from 0.5 to 2.9).
# Other jobs on the host only ever slow a run down, so the minimum over many repetitions and
# its 10th percentile are steadier than medians. Each round runs A, then B, each with REPS
# repetitions of every benchmark matched by FILTER, pinned to CORE; steps repeat for 0.1 s each
# (SWELL_STEP_MIN_TIME), other benchmarks for 0.05 s. Prints, per benchmark, both builds'
# minimum and 10th percentile and their ratios A/B (> 1: B is faster). Run it in both orders.
#   bash bench/ab_min.sh OLD/build/bench/bench_step build/bench/bench_step [ROUNDS] [FILTER]
# Environment: REPS (default 30), CORE (default 1), SWELL_STATES (default: the five states).
set -euo pipefail
[[ $# -ge 2 ]] || { sed -n '2,10p' "${BASH_SOURCE[0]}"; exit 2; }
a="$1" b="$2" rounds="${3:-4}" filter="${4:-BM_StepState/.*/simd/threads:1}"
name=ab_min
source "$(dirname "${BASH_SOURCE[0]}")/ab_common.sh"
run() {  # label binary
  SWELL_STEP_MIN_TIME=0.1 taskset -c "${CORE:-1}" "$2" --benchmark_filter="$filter" --benchmark_repetitions="${REPS:-30}" \
    --benchmark_min_time=0.05 2>/dev/null | awk -v label="$1" '/^BM_/ && !/_(mean|median|stddev|cv)/ {print label, $1, $2}' >> "$out/samples"
}
for r in $(seq "$rounds"); do
  run a "$a" && run b "$b"
  echo "ab_min: round $r/$rounds done" >&2
done
/usr/bin/python3 "$(dirname "${BASH_SOURCE[0]}")/ab_min_report.py" "$out/samples"
