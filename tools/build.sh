#!/usr/bin/env bash
# Configures and builds swell in build/ (Release, native instruction set unless
# SWELL_NATIVE=OFF is in the environment). Extra arguments go to cmake's configure step.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
native="${SWELL_NATIVE:-ON}"
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release -DSWELL_NATIVE="$native" "$@" >/dev/null
cmake --build "$root/build" -j"$(nproc)" 2>&1 | grep -vE '^\[ *[0-9]+%\]|^gmake|^Consolidate|^-- ' || true
test -x "$root/build/tools/swell"
