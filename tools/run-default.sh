#!/usr/bin/env bash
# Set up, build, and run the paper's study case (examples/paper.toml) into out/paper.h5.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/tools/setup.sh"
bash "$root/tools/build.sh"
mkdir -p "$root/out"
"$root/build/tools/swell" run "$root/examples/paper.toml" -o "$root/out/paper.h5" --force "$@"
