#!/usr/bin/env bash
# Side-by-side speed of LAMMPS and swell on the two states of make_states.sh (N = 1728):
#   dilute  nu = 0.0582 (lattice + seeded random velocities, first impacts)
#   dense   nu = 0.64   (Z ~ 6)
# LAMMPS: one process, one core, one thread; per state a warm-up run (not timed) and a timed run,
# repeated REPEATS times; steps/s = N / X from the last "Loop time of X on 1 procs for N steps",
# the median over the repeats is reported. swell: bench_step from the same state (see below).
#
# Usage: bench/peers/run_peers.sh [--steps N] [--warm N] [--repeats R] [--grow 0|1] [--newton off|on]
#                                 [--states "dilute dense"]
# Environment: LMP (LAMMPS binary, default lmp), SWELL (default build/tools/swell),
#              SWELL_THREADS (default 1), SWELL_KERNEL (default simd), PYTHON (default /usr/bin/python3).
# Logs: states/lammps_<state>_<i>.log, states/swell_<state>.out.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
lmp="${LMP:-lmp}"
swell="${SWELL:-$root/build/tools/swell}"
swell_threads="${SWELL_THREADS:-1}"
swell_kernel="${SWELL_KERNEL:-simd}"
python="${PYTHON:-/usr/bin/python3}"
steps=3000
warm=500
repeats=3
grow=1
newton=on
states="dilute dense"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --steps) steps="$2"; shift ;;
    --warm) warm="$2"; shift ;;
    --repeats) repeats="$2"; shift ;;
    --grow) grow="$2"; shift ;;
    --newton) newton="$2"; shift ;;
    --states) states="$2"; shift ;;
    -h|--help) sed -n '2,15p' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "run_peers.sh: unknown argument $1" >&2; exit 2 ;;
  esac
  shift
done
export OMP_NUM_THREADS=1
cd "$here"

median() { sort -g | awk '{v[NR] = $1} END {if (NR == 0) print "nan"; else if (NR % 2) print v[(NR + 1) / 2]; else print (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }

# LAMMPS steps/s of one timed run: N / X from the last "Loop time of X on P procs for N steps".
lammps_steps_per_second() {  # STATE INDEX
  local state="$1" i="$2" log="states/lammps_$1_$2.log"
  "$lmp" -in in.swell -var state "states/$state" -var nwarm "$warm" -var nrun "$steps" \
    -var grow "$grow" -var newt "$newton" -log "$log" -screen none -nocite
  awk '/^Loop time of .* on 1 procs for .* steps/ {x = $4; n = $9} END {if (n > 0) printf "%.6g\n", n / x; else exit 1}' "$log" \
    || { echo "run_peers.sh: no 'Loop time ... on 1 procs' line in $log" >&2; return 1; }
}

# swell steps/s on STATE: build/bench/bench_step resumes from states/STATE.h5 (its own config,
# growth continuing) and times steps like the LAMMPS runs (median of the repeats, one thread,
# kernel $SWELL_KERNEL: simd or reference).
bench_step="${BENCH_STEP:-$root/build/bench/bench_step}"
swell_steps_per_second() {  # STATE
  local state="$1"
  [[ -x "$bench_step" ]] || { echo "run_peers.sh: $bench_step missing (build the project)" >&2; echo nan; return; }
  SWELL_STATES="$here/states/$state.h5" "$bench_step" \
    --benchmark_filter="^BM_StepState/$state/$swell_kernel/threads:$swell_threads/" \
    --benchmark_repetitions="$repeats" --benchmark_report_aggregates_only=true --benchmark_format=csv 2> /dev/null |
    awk -F, '/_median"/ {printf "%.6g\n", 1e9 / $4; found = 1} END {if (!found) print "nan"}'
}
swell_source() {  # STATE: where the swell figure comes from (for the table)
  echo "bench_step from states/$1.h5, kernel $swell_kernel, threads $swell_threads, median of $repeats"
}

command -v "$lmp" > /dev/null || { echo "run_peers.sh: no LAMMPS binary '$lmp' (set LMP)" >&2; exit 2; }
for s in $states; do
  [[ -f "states/$s.h5" ]] || { echo "run_peers.sh: states/$s.h5 missing: run bench/peers/make_states.sh first" >&2; exit 2; }
  if [[ ! -f "states/$s.data" || "states/$s.h5" -nt "states/$s.data" ]]; then
    "$python" h5_to_lammps.py "states/$s.h5"
  fi
done

declare -A lmp_rate sw_rate
for s in $states; do
  rates=()
  for ((i = 1; i <= repeats; i++)); do
    r="$(lammps_steps_per_second "$s" "$i")"
    log="states/lammps_${s}_$i.log"
    # contacts (touching pairs) at the end of the warm-up and of the timed run, CPU use of the timed run
    info="$(awk '/^Step / {h = 1; for (k = 1; k <= NF; k++) if ($k == "v_contacts") col = k; next} h && /^ +[0-9]+ / {c = $col} /^Loop time/ {h = 0; cs[++n] = c}
                 /CPU use/ {cpu = $1} END {printf "contacts %s -> %s, CPU use %s", cs[1], cs[n], cpu}' "$log")"
    echo "LAMMPS $s run $i: $r steps/s  ($info; warm-up $warm, timed $steps steps, log $log)" >&2
    rates+=("$r")
  done
  lmp_rate[$s]="$(printf '%s\n' "${rates[@]}" | median)"
  sw_rate[$s]="$(swell_steps_per_second "$s")"
  echo "swell $s: ${sw_rate[$s]} steps/s  ($(swell_source "$s"))" >&2
done

echo
echo "LAMMPS: $("$lmp" -h | sed -n 's/^Large-scale Atomic\/Molecular Massively Parallel Simulator - //p'), 1 process, 1 thread, newton $newton, grow $grow, median of $repeats timed runs of $steps steps after $warm warm-up steps"
printf '%-8s %14s %14s %14s %14s %12s\n' state "LAMMPS st/s" "LAMMPS us/st" "swell st/s" "swell us/st" "swell/LAMMPS"
for s in $states; do
  awk -v s="$s" -v l="${lmp_rate[$s]}" -v w="${sw_rate[$s]}" 'BEGIN {
    lu = (l > 0) ? sprintf("%.1f", 1e6 / l) : "nan"
    if (w == "nan" || w == "") { wu = "nan"; ratio = "nan"; w = "nan" }
    else { wu = sprintf("%.1f", 1e6 / w); ratio = sprintf("%.2f", w / l) }
    printf "%-8s %14.0f %14s %14s %14s %12s\n", s, l, lu, w, wu, ratio }'
done
echo "(swell: $(swell_source "<state>"))"
