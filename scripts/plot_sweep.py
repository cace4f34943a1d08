#!/usr/bin/env python3
"""Draws a sweep's gaps.png from its table.csv (written by nco-sweep): grouped bars, one group
per dataset and average column, one bar per configuration row, error bars = the sample std over
the row's replicates (seeds).

    scripts/plot_sweep.py runs/sweeps/NAME/table.csv --png runs/sweeps/NAME/gaps.png

nco-sweep runs it by itself where Python and matplotlib (Debian: python3-matplotlib) exist.
"""
import argparse
import csv
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("table", help="table.csv of a sweep")
    ap.add_argument("--png", required=True, help="the PNG to write")
    ap.add_argument("--title", default="", help="the chart's title")
    args = ap.parse_args()

    with open(args.table, newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
        header = reader.fieldnames or []
    fixed = {"row", "points", "done", "parameters", "best"}
    columns = [h for h in header if h not in fixed and not h.endswith("_std")]
    columns = [c for c in columns if any(r[c] for r in rows)]
    if not rows or not columns:
        print(f"{args.table}: nothing to plot", file=sys.stderr)
        return 0
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("plot_sweep.py: matplotlib is not installed (Debian: python3-matplotlib)", file=sys.stderr)
        return 3

    width = 0.8 / len(rows)
    fig, ax = plt.subplots(figsize=(max(8, 0.6 * len(columns) * max(1, len(rows)) / 2 + 3), 4.5))
    for i, r in enumerate(rows):
        xs = [j + (i - (len(rows) - 1) / 2) * width for j in range(len(columns))]
        ys = [float(r[c]) if r[c] else 0.0 for c in columns]
        es = [float(r[c + "_std"]) if r.get(c + "_std") else 0.0 for c in columns]
        ax.bar(xs, ys, width, yerr=es if any(es) else None, capsize=2, label=r["row"])
    ax.set_xticks(range(len(columns)))
    ax.set_xticklabels([c.replace("avg_", "Avg ") for c in columns], rotation=60, ha="right", fontsize=8)
    ax.set_ylabel("optimality gap (%)")
    if args.title:
        ax.set_title(args.title)
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.png, dpi=120)
    return 0


if __name__ == "__main__":
    sys.exit(main())
