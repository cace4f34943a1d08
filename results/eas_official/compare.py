#!/usr/bin/env python3
"""Paired comparison of nco's EAS with an official EAS code on the same instances: the mean
per-instance objective of each, their difference (nco - official) with a bootstrap 95 % interval
(10,000 resamples of the instances, seed 0), and the greedy x8 start nco records beside it.

    results/eas_official/compare.py nco_eas_lay.csv official_eas_lay.csv
"""
import csv
import random
import statistics
import sys


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    nco = {int(r["index"]): r for r in csv.DictReader(open(sys.argv[1]))}
    official = {int(r["index"]): float(r["obj"]) for r in csv.DictReader(open(sys.argv[2]))}
    common = sorted(set(nco) & set(official))
    if not common:
        sys.exit("no instance in common")
    ours = [float(nco[i]["obj"]) for i in common]
    theirs = [official[i] for i in common]
    greedy = [float(nco[i]["obj_greedy"]) for i in common]
    diff = [a - b for a, b in zip(ours, theirs)]
    rng = random.Random(0)
    means = sorted(statistics.fmean(rng.choices(diff, k=len(diff))) for _ in range(10000))
    print(f"instances: {len(common)}")
    print(f"greedy x8 (nco's start): {statistics.fmean(greedy):.4f}")
    print(f"nco: {statistics.fmean(ours):.4f}   official: {statistics.fmean(theirs):.4f}")
    print(f"nco - official: {statistics.fmean(diff):+.4f} [{means[250]:+.4f}, {means[9749]:+.4f}]"
          f" ({100 * statistics.fmean(diff) / statistics.fmean(theirs):+.3f} %)")
    print(f"nco better on {sum(d < 0 for d in diff)}, official better on {sum(d > 0 for d in diff)}, "
          f"equal on {sum(d == 0 for d in diff)}")


if __name__ == "__main__":
    main()
