# Shared by ab_steps.sh, ab_min.sh and sbs_steps.sh (sourced): checks the two bench_step
# binaries in $a and $b, sets SWELL_STATES to the states of bench/peers/states unless it is set,
# and makes the scratch directory $out, removed on exit. $name names the calling script in
# messages.
for bin in "$a" "$b"; do [[ -x "$bin" ]] || { echo "$name: $bin is not an executable" >&2; exit 2; }; done
states_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/peers/states"
default_states=""
for s in dilute nu02 loose dense nu075; do
  [[ -f "$states_dir/$s.h5" ]] && default_states+="$states_dir/$s.h5 "
done
export SWELL_STATES="${SWELL_STATES:-$default_states}"
[[ -n "$SWELL_STATES" ]] || { echo "$name: no states (bash bench/peers/make_states.sh)" >&2; exit 2; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
