#!/usr/bin/env python3
"""The table of ab_steps.sh and sbs_steps.sh: per benchmark, the median time of each build, the
geometric mean of the paired ratios A/B (> 1: B is faster) and each pair's ratio.

    ab_report.py PAIRS [--ratio-of-medians]

PAIRS holds one line per paired measurement, `benchmark time_A time_B`, in the order taken.
With --ratio-of-medians the ratio of the two medians is printed too.
"""
import collections
import math
import sys


def median(v):
    v = sorted(v)
    n = len(v)
    return v[n // 2] if n % 2 else (v[n // 2 - 1] + v[n // 2]) / 2


def main(argv):
    if len(argv) < 2:
        sys.exit(__doc__)
    with_medians = "--ratio-of-medians" in argv[2:]
    pairs = collections.defaultdict(list)
    for line in open(argv[1]):
        name, a, b = line.split()
        pairs[name].append((float(a), float(b)))
    extra = f" {'A/B':>7s}" if with_medians else ""
    print(f"{'benchmark (ns per step, median)':48s} {'A':>9s} {'B':>9s}{extra} {'A/B geo':>8s}  rounds")
    for name in sorted(pairs):
        a = [x for x, _ in pairs[name]]
        b = [y for _, y in pairs[name]]
        ratios = [x / y for x, y in pairs[name]]
        g = math.exp(sum(map(math.log, ratios)) / len(ratios))
        extra = f" {median(a) / median(b):7.3f}" if with_medians else ""
        each = " ".join(f"{r:.2f}" for r in ratios)
        print(f"{name.split('/min_time')[0]:48s} {median(a):9.0f} {median(b):9.0f}{extra} {g:8.3f}  {each}")


if __name__ == "__main__":
    main(sys.argv)
