#!/usr/bin/env python3
"""Same-seed training comparisons from committed sweep points: per arm and seed, Avg all (the mean
of the point's gap_pct over its evaluated datasets, from gaps.csv) and the final validation cost
(the mean of mean_cost over the last epoch's rows of validation.csv); then mean +- sample std over
the seeds, and each arm's mean difference from the first arm.

    scripts/same_seed_arms.py "official arithmetic=results/cpu_fast_training/fastfalse-seed{seed}" \\
                              "train.fast_attention=results/cpu_fast_training/fasttrue-seed{seed}" \\
                              "+ train.fast_encoder=results/cpu_fast_encoder/fastenc-seed{seed}" --seeds 1 2 3

Prints a Markdown table. Reads the files alone (no nco binary); an arm with a point missing is
refused by name.
"""
import argparse
import csv
import os
import statistics
import sys


def avg_all(point):
    path = os.path.join(point, "gaps.csv")
    with open(path, newline="") as f:
        gaps = [float(row["gap_pct"]) for row in csv.DictReader(f)]
    if not gaps:
        sys.exit(f"same_seed_arms: {path} has no datasets")
    return statistics.mean(gaps)


def final_validation_cost(point):
    path = os.path.join(point, "validation.csv")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"same_seed_arms: {path} has no rows")
    last = max(int(r["epoch"]) for r in rows)
    return statistics.mean(float(r["mean_cost"]) for r in rows if int(r["epoch"]) == last)


def spread(values):
    return (statistics.mean(values), statistics.stdev(values) if len(values) > 1 else 0.0)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("arms", nargs="+", help="NAME=PATH_TEMPLATE, the template with {seed}")
    parser.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3])
    args = parser.parse_args()
    rows = []
    for arm in args.arms:
        if "=" not in arm:
            sys.exit(f"same_seed_arms: '{arm}' is not NAME=PATH_TEMPLATE")
        name, template = arm.split("=", 1)
        points = [template.format(seed=s) for s in args.seeds]
        for p in points:
            if not os.path.isfile(os.path.join(p, "gaps.csv")):
                sys.exit(f"same_seed_arms: arm '{name}': no finished point at {p} (gaps.csv missing)")
        gaps = [avg_all(p) for p in points]
        costs = [final_validation_cost(p) for p in points]
        rows.append((name, gaps, costs))
    seeds = " | ".join(f"seed {s}" for s in args.seeds)
    print(f"| | {seeds} | Avg all, mean ± std | final validation cost, mean ± std | Δ Avg all vs first |")
    print("|---|" + "---:|" * (len(args.seeds) + 3))
    first = statistics.mean(rows[0][1])
    for name, gaps, costs in rows:
        g, gs = spread(gaps)
        c, cs = spread(costs)
        cells = " | ".join(f"{x:.2f}" for x in gaps)
        print(f"| {name} | {cells} | {g:.2f} ± {gs:.2f} | {c:.3f} ± {cs:.3f} | {g - first:+.2f} |")


if __name__ == "__main__":
    main()
