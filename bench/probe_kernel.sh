#!/usr/bin/env bash
# What an added instruction costs inside the contact kernel, measured without hardware counters:
# builds bench_kernels once per probe from a scratch worktree of HEAD in which each AVX-512 batch
# of the law runs COUNT extra independent instructions of one kind (inline asm right after the
# law, results unused), and compares each with the unchanged build (bench/ab_steps.sh, ROUNDS
# rounds on core CORE). Prints, per probe, the time it adds per batch and per added instruction,
# in ns and in cycles of the clock that build/bench/issue_rate measures. Set against the rates of
# issue_rate (the same instructions with nothing to wait for), this tells a kernel short of some
# unit (the probe's own kind costs more) from one short of room in the out-of-order window (any
# instruction, a NOP too, costs about the kernel's own time per instruction), and the NOPs of
# 1, 8 and 15 bytes tell a limit of instruction bytes fetched from one of instructions handled.
#   bash bench/probe_kernel.sh [ROUNDS]        (default 6; about 4 minutes in all)
# Environment: SWELL_BUILD (default build/): the unchanged build of HEAD, with bench_kernels and
# issue_rate; CORE (default 0).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
rounds="${1:-6}" build="${SWELL_BUILD:-$root/build}"
base="$build/bench/bench_kernels"
for bin in "$base" "$build/bench/issue_rate"; do
  [[ -x "$bin" ]] || { echo "probe_kernel: $bin missing (bash tools/build.sh)" >&2; exit 2; }
done
work="$(mktemp -d)"
cleanup() { git -C "$root" worktree remove --force "$work/src" 2>/dev/null || true; rm -rf "$work"; }
trap cleanup EXIT
git -C "$root" worktree add -f -q --detach "$work/src" HEAD
ghz="$(taskset -c "${CORE:-0}" "$build/bench/issue_rate" | awk '/^clock:/ {print $2}')"
# name|count|asm body (%0: a scratch zmm written, %1: a zmm of the law's results read)
probes=(
  "nop (1 byte)|192|nop"
  "nop (8 bytes)|192|.byte 0x0f, 0x1f, 0x84, 0, 0, 0, 0, 0"
  "nop (15 bytes)|96|.byte 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x2e, 0x0f, 0x1f, 0x84, 0, 0, 0, 0, 0"
  "vmovapd zmm, zmm|96|vmovapd %1, %0"
  "vaddpd zmm|96|vaddpd %1, %1, %0"
  "vmulpd zmm|96|vmulpd %1, %1, %0"
  "vunpcklpd zmm|96|vunpcklpd %1, %1, %0"
)
printf '%-18s %6s %16s %16s %18s\n' probe count "ns/batch (7000)" "ns/batch (64)" "cycles/instruction"
k=0
for p in "${probes[@]}"; do
  IFS='|' read -r label count body <<< "$p"
  k=$((k + 1))
  dir="$work/b$k"
  git -C "$work/src" checkout -q -- kernels/src/contact_loop_simd.cpp  # the previous probe out
  PROBE_COUNT="$count" PROBE_BODY="$body" /usr/bin/python3 - "$work/src/kernels/src/contact_loop_simd.cpp" <<'PY'
import os, sys
path = sys.argv[1]
s = open(path).read()
anchor = "const ContactLanes<T> r = contact_law(branch, bi, bj, hist, c.params, c.law, T(c.dt));\n"
if s.count(anchor) != 1:
    sys.exit("probe_kernel: the law's call in contact_loop_simd.cpp has changed; update the anchor")
probe = ("  if constexpr (W == 8) {\n    const __m512d x = r.overlap;\n    __m512d d;\n"
         '    __asm__ volatile(".rept %s\\n %s\\n .endr" : "=v"(d) : "v"(x));\n    (void)d;\n  }\n'
         % (os.environ["PROBE_COUNT"], os.environ["PROBE_BODY"]))
open(path, "w").write(s.replace(anchor, anchor + probe))
PY
  cmake -S "$work/src" -B "$dir" -DCMAKE_BUILD_TYPE=Release -DSWELL_NATIVE=ON -DSWELL_BUILD_TESTS=OFF > /dev/null
  cmake --build "$dir" -j2 --target bench_kernels > "$work/build.log" 2>&1 || { cat "$work/build.log" >&2; exit 1; }
  bash "$root/bench/ab_steps.sh" "$base" "$dir/bench/bench_kernels" "$rounds" 'BM_SimdKernel/(64|7000)/0/1' 2> /dev/null \
    | awk -v label="$label" -v count="$count" -v ghz="$ghz" '
        /^BM_SimdKernel\/7000\// {d7 = ($3 - $2) / 875}
        /^BM_SimdKernel\/64\//   {d64 = ($3 - $2) / 8}
        END {printf "%-18s %6d %16.1f %16.1f %18.2f\n", label, count, d7, d64, d7 * ghz / count}'
done
echo "(clock $ghz GHz; 7000 contacts: 875 batches of 8 with their data beyond L2; 64: 8 batches in L1)"
