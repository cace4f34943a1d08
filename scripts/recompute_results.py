#!/usr/bin/env python3
"""Recomputes a committed sweep's table from its per-instance files alone, independently of
nco-sweep's code: every point's instances.csv.gz gives per-dataset mean gaps; a row's cell is the
mean over its replicates (seeds) and its "Avg all" the mean over the datasets. Each is checked
against the committed table.csv to within --tolerance percentage points.

    scripts/recompute_results.py configs/sweeps/cpu/mtpomo.yaml results/cpu_mtpomo

Exit code 0: every finished row recomputes; 1: a mismatch (printed); 2: usage or a missing file.
"""
import argparse
import csv
import gzip
import io
import os
import re
import sys
from collections import defaultdict


def report_keys(sweep_file):
    """The row template and the replicate key of the sweep file's report section."""
    text = open(sweep_file).read()
    section = re.search(r"^report:\s*\n((?:[ \t]+.*\n?)*)", text, re.M)
    inline = re.search(r"^report:\s*\{(.*)\}", text, re.M)
    body = section.group(1) if section and section.group(1).strip() else (inline.group(1) if inline else "")
    row = re.search(r"row:\s*\"([^\"]+)\"", body)
    rep = re.search(r"replicate:\s*([A-Za-z_.]+)", body)
    if not row:
        sys.exit(f"{sweep_file}: no report.row template")
    return row.group(1), rep.group(1) if rep else "seed"


def read_instances(path):
    with open(path, "rb") as f:
        data = f.read()
    if data[:2] == b"\x1f\x8b":
        data = gzip.decompress(data)
    gaps = defaultdict(list)
    for r in csv.DictReader(io.StringIO(data.decode())):
        if r["gap_pct"] != "":
            gaps[r["dataset"]].append(float(r["gap_pct"]))
    return {d: sum(v) / len(v) for d, v in gaps.items()}


def mean(values):
    return sum(values) / len(values)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep_file")
    ap.add_argument("results_dir")
    ap.add_argument("--tolerance", type=float, default=0.01, help="percentage points (default 0.01)")
    args = ap.parse_args()
    template, replicate_key = report_keys(args.sweep_file)

    points = {}
    with open(os.path.join(args.results_dir, "results.csv"), newline="") as f:
        for r in csv.DictReader(f):
            if r["status"] == "done":
                points[r["point"]] = r
    # row -> replicate -> dataset -> mean gap
    rows = defaultdict(lambda: defaultdict(dict))
    for name, r in points.items():
        label = re.sub(r"\{([^}]+)\}", lambda m: r[m.group(1)], template)
        path = os.path.join(args.results_dir, name, "instances.csv.gz")
        if not os.path.exists(path):
            sys.exit(f"{path}: missing (the point is done in results.csv)")
        rows[label][r.get(replicate_key, "")].update(read_instances(path))

    checked, bad = 0, 0
    with open(os.path.join(args.results_dir, "table.csv"), newline="") as f:
        table = list(csv.DictReader(f))
    # The report's rules for an unfinished row: a dataset's cell averages the replicates that have
    # it; Avg all averages, over the replicates that have every dataset of the table, each one's
    # mean, and is empty where none has them all.
    all_datasets = {d for reps in rows.values() for per in reps.values() for d in per}
    for t in table:
        reps = rows.get(t["row"])
        if not reps or int(t["done"]) == 0:
            continue  # no finished point: nothing to recompute
        datasets = sorted({d for per in reps.values() for d in per})
        recomputed = {d: mean([per[d] for per in reps.values() if d in per]) for d in datasets}
        whole = [mean(list(per.values())) for per in reps.values() if all_datasets <= set(per)]
        if whole:
            recomputed["avg_all"] = mean(whole)
        elif t.get("avg_all", "") != "":
            print(f"{t['row']}: avg_all is {t['avg_all']} in table.csv, but no replicate has every dataset")
            bad += 1
        for column, value in recomputed.items():
            if t.get(column, "") == "":
                print(f"{t['row']}: column {column} is empty in table.csv")
                bad += 1
                continue
            checked += 1
            if abs(float(t[column]) - value) > args.tolerance:
                print(f"{t['row']} {column}: table.csv {float(t[column]):.4f}, per-instance files {value:.4f}")
                bad += 1
    print(f"{args.results_dir}: {checked} cells recomputed from the per-instance files, {bad} mismatches")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
