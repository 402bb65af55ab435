#!/usr/bin/env bash
# Single steps of two builds, alternating on one core so that both see the same machine:
# each round runs A's then B's bench_step on the states, pinned with taskset; prints, per
# benchmark, the median over the rounds of each build and the ratio A/B (> 1: B is faster).
#   bash bench/ab_steps.sh OLD/build/bench/bench_step build/bench/bench_step [ROUNDS] [FILTER]
# Environment: SWELL_STATES (default: the five states of bench/peers/states), CORE (default 0).
set -euo pipefail
[[ $# -ge 2 ]] || { sed -n '2,6p' "${BASH_SOURCE[0]}"; exit 2; }
a="$1" b="$2" rounds="${3:-3}" filter="${4:-BM_StepState/.*/simd/threads:1}"
name=ab_steps
source "$(dirname "${BASH_SOURCE[0]}")/ab_common.sh"
results="$(mktemp)"
trap 'rm -f "$results"' EXIT
for r in $(seq "$rounds"); do
  for side in A B; do
    bin="$a"; [[ $side == B ]] && bin="$b"
    taskset -c "${CORE:-0}" "$bin" --benchmark_filter="$filter" 2>/dev/null |
      awk -v side="$side" '/^BM_/ {print side, $1, $2}' >> "$results"
    echo "ab_steps: round $r/$rounds, $side done" >&2
  done
done
# Per benchmark: sorted times of each side, the median (middle, or mean of the two middle ones).
sort -k2,2 -k1,1 -k3,3n "$results" | awk '
  function median(v, n) { return n % 2 ? v[(n + 1) / 2] : (v[n / 2] + v[n / 2 + 1]) / 2 }
  function flush() {
    if (name == "") return
    ma = median(ta, na); mb = median(tb, nb)
    printf "%-60s %12.0f %12.0f %7.3f\n", name, ma, mb, ma / mb
  }
  BEGIN { printf "%-60s %12s %12s %7s\n", "benchmark (ns per step, median)", "A", "B", "A/B" }
  $2 != name { flush(); name = $2; na = 0; nb = 0 }
  $1 == "A" { ta[++na] = $3 }
  $1 == "B" { tb[++nb] = $3 }
  END { flush() }'
