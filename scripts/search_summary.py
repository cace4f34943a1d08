#!/usr/bin/env python3
"""The test-time search table (results/search_cpu/): per method and decoder-query strategy the gap
(mean ± sample std over seeds of each point's Avg over its datasets), the time per instance, and the
paired CARM − PRE and FGE − PRE differences with a stratified bootstrap 95 % interval, all from the
committed per-point files (results.csv and every point's instances.csv.gz); optionally the plot of
gap against time per instance.

    scripts/search_summary.py results/search_cpu [--timing results/search_cpu/timing/idle_core.csv]
                              [--plot results/search_cpu/gap_vs_time.png]

With --timing (written by results/search_cpu/time_methods.sh: each method's seconds per instance on
one otherwise idle core) the time column and the plot use those figures, and the points' own
times, measured beside other work, move to a column of their own.

A method is a point's (eval.decode, eval.search.method) pair, the strategy its model.strategy; the
seed is the replicate. The paired difference averages, per instance, each strategy's gap over its
seeds, takes the difference, averages it per dataset and then over the datasets; the bootstrap
resamples the instances within each dataset (2000 resamples, seed 0).
"""
import argparse
import csv
import gzip
import os
import random
import statistics
import sys
from collections import defaultdict

METHOD_ORDER = ["greedy x8", "sampling", "sgbs", "eas-emb", "eas-lay", "sgbs-eas"]


def method_of(row):
    search = row.get("eval.search.method") or row.get("search") or "none"
    if search and search != "none":
        return search
    return "sampling" if row.get("eval.decode") == "sampling" else "greedy x8"


def instance_gaps(path):
    """dataset -> {index: gap_pct}"""
    out = defaultdict(dict)
    with gzip.open(path, "rt") as f:
        for r in csv.DictReader(f):
            if r["gap_pct"]:
                out[r["dataset"]][int(r["index"])] = float(r["gap_pct"])
    return out


def seconds_per_instance(path):
    """The point's decoding (and search) seconds over its instances, from its gaps.csv (one core)."""
    seconds = instances = 0.0
    with open(path) as f:
        for r in csv.DictReader(f):
            seconds += float(r["time_s"])
            instances += float(r["instances"])
    return [seconds / instances] if instances else []


def idle_core_seconds(path):
    """(method, strategy) -> seconds per instance, from time_methods.sh's CSV."""
    labels = {"none-greedy": "greedy x8", "none-sampling": "sampling"}
    out = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            out[(labels.get(r["method"], r["method"]), r["strategy"])] = float(r["s_per_instance"])
    return out


def paired(results, method, row, base, resamples=2000, seed=0):
    """Stratified bootstrap of the mean per-instance gap difference row - base (points' seeds averaged)."""
    def per_instance(strategy):
        acc = defaultdict(lambda: defaultdict(list))
        for p in results[method][strategy]:
            for ds, gaps in p["instances"].items():
                for i, g in gaps.items():
                    acc[ds][i].append(g)
        return acc
    a, b = per_instance(row), per_instance(base)
    strata = []
    for ds in sorted(set(a) & set(b)):
        diffs = [statistics.fmean(a[ds][i]) - statistics.fmean(b[ds][i]) for i in sorted(set(a[ds]) & set(b[ds]))]
        if diffs:
            strata.append(diffs)
    if not strata:
        return None
    estimate = statistics.fmean(statistics.fmean(d) for d in strata)
    rng = random.Random(seed)
    draws = []
    for _ in range(resamples):
        draws.append(statistics.fmean(statistics.fmean(rng.choices(d, k=len(d))) for d in strata))
    draws.sort()
    return estimate, draws[int(0.025 * resamples)], draws[int(0.975 * resamples) - 1], len(strata)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results")
    ap.add_argument("--plot")
    ap.add_argument("--timing", help="time_methods.sh's CSV: seconds per instance on an idle core")
    args = ap.parse_args()
    path = os.path.join(args.results, "results.csv")
    if not os.path.exists(path):
        sys.exit(f"{path}: not found")
    points = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            if r["status"] != "done" or not r["gap_pct"]:
                continue
            p = points.setdefault(r["point"], {"method": method_of(r), "strategy": r["model.strategy"], "gaps": []})
            p["gaps"].append(float(r["gap_pct"]))
    results = defaultdict(lambda: defaultdict(list))
    for name, p in points.items():
        p["instances"] = instance_gaps(os.path.join(args.results, name, "instances.csv.gz"))
        p["seconds"] = seconds_per_instance(os.path.join(args.results, name, "gaps.csv"))
        results[p["method"]][p["strategy"]].append(p)
    strategies = [s for s in ("pre", "fge", "carm") if any(s in results[m] for m in results)]
    methods = [m for m in METHOD_ORDER if m in results] + sorted(m for m in results if m not in METHOD_ORDER)
    timing = idle_core_seconds(args.timing) if args.timing else None
    head = ["method"] + [f"{s.upper()} gap %" for s in strategies]
    head += ["s / instance, idle core", "s / instance in the sweep"] if timing else ["s / instance"]
    head += [f"{s.upper()} − PRE (95 %)" for s in strategies if s != "pre"]
    print("| " + " | ".join(head) + " |")
    print("|:---|" + "---:|" * (len(head) - 1))
    plot = defaultdict(list)
    for m in methods:
        cells = [m]
        seconds = []
        for s in strategies:
            avgs = [statistics.fmean(p["gaps"]) for p in results[m][s]]
            seconds += [statistics.fmean(p["seconds"]) for p in results[m][s] if p["seconds"]]
            if not avgs:
                cells.append("–")
                continue
            text = f"{statistics.fmean(avgs):.2f}"
            if len(avgs) > 1:
                text += f" ± {statistics.stdev(avgs):.2f}"
            cells.append(text + ("" if len(avgs) == 3 else f" (n={len(avgs)})"))
            if timing and (m, s) in timing:
                plot[s].append((timing[(m, s)], statistics.fmean(avgs), m))
            elif not timing and results[m][s] and results[m][s][0]["seconds"]:
                plot[s].append((statistics.fmean(statistics.fmean(p["seconds"]) for p in results[m][s]),
                                statistics.fmean(avgs), m))
        if timing:
            idle = [timing[(m, s)] for s in strategies if (m, s) in timing]
            cells.append(f"{statistics.fmean(idle):.3g}" if idle else "–")
        cells.append(f"{statistics.fmean(seconds):.3g}" if seconds else "–")
        for s in strategies:
            if s == "pre":
                continue
            d = paired(results, m, s, "pre")
            cells.append("–" if d is None else f"{d[0]:+.2f} [{d[1]:+.2f}, {d[2]:+.2f}]")
        print("| " + " | ".join(cells) + " |")
    if args.plot:
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            print("matplotlib is not installed: no plot", file=sys.stderr)
            return
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        # Each method a marker; the line is each strategy's frontier: the best gap any of its
        # methods reaches within that time (a line through the methods in time order would
        # suggest one method turning into the next).
        for s, pts in plot.items():
            pts.sort()
            dots = ax.plot([p[0] for p in pts], [p[1] for p in pts], "o", label=s.upper())[0]
            front, best = [], float("inf")
            for x, y, _ in pts:
                if y < best:
                    best = y
                    front.append((x, y))
            ax.step([x for x, _ in front] + [pts[-1][0]], [y for _, y in front] + [front[-1][1]], where="post",
                    color=dots.get_color(), alpha=0.6)
            for x, y, m in pts:
                ax.annotate(m, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
        ax.set_xscale("log")
        ax.set_xlabel("seconds per instance (one core)")
        ax.set_ylabel("optimality gap, Avg over the datasets (%)")
        ax.legend()
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)


if __name__ == "__main__":
    main()
