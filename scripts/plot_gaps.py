#!/usr/bin/env python3
"""Turns nco-eval summary CSVs into a per-dataset bar chart of gaps (PNG) and a markdown table
in the paper's layout (one row per method, one column per dataset, "obj (gap%)" cells).

    scripts/plot_gaps.py runs/eval/mtpomo_pre.csv runs/eval/mtpomo_carm.csv --png gaps.png --md gaps.md

A method is "<backbone> <strategy>" (or --label per CSV, in order). Needs matplotlib for the
PNG only (Debian: python3-matplotlib); the markdown table is written without it.
"""
import argparse
import csv
import sys
from collections import OrderedDict


def read_rows(paths, labels):
    methods = OrderedDict()   # method -> {dataset: row}
    datasets = []
    for i, path in enumerate(paths):
        with open(path, newline="") as f:
            for row in csv.DictReader(f):
                label = labels[i] if labels else f"{row['backbone']} {row['strategy']}".upper().replace("_", "-")
                methods.setdefault(label, {})[row["dataset"]] = row
                if row["dataset"] not in datasets:
                    datasets.append(row["dataset"])
    return methods, datasets


def number(text):
    return float(text) if text not in ("", None) else None


def markdown(methods, datasets):
    lines = ["| Method | " + " | ".join(datasets) + " |", "|---|" + "---|" * len(datasets)]
    best = {}
    for d in datasets:
        gaps = [number(rows[d]["gap_pct"]) for rows in methods.values() if d in rows and rows[d]["gap_pct"]]
        best[d] = min(gaps) if gaps else None
    for method, rows in methods.items():
        cells = []
        for d in datasets:
            if d not in rows:
                cells.append("-")
                continue
            obj, gap = number(rows[d]["obj"]), number(rows[d]["gap_pct"])
            if gap is None:
                cells.append(f"{obj:.3f}")
            else:
                cell = f"{obj:.3f} ({gap:.3f}%)"
                cells.append(f"**{cell}**" if best[d] is not None and gap == best[d] else cell)
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot(methods, datasets, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with_gap = [d for d in datasets if any(d in r and r[d]["gap_pct"] for r in methods.values())]
    if not with_gap:
        sys.exit("no dataset has a reference: nothing to plot")
    width = 0.8 / max(1, len(methods))
    fig, ax = plt.subplots(figsize=(max(6, 0.6 * len(with_gap) * max(1, len(methods)) ** 0.5 + 2), 4))
    for k, (method, rows) in enumerate(methods.items()):
        xs = [i + (k - (len(methods) - 1) / 2) * width for i in range(len(with_gap))]
        ys = [number(rows[d]["gap_pct"]) if d in rows and rows[d]["gap_pct"] else 0.0 for d in with_gap]
        ax.bar(xs, ys, width, label=method)
    ax.set_xticks(range(len(with_gap)))
    ax.set_xticklabels(with_gap, rotation=45, ha="right")
    ax.set_ylabel("optimality gap (%)")
    ax.legend()
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=150)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("csv", nargs="+", help="nco-eval --out files")
    p.add_argument("--label", action="append", help="method name for each CSV, in order")
    p.add_argument("--png", help="bar chart of the gaps per dataset")
    p.add_argument("--md", help="markdown table (default: stdout)")
    a = p.parse_args()
    if a.label and len(a.label) != len(a.csv):
        p.error("give one --label per CSV")
    methods, datasets = read_rows(a.csv, a.label)
    table = markdown(methods, datasets)
    if a.md:
        with open(a.md, "w") as f:
            f.write(table)
    else:
        sys.stdout.write(table)
    if a.png:
        try:
            plot(methods, datasets, a.png)
        except ImportError:
            sys.exit("matplotlib is not installed (Debian: apt install python3-matplotlib); the table was written")


if __name__ == "__main__":
    main()
