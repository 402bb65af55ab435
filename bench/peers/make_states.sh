#!/usr/bin/env bash
# Produce the two N = 1728 states of the swell/LAMMPS comparison with swell itself:
#   states/dilute.h5  nu = 0.0582: the lattice with swell's seeded random velocities, grown from
#                     nu0 = 0.05791 for ~18,500 steps (swell has no "export the state at t = 0";
#                     this is the closest it can get: Z ~ 0.56 from the first adhesive impacts)
#   states/loose.h5   nu = 0.45 (Z ~ 0.9 among ~4 candidate pairs per particle: the middle of the
#                     run, where most candidates do not touch), for bench_step only
#   states/dense.h5   nu = 0.64 (Z ~ 6), grown with the paper case, ~5e6 steps, a few minutes
# Both use examples/paper.toml (mu = 0.01, mu_r = mu_o = 0.1) with nothing else changed.
# stderr of each run (swell's progress lines, with steps/s) is kept in states/<name>.log.
#
# Usage: bench/peers/make_states.sh [--force] [--threads N]   (default: 1 thread, keep existing)
# Environment: SWELL (binary, default build/tools/swell), SWELL_KERNEL (default simd).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
swell="${SWELL:-$root/build/tools/swell}"
kernel="${SWELL_KERNEL:-simd}"
threads=1
force=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --force) force=1 ;;
    --threads) threads="$2"; shift ;;
    *) echo "make_states.sh: unknown argument $1" >&2; exit 2 ;;
  esac
  shift
done
[[ -x "$swell" ]] || { echo "make_states.sh: no swell binary at $swell (build it: bash tools/build.sh)" >&2; exit 2; }
mkdir -p "$here/states"

make_state() {  # NAME NU_MAX
  local name="$1" nu="$2" out="$here/states/$1.h5"
  if [[ -f "$out" && $force -eq 0 ]]; then
    echo "make_states.sh: $out exists (use --force to regenerate)"
    return
  fi
  echo "make_states.sh: $name: swell run examples/paper.toml, nu_max = $nu, kernel $kernel, $threads thread(s)"
  "$swell" run "$root/examples/paper.toml" -o "$out" --force --kernel "$kernel" --threads "$threads" \
    --set growth.target_volume_fraction="$nu" 2> "$here/states/$name.log" | tee "$here/states/$name.summary"
  # provenance: which binary (swell --version does not name the commit)
  echo "swell binary $swell, modified $(date -u -r "$swell" '+%Y-%m-%d %H:%M:%S UTC'), repo HEAD $(git -C "$root" rev-parse --short HEAD 2> /dev/null || echo '?'), kernel $kernel, threads $threads" \
    | tee -a "$here/states/$name.summary"
}

make_state dilute 0.0582
make_state loose 0.45
make_state dense 0.64
