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
results="$(mktemp)"
trap 'rm -f "$results"' EXIT
for r in $(seq "$rounds"); do
  order="A B"; (( r % 2 == 0 )) && order="B A"
  for side in $order; do
    bin="$a"; [[ $side == B ]] && bin="$b"
    taskset -c "${CORE:-0}" "$bin" --benchmark_filter="$filter" 2>/dev/null |
      awk -v side="$side" '/^BM_/ {print side, $1, $2}' >> "$results"
    echo "ab_steps: round $r/$rounds, $side done" >&2
  done
done
# Per benchmark: the median of each build's times, and the geometric mean of each round's A/B
# (the two runs of a round are a minute apart at most, so that they more often see the machine
# in the same state), then each round's ratio.
/usr/bin/python3 - "$results" <<'PY'
import collections, math, sys
times = collections.defaultdict(lambda: {"A": [], "B": []})
for line in open(sys.argv[1]):
    side, name, t = line.split()
    times[name][side].append(float(t))
def median(v):
    v = sorted(v)
    n = len(v)
    return v[n // 2] if n % 2 else (v[n // 2 - 1] + v[n // 2]) / 2
print(f"{'benchmark (ns per step, median)':48s} {'A':>9s} {'B':>9s} {'A/B':>7s} {'A/B geo':>8s}  rounds")
for name in sorted(times):
    a, b = times[name]["A"], times[name]["B"]
    ratios = [x / y for x, y in zip(a, b)]
    g = math.exp(sum(map(math.log, ratios)) / len(ratios))
    each = " ".join(f"{x:.2f}" for x in ratios)
    print(f"{name.split('/min_time')[0]:48s} {median(a):9.0f} {median(b):9.0f} {median(a) / median(b):7.3f} {g:8.3f}  {each}")
PY
