#!/usr/bin/env python3
"""The table of ab_min.sh: per benchmark, the minimum and the 10th percentile of each build's
times and their ratios A/B (> 1: B is faster).

    ab_min_report.py SAMPLES

SAMPLES holds one line per timing, `a|b benchmark time`.
"""
import collections
import sys


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    times = collections.defaultdict(lambda: collections.defaultdict(list))
    for line in open(argv[1]):
        label, name, t = line.split()
        times[name.split("/min_time")[0]][label].append(float(t))
    print(f"{'benchmark (ns)':48s} {'min A':>9s} {'min B':>9s} {'A/B':>6s} {'p10 A':>9s} {'p10 B':>9s} {'A/B':>6s} {'runs':>5s}")
    for name in sorted(times):
        a, b = sorted(times[name]["a"]), sorted(times[name]["b"])
        if not a or not b:
            print(f"{name:48s} missing in {'A' if not a else 'B'}")
            continue
        pa, pb = a[len(a) // 10], b[len(b) // 10]
        print(f"{name:48s} {a[0]:9.0f} {b[0]:9.0f} {a[0] / b[0]:6.3f} {pa:9.0f} {pb:9.0f} {pa / pb:6.3f} {min(len(a), len(b)):5d}")


if __name__ == "__main__":
    main(sys.argv)
