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
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
run() {  # binary core file
  taskset -c "$2" "$1" --benchmark_filter="$filter" 2>/dev/null | awk '/^BM_/ {print $1, $2}' > "$3"
}
for r in $(seq "$rounds"); do
  run "$a" 0 "$out/a0_$r" & run "$b" 1 "$out/b1_$r" & wait
  run "$a" 1 "$out/a1_$r" & run "$b" 0 "$out/b0_$r" & wait
  echo "sbs_steps: round $r/$rounds done" >&2
done
/usr/bin/python3 - "$out" "$rounds" <<'PY'
import collections, math, sys
out, rounds = sys.argv[1], int(sys.argv[2])
def read(name):
    return {line.split()[0]: float(line.split()[1]) for line in open(f"{out}/{name}")}
ratios, times_a, times_b = collections.defaultdict(list), collections.defaultdict(list), collections.defaultdict(list)
for r in range(1, rounds + 1):
    a0, b1, a1, b0 = (read(f"{n}_{r}") for n in ("a0", "b1", "a1", "b0"))
    for k in a0:
        ratios[k] += [a0[k] / b1[k], a1[k] / b0[k]]
        times_a[k] += [a0[k], a1[k]]
        times_b[k] += [b0[k], b1[k]]
def median(v):
    v = sorted(v)
    n = len(v)
    return v[n // 2] if n % 2 else (v[n // 2 - 1] + v[n // 2]) / 2
print(f"{'benchmark (ns per step, median)':48s} {'A':>9s} {'B':>9s} {'A/B geo':>8s}  rounds")
for k in sorted(ratios):
    g = math.exp(sum(map(math.log, ratios[k])) / len(ratios[k]))
    name = k.split("/min_time")[0]
    each = " ".join(f"{x:.2f}" for x in ratios[k])
    print(f"{name:48s} {median(times_a[k]):9.0f} {median(times_b[k]):9.0f} {g:8.3f}  {each}")
PY
