#!/usr/bin/env bash
# Single steps of two builds side by side: each round runs A on core 0 and B on core 1 at the
# same time, then the other way round, so that the machine's slow phases hit both builds and the
# difference between the cores cancels in the geometric mean of the ratios. Prints, per
# benchmark, the median time of each build, the geometric mean of A/B (> 1: B is faster) and
# each round's ratios. Uses both cores: nothing else should run.
#   bash bench/sbs_steps.sh OLD/build/bench/bench_step build/bench/bench_step [ROUNDS] [FILTER]
# Environment: SWELL_STATES (default: the five states of bench/peers/states).
set -euo pipefail
[[ $# -ge 2 ]] || { sed -n '2,8p' "${BASH_SOURCE[0]}"; exit 2; }
a="$1" b="$2" rounds="${3:-4}" filter="${4:-BM_StepState/.*/simd/threads:1}"
name=sbs_steps
source "$(dirname "${BASH_SOURCE[0]}")/ab_common.sh"
run() {  # binary core file
  taskset -c "$2" "$1" --benchmark_filter="$filter" 2>/dev/null | awk '/^BM_/ {print $1, $2}' > "$3"
}
for r in $(seq "$rounds"); do
  run "$a" 0 "$out/a0_$r" & run "$b" 1 "$out/b1_$r" & wait
  run "$a" 1 "$out/a1_$r" & run "$b" 0 "$out/b0_$r" & wait
  echo "sbs_steps: round $r/$rounds done" >&2
done
# One line per benchmark and pairing: its time in A and in B when they ran side by side.
for r in $(seq "$rounds"); do
  join <(sort "$out/a0_$r") <(sort "$out/b1_$r")
  join <(sort "$out/a1_$r") <(sort "$out/b0_$r")
done > "$out/pairs"
/usr/bin/python3 "$(dirname "${BASH_SOURCE[0]}")/ab_report.py" "$out/pairs"
