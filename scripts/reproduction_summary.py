#!/usr/bin/env python3
"""The "Reproducing the paper" table: per paper table and row, the CPU campaign's Avg seen / unseen /
all (mean ± std over seeds, from the committed results/<sweep>/table.csv) beside the paper's row.
Prints Markdown (paste it into README.md); rows whose points have not finished say how many have.

    scripts/reproduction_summary.py [--results results]
"""
import argparse
import csv
import os

# (paper table, sweep results dir, row label in table.csv, paper's Avg seen / unseen / all in %;
#  None where the paper gives no such average). The paper's numbers are its tables' (GPU, N = 100);
#  seen / unseen averages of the per-variant tables are the means of their columns.
ROWS = [
    ("PRE vs FGE; with vs without CARM (MTPOMO)", "cpu_mtpomo", "pre", (2.86, 6.23, 4.97)),
    ("", "cpu_mtpomo", "fge", (2.70, 6.55, (6 * 2.70 + 10 * 6.55) / 16)),
    ("", "cpu_mtpomo", "carm", (2.24, 5.65, 4.37)),
    ("PRE vs FGE; with vs without CARM (MVMoE)", "cpu_mvmoe", "pre", (2.58, 5.99, 4.71)),
    ("", "cpu_mvmoe", "fge", (2.37, 5.91, (6 * 2.37 + 10 * 5.91) / 16)),
    ("", "cpu_mvmoe", "carm", (2.12, 5.38, 4.16)),
    ("PRE vs FGE; with vs without CARM (ReLD-MTL)", "cpu_reld", "pre", (2.05, 5.06, 3.93)),
    ("", "cpu_reld", "fge", (1.85, 4.98, (6 * 1.85 + 10 * 4.98) / 16)),
    ("", "cpu_reld", "carm", (1.78, 4.83, 3.68)),
    ("Effects of FGE and CARM (MTPOMO)", "cpu_mtpomo", "pre", (2.86, 6.23, 4.97)),
    ("", "cpu_mtpomo", "pre_carm", (2.46, 5.72, 4.50)),
    ("", "cpu_mtpomo", "fge", (2.70, 6.46, 5.05)),
    ("", "cpu_mtpomo", "carm", (2.24, 5.65, 4.37)),
    ("CARM vs linear projections (MTPOMO)", "cpu_mtpomo", "fge", (None, None, 5.11)),
    ("", "cpu_mtpomo", "fge_prelinear", (None, None, 4.58)),
    ("", "cpu_mtpomo", "fge_postlinear", (None, None, 4.84)),
    ("", "cpu_mtpomo", "carm", (None, None, 4.37)),
    ("Single task, CVRP and VRPTW (POMO, ReLD-STL)", "cpu_stl_carm", "pomo-pre", (None, None, (1.49 + 4.31) / 2)),
    ("", "cpu_stl_carm", "pomo-carm", (None, None, (1.32 + 3.81) / 2)),
    ("", "cpu_stl_carm", "reld-pre", (None, None, (1.24 + 3.90) / 2)),
    ("", "cpu_stl_carm", "reld-carm", (None, None, (1.10 + 3.52) / 2)),
    ("RouteFinder protocol, 24 variants (RF-TE, CaDA)", "cpu_routefinder_cada", "routefinder-pre", (3.12, 12.18, 6.14)),
    ("", "cpu_routefinder_cada", "routefinder-carm", (2.68, 11.62, 5.66)),
    ("", "cpu_routefinder_cada", "cada-pre", (2.88, 11.96, 5.91)),
    ("", "cpu_routefinder_cada", "cada-carm", (2.52, 11.32, 5.46)),
    # Not a paper table: the first rows' strategies at 4x and 16x the budget, beside the paper's
    # rows at its (full) budget.
    ("Learning curve, 4x the budget (MTPOMO; not in the paper)", "cpu_mtpomo_4x", "pre", (2.86, 6.23, 4.97)),
    ("", "cpu_mtpomo_4x", "fge", (2.70, 6.55, (6 * 2.70 + 10 * 6.55) / 16)),
    ("", "cpu_mtpomo_4x", "carm", (2.24, 5.65, 4.37)),
    ("Learning curve, 16x the budget (MTPOMO; not in the paper)", "cpu_mtpomo_16x", "pre", (2.86, 6.23, 4.97)),
    ("", "cpu_mtpomo_16x", "fge", (2.70, 6.55, (6 * 2.70 + 10 * 6.55) / 16)),
    ("", "cpu_mtpomo_16x", "carm", (2.24, 5.65, 4.37)),
]
SWEEP_FILES = {
    "cpu_mtpomo": "cpu/mtpomo.yaml", "cpu_mvmoe": "cpu/mvmoe.yaml", "cpu_reld": "cpu/reld.yaml",
    "cpu_stl_carm": "cpu/stl_carm.yaml", "cpu_routefinder_cada": "cpu/routefinder_cada.yaml",
    "cpu_mtpomo_4x": "cpu/curve_4x.yaml", "cpu_mtpomo_16x": "cpu/curve_16x.yaml",
}


def cell(row, column):
    if not row or row.get(column, "") == "":
        return "–"
    mean = float(row[column])
    std = row.get(column + "_std", "")
    return f"{mean:.2f}" + (f" ± {float(std):.2f}" if std not in ("", None) and int(row["done"]) > 1 else "")


def paper(v):
    return "–" if v is None else f"{v:.2f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", default="results")
    args = ap.parse_args()
    tables = {}
    for _, sweep, _, _ in ROWS:
        path = os.path.join(args.results, sweep, "table.csv")
        if sweep not in tables:
            tables[sweep] = {r["row"]: r for r in csv.DictReader(open(path))} if os.path.exists(path) else {}
    print("| paper table | sweep | row | seeds done | CPU Avg seen | CPU Avg unseen | CPU Avg all | paper seen / unseen / all |")
    print("|---|---|---|---|---:|---:|---:|---|")
    for title, sweep, label, p in ROWS:
        row = tables[sweep].get(label)
        done = f"{row['done']}/{row['points']}" if row else "0"
        seen = cell(row, "avg_seen") if row and int(row["done"]) else "–"
        unseen = cell(row, "avg_unseen") if row and int(row["done"]) else "–"
        all_ = cell(row, "avg_all") if row and int(row["done"]) else "–"
        sweep_cell = f"`{SWEEP_FILES[sweep]}`" if title else ""
        print(f"| {title} | {sweep_cell} | {label} | {done} | {seen} | {unseen} | {all_} | "
              f"{paper(p[0])} / {paper(p[1])} / {paper(p[2])} |")


if __name__ == "__main__":
    main()
