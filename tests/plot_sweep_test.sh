#!/usr/bin/env bash
# The figure script makes non-empty PNG files (and PDFs on request) from a tiny run: N = 27
# grown fast to nu = 0.65, so that the fit has a compression curve to work on.
set -euo pipefail
swell="$1" fit="$2" script="$3"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
for mu in 0.1 1.0; do
  : > "$dir/empty.toml"
  "$swell" run "$dir/empty.toml" -o "$dir/mu$mu.h5" --quiet --set system.n_per_side=3 --set system.box_length=0.00625 \
    --set growth.rate=0.5 --set growth.target_volume_fraction=0.65 --set sliding.mu=$mu > /dev/null
done
/usr/bin/python3 "$script" --parameter sliding.mu --prefix tiny --output-dir "$dir/fig" --fit-tool "$fit" --pdf \
  "$dir"/mu*.h5 > "$dir/list.txt"
for f in tiny_e_vs_p tiny_coordination tiny_kinetic tiny_fit_mu0.1 tiny_fit_mu1.0; do
  png="$dir/fig/$f.png"
  [[ -s "$png" ]] || { echo "missing or empty: $f.png"; exit 1; }
  [[ "$(head -c 8 "$png" | od -An -tx1 | tr -d ' \n')" == "89504e470d0a1a0a" ]] || { echo "not a PNG: $f.png"; exit 1; }
  [[ -s "$dir/fig/$f.pdf" ]] || { echo "missing PDF: $f.pdf"; exit 1; }
  grep -q "$f.png" "$dir/list.txt" || { echo "not listed: $f.png"; exit 1; }
done
echo "figures ok"
