#!/usr/bin/env python3
"""The learning curve of the CPU reproduction: Avg-all gap against training instances for each
strategy, every seed a dot and the mean a line, from the committed results directories of the
1x / 4x / 16x sweeps (their results.csv: one gap per point and dataset). Writes
  OUT.csv           per strategy and budget: seeds, mean, std, and each strategy's difference to
                    PRE, absolute and as a share of PRE's gap;
  OUT_variants.csv  the same per dataset (the seeds' mean gap and its difference to PRE's), so the
                    variants an average hides can be followed across budgets;
and, where matplotlib is installed, OUT.png (the curve, and beside it each strategy's difference to
PRE as a share of PRE's gap, with the paper's where --paper gives it) and OUT_variants.png (each strategy's
difference to PRE per dataset and budget, a heatmap). The CSVs depend on the results.csv files
alone, so tests/results/check_committed.sh regenerates the committed ones byte for byte.

    scripts/plot_curve.py results/cpu_mtpomo:20480 results/cpu_mtpomo_4x:81920 \\
        results/cpu_mtpomo_16x:327680 --strategies pre fge carm --out results/curve
    scripts/plot_curve.py --sources results/curve.sources --out results/curve \\
        --paper pre=4.97 fge=5.11 carm=4.37    # the same, listed; the paper's MTPOMO Avg gaps drawn too

A sources file holds one RESULTS_DIR:TRAINING_INSTANCES per line (# comments), paths relative to
the working directory.
"""
import argparse
import csv
import math
import os
import sys
from collections import defaultdict


def dataset_gaps(results_csv, strategies):
    """strategy -> seed -> {dataset: gap} (finished points only), datasets in file order."""
    out = defaultdict(lambda: defaultdict(dict))
    datasets = []
    with open(results_csv, newline="") as f:
        for r in csv.DictReader(f):
            if r["status"] == "done" and r["model.strategy"] in strategies and r["gap_pct"] != "":
                out[r["model.strategy"]][r["seed"]][r["dataset"]] = float(r["gap_pct"])
                if r["dataset"] not in datasets:
                    datasets.append(r["dataset"])
    return out, datasets


def point_averages(per_dataset):
    """seed -> mean gap over the point's datasets."""
    return {seed: sum(g.values()) / len(g) for seed, g in per_dataset.items()}


def mean_std(values):
    m = sum(values) / len(values)
    s = math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1)) if len(values) > 1 else 0.0
    return m, s


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("budgets", nargs="*", help="RESULTS_DIR:TRAINING_INSTANCES")
    ap.add_argument("--sources", help="a file of RESULTS_DIR:TRAINING_INSTANCES lines, after the positional ones")
    ap.add_argument("--strategies", nargs="+", default=["pre", "fge", "carm"])
    ap.add_argument("--baseline", default="pre")
    ap.add_argument("--out", required=True, help="prefix of OUT.csv and OUT.png")
    ap.add_argument("--paper", nargs="*", default=[], metavar="STRATEGY=GAP",
                    help="the paper's Avg gap per strategy (baseline included), drawn as dashed lines in the "
                         "right panel: each strategy's difference to the baseline as a share of the baseline's gap")
    args = ap.parse_args()

    if args.sources:
        with open(args.sources) as f:
            args.budgets += [line.split("#")[0].strip() for line in f if line.split("#")[0].strip()]
    if not args.budgets:
        ap.error("no budgets: give RESULTS_DIR:TRAINING_INSTANCES arguments or --sources")

    curve = []  # (instances, strategy, {seed: avg})
    variants = []  # (instances, strategy, {seed: {dataset: gap}})
    datasets = []
    for spec in args.budgets:
        path, _, instances = spec.rpartition(":")
        if not path or not instances.isdigit():
            ap.error(f"{spec}: expected RESULTS_DIR:TRAINING_INSTANCES")
        results = os.path.join(path, "results.csv")
        if not os.path.exists(results):
            print(f"{results}: not there yet; budget left out", file=sys.stderr)
            continue
        gaps, names = dataset_gaps(results, args.strategies)
        datasets += [d for d in names if d not in datasets]
        for strategy, seeds in gaps.items():
            curve.append((int(instances), strategy, point_averages(seeds)))
            variants.append((int(instances), strategy, seeds))
    order = lambda c: (c[0], args.strategies.index(c[1]))
    curve.sort(key=order)
    variants.sort(key=order)

    base = {n: mean_std(list(s.values()))[0] for n, st, s in curve if st == args.baseline}
    with open(args.out + ".csv.tmp", "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["training_instances", "strategy", "seeds", "avg_all_mean", "avg_all_std", "delta_vs_" + args.baseline,
                    "relative_delta_pct"])
        for n, strategy, seeds in curve:
            m, s = mean_std(list(seeds.values()))
            d = m - base[n] if n in base else float("nan")
            rel = 100.0 * d / base[n] if n in base else float("nan")
            w.writerow([n, strategy, len(seeds), f"{m:.4f}", f"{s:.4f}", f"{d:.4f}", f"{rel:.2f}"])
    os.replace(args.out + ".csv.tmp", args.out + ".csv")
    print(f"wrote {args.out}.csv")
    deltas = write_variants(args.out + "_variants.csv", variants, datasets, args.baseline)

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("plot_curve.py: matplotlib is not installed (Debian: python3-matplotlib); curve.png not drawn", file=sys.stderr)
        return 0
    paper = {}
    for item in args.paper:
        name, _, value = item.partition("=")
        try:
            paper[name] = float(value)
        except ValueError:
            ap.error(f"--paper {item}: expected STRATEGY=GAP")
    fig, (ax, rel_ax) = plt.subplots(1, 2, figsize=(11.5, 4.5))
    for i, strategy in enumerate(args.strategies):
        pts = [(n, s) for n, st, s in curve if st == strategy]
        if not pts:
            continue
        color = f"C{i}"
        xs = [n for n, _ in pts]
        ms = [mean_std(list(s.values())) for _, s in pts]
        ax.errorbar(xs, [m for m, _ in ms], yerr=[sd for _, sd in ms], color=color, marker="o", capsize=3, label=strategy.upper())
        for n, s in pts:
            ax.scatter([n] * len(s), list(s.values()), color=color, s=10, alpha=0.5)
        if strategy != args.baseline:
            rel = [(n, 100.0 * (m - base[n]) / base[n]) for n, (m, _) in zip(xs, ms) if n in base]
            rel_ax.plot([n for n, _ in rel], [r for _, r in rel], color=color, marker="o", label=strategy.upper())
            if strategy in paper and args.baseline in paper:
                share = 100.0 * (paper[strategy] - paper[args.baseline]) / paper[args.baseline]
                rel_ax.axhline(share, color=color, linestyle="--", linewidth=1, label=f"{strategy.upper()}, the paper ({share:+.1f} %)")
    ax.set_xscale("log")
    ax.set_xlabel("training instances (N = 50)")
    ax.set_ylabel("Avg gap over 16 variants (%)")
    ax.set_title("mean ± std over seeds (dots: seeds)")
    ax.grid(alpha=0.3)
    ax.legend()
    rel_ax.axhline(0.0, color="black", linewidth=0.8)
    rel_ax.set_xscale("log")
    rel_ax.set_xlabel("training instances (N = 50)")
    rel_ax.set_ylabel(f"difference to {args.baseline.upper()}, % of its gap")
    rel_ax.set_title(f"each strategy's mean against {args.baseline.upper()}'s, relative")
    rel_ax.grid(alpha=0.3)
    rel_ax.legend(fontsize=8)
    fig.suptitle("MTPOMO learning curve")
    fig.tight_layout()
    fig.savefig(args.out + ".png", dpi=120)
    print(f"wrote {args.out}.png")
    plot_variants(plt, args.out + "_variants.png", deltas, datasets, args.baseline)
    return 0


def dataset_means(seeds, dataset):
    values = [g[dataset] for g in seeds.values() if dataset in g]
    return mean_std(values) + (len(values),) if values else None


def write_variants(path, variants, datasets, baseline):
    """Per budget, strategy and dataset: the seeds' mean gap and its difference to the baseline's.
    Returns {(instances, strategy): {dataset: delta}} for the strategies other than the baseline."""
    base = {}
    for n, strategy, seeds in variants:
        if strategy != baseline:
            continue
        for d in datasets:
            stats = dataset_means(seeds, d)
            if stats:
                base[(n, d)] = stats[0]
    deltas = defaultdict(dict)
    with open(path + ".tmp", "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["training_instances", "strategy", "dataset", "seeds", "gap_mean", "gap_std",
                    "delta_vs_" + baseline])
        for n, strategy, seeds in variants:
            for d in datasets:
                stats = dataset_means(seeds, d)
                if not stats:
                    continue
                m, s, k = stats
                delta = m - base[(n, d)] if (n, d) in base else float("nan")
                if strategy != baseline and (n, d) in base:
                    deltas[(n, strategy)][d] = delta
                w.writerow([n, strategy, d, k, f"{m:.4f}", f"{s:.4f}", f"{delta:.4f}"])
    os.replace(path + ".tmp", path)
    print(f"wrote {path}")
    return deltas


def plot_variants(plt, path, deltas, datasets, baseline):
    """Heatmap: one row per dataset, one column per (strategy, budget), the difference to the
    baseline in points, blue where the strategy is better; the colour scale is symmetric."""
    columns = sorted(deltas, key=lambda c: (c[1], c[0]))
    if not columns:
        return
    grid = [[deltas[c].get(d, float("nan")) for c in columns] for d in datasets]
    bound = max(abs(v) for row in grid for v in row if v == v) or 1.0
    fig, ax = plt.subplots(figsize=(1.1 * len(columns) + 2.5, 0.32 * len(datasets) + 1.6))
    im = ax.imshow(grid, cmap="RdBu_r", vmin=-bound, vmax=bound, aspect="auto")
    for i, row in enumerate(grid):
        for j, v in enumerate(row):
            if v == v:
                ax.text(j, i, f"{v:+.2f}", ha="center", va="center", fontsize=7,
                        color="white" if abs(v) > 0.6 * bound else "black")
    ax.set_xticks(range(len(columns)))
    ax.set_xticklabels([f"{st.upper()}\n{n:,}" for n, st in columns], fontsize=7)
    ax.set_yticks(range(len(datasets)))
    ax.set_yticklabels(datasets, fontsize=7)
    ax.set_title(f"gap difference to {baseline.upper()} per variant (points; blue: better)", fontsize=9)
    fig.colorbar(im, ax=ax, shrink=0.8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    sys.exit(main())
