#!/usr/bin/env bash
# Single steps of two builds, alternating on one core so that both see the same machine:
# each round runs both builds' bench_step on the states, pinned with taskset, A first in odd
# rounds and B first in even ones (whichever ran first showed up to 10% that was not there:
# docs/benchmarks.md, "Eleventh session"); prints, per benchmark, the median over the rounds of
# each build, their ratio A/B (> 1: B is faster), the geometric mean of the rounds' ratios and
# each round's. Use an even number of rounds.
#   bash bench/ab_steps.sh OLD/build/bench/bench_step build/bench/bench_step [ROUNDS] [FILTER]
# Environment: SWELL_STATES (default: the five states of bench/peers/states), CORE (default 0).
set -euo pipefail
[[ $# -ge 2 ]] || { sed -n '2,9p' "${BASH_SOURCE[0]}"; exit 2; }
a="$1" b="$2" rounds="${3:-4}" filter="${4:-BM_StepState/.*/simd/threads:1}"
name=ab_steps
source "$(dirname "${BASH_SOURCE[0]}")/ab_common.sh"
run() {  # binary file
  taskset -c "${CORE:-0}" "$1" --benchmark_filter="$filter" 2>/dev/null | awk '/^BM_/ {print $1, $2}' > "$2"
}
for r in $(seq "$rounds"); do
  if (( r % 2 )); then run "$a" "$out/a" && run "$b" "$out/b"; else run "$b" "$out/b" && run "$a" "$out/a"; fi
  # One line per benchmark: its time in A and in B this round.
  join <(sort "$out/a") <(sort "$out/b") >> "$out/pairs"
  echo "ab_steps: round $r/$rounds done" >&2
done
# The two runs of a round are a minute apart at most, so that their ratio more often sees the
# machine in one state than the ratio of the medians does; both are printed.
/usr/bin/python3 "$(dirname "${BASH_SOURCE[0]}")/ab_report.py" "$out/pairs" --ratio-of-medians
