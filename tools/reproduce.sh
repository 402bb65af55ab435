#!/usr/bin/env bash
# Reproduces the study: both sweeps (11 runs: one case is in both), the fit of every run, every
# figure, and docs/reproduction.md.
#   bash tools/reproduce.sh                 # the real study: 11 runs of N = 1728 (tens of minutes)
#   bash tools/reproduce.sh --tiny --out DIR --report DIR/report.md   # N = 27, seconds (for tests)
# Options: --jobs N (cases at once; default: swell sweep's, one per core or a few more where
#          that keeps every core busy to the end), --out DIR (runs and figures, default out/),
#          environment SWELL_BUILD: the build directory (default build/),
#          --report FILE (default docs/reproduction.md), --notes FILE (discussion appended to the report).
# Completed runs are kept and skipped on a rerun (swell sweep), so an interrupted reproduction
# continues where it stopped.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jobs="" out="$root/out" report="$root/docs/reproduction.md" tiny=0 notes=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --jobs) jobs="$2"; shift ;;
    --out) out="$2"; shift ;;
    --report) report="$2"; shift ;;
    --notes) notes="$2"; shift ;;
    --tiny) tiny=1 ;;
    -h|--help) sed -n '2,10p' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "reproduce.sh: unknown argument $1" >&2; exit 2 ;;
  esac
  shift
done
build="${SWELL_BUILD:-$root/build}"  # where swell and swell-fit are (tools/ under it)
swell="$build/tools/swell" fit="$build/tools/swell-fit"
if [[ ! -x "$swell" || ! -x "$fit" ]]; then
  bash "$root/tools/setup.sh"
  bash "$root/tools/build.sh"
fi
extra=()
if [[ $tiny == 1 ]]; then
  extra=(--set system.n_per_side=3 --set system.box_length=0.00625 --set growth.rate=0.5
         --set growth.target_volume_fraction=0.65)
fi
figures="$out/figures"
[[ "$report" == "$root/docs/reproduction.md" ]] && figures="$root/docs/figures"
SECONDS=0
# Both sweeps in one pool, into $out/sweep_friction and $out/sweep_rolling; their shared case
# (mu = 1, mu_r = mu_o = 0.1) runs once and is copied. On two cores swell sweep then runs the 11
# three at a time, so that no core waits while the last case runs alone. What it prints goes to
# $out/sweep.log too, for the report.
mkdir -p "$out"
"$swell" sweep "$root/examples/sweep_friction.toml" "$root/examples/sweep_rolling.toml" ${jobs:+-j "$jobs"} -o "$out" \
  "${extra[@]}" 2> >(tee "$out/sweep.log" >&2)
/usr/bin/python3 "$root/tools/plot_sweep.py" --parameter sliding.mu --prefix sweep_friction --output-dir "$figures" \
  --fit-tool "$fit" "$out"/sweep_friction/*.h5 > /dev/null
/usr/bin/python3 "$root/tools/plot_sweep.py" --parameter rolling.mu --prefix sweep_rolling --output-dir "$figures" \
  --fit-tool "$fit" "$out"/sweep_rolling/*.h5 > /dev/null
wall=$SECONDS
/usr/bin/python3 "$root/tools/reproduction_report.py" --friction "$out/sweep_friction" --rolling "$out/sweep_rolling" \
  --figures "$figures" --report "$report" --wall-time "$wall" --sweep-log "$out/sweep.log" --fit-tool "$fit" ${notes:+--notes "$notes"}
