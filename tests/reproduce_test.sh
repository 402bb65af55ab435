#!/usr/bin/env bash
# tools/reproduce.sh end to end on the tiny configuration (N = 27): both sweeps, fits, figures
# and a report that holds every run's fit row and links figures that exist.
set -euo pipefail
root="$1"
export SWELL_BUILD="$2"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
bash "$root/tools/reproduce.sh" --tiny --jobs 2 --out "$dir" --report "$dir/report.md" > "$dir/log.txt" 2>&1 \
  || { cat "$dir/log.txt"; exit 1; }
report="$dir/report.md"
grep -q "Wall time of this invocation of .tools/reproduce.sh." "$report"
# the runs' processor time, and how many the sweep ran at once (-j 2 given: 2 at a time)
grep -q "The 11 runs took [0-9]* s of processor time" "$report" || { echo "no processor time"; exit 1; }
grep -q "the sweep ran 2 at a time on [0-9]* core" "$report" || { echo "no cases at a time"; exit 1; }
for v in 0.01 0.1 0.2 0.5 1 2; do grep -q "^| $v | " "$report" || { echo "no row for mu = $v"; exit 1; }; done
for v in 0 0.01 0.02 0.05 0.1 0.2; do grep -q "^| $v | " "$report" || { echo "no row for mu_r = $v"; exit 1; }; done
grep -o '](figures/[^)]*)' "$report" | sed 's/](\(.*\))/\1/' | while read -r f; do
  [[ -s "$dir/$f" ]] || { echo "figure missing: $f"; exit 1; }
done
# A rerun skips the twelve finished runs.
bash "$root/tools/reproduce.sh" --tiny --jobs 2 --out "$dir" --report "$dir/report.md" 2> "$dir/rerun.txt" > /dev/null
[[ $(grep -c "done already" "$dir/rerun.txt") == 12 ]] || { echo "rerun did not skip the finished runs"; exit 1; }
echo "reproduction ok"
