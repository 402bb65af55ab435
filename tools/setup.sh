#!/usr/bin/env bash
# Installs exactly the Debian packages swell needs that are not yet installed.
# Idempotent: silent and offline when everything is present; runs `apt-get update` only when
# a package is missing and the package lists are absent or cannot resolve it.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libxsimd-dev libhdf5-dev hdf5-tools
  libgtest-dev libgmock-dev libbenchmark-dev
  libtomlplusplus-dev libcli11-dev libfmt-dev
  python3-numpy python3-h5py python3-matplotlib
)
# Optional extras: `--fuzz` clang for the libFuzzer targets (libFuzzer and sanitizer runtimes,
# OpenMP for clang); `--extras` that and LAMMPS for the peer benchmarks.
fuzz_packages=(clang libclang-rt-14-dev libomp-dev)
if [[ "${1:-}" == "--extras" ]]; then
  packages+=(lammps "${fuzz_packages[@]}")
elif [[ "${1:-}" == "--fuzz" ]]; then
  packages+=("${fuzz_packages[@]}")
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[[ ${#missing[@]} -eq 0 ]] && exit 0

sudo=""
if [[ $(id -u) -ne 0 ]]; then sudo="sudo"; fi
echo "swell setup: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
# Refresh the lists only if apt cannot see one of the packages (fresh machine, stale lists).
for p in "${missing[@]}"; do
  if ! apt-cache show "$p" >/dev/null 2>&1; then
    $sudo apt-get update -qq
    break
  fi
done
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
